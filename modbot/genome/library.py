"""The catalogue of module types (Rect, Servo), loaded once from sim_models/modules.yaml.

Geometry, masses, socket frames and actuator limits are data, not code: the genome uses
the socket names and kinds, the simulator the geometry, the hardware layer the actuator.
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import lru_cache
from importlib import resources
from typing import Any

import numpy as np
import yaml

RECT = "rect"
SERVO = "servo"
MODULE_TYPES: tuple[str, ...] = (RECT, SERVO)

#: Morphology limits of the paper's Table II: eta (modules) and delta (depth, root = 0).
MAX_MODULES = 20
MAX_DEPTH = 4


@dataclass(frozen=True)
class Socket:
    """A face of a module where a child can attach: its centre and outward normal."""

    name: str
    position: np.ndarray
    normal: np.ndarray


@dataclass(frozen=True)
class ModuleType:
    """One kind of module: its box, mass, where its parent attaches and its child sockets."""

    name: str
    movable: bool
    size: np.ndarray
    friction: tuple[float, float, float]
    rgba: tuple[float, float, float, float]
    attach_point: np.ndarray
    inward: np.ndarray
    sockets: tuple[Socket, ...]
    mass: float = 0.0
    halves: dict[str, tuple[float, float, float]] | None = None  # name -> (x0, x1, mass)
    joint_axis: np.ndarray | None = None
    joint_position: np.ndarray | None = None
    joint_range: tuple[float, float] | None = None
    actuator: dict[str, Any] | None = None
    moving_rgba: tuple[float, float, float, float] | None = None

    @property
    def socket_names(self) -> tuple[str, ...]:
        return tuple(s.name for s in self.sockets)

    def socket(self, name: str) -> Socket:
        for s in self.sockets:
            if s.name == name:
                return s
        raise KeyError(name)

    @property
    def total_mass(self) -> float:
        if self.halves:
            return sum(h[2] for h in self.halves.values())
        return self.mass


@dataclass(frozen=True)
class ModuleLibrary:
    """All module types plus the placement and ground settings that go with them."""

    types: dict[str, ModuleType]
    ground_friction: tuple[float, float, float]
    spawn_clearance: float
    overlap_tolerance: float
    collision_inset: float

    def __getitem__(self, name: str) -> ModuleType:
        return self.types[name]


def _vec(x: Any) -> np.ndarray:
    return np.asarray(x, dtype=float)


def _parse_type(name: str, d: dict[str, Any]) -> ModuleType:
    sockets = tuple(Socket(sname, _vec(s["position"]), _vec(s["normal"])) for sname, s in d["sockets"].items())
    halves = None
    joint = d.get("joint")
    if "halves" in d:
        halves = {k: (float(v["x_range"][0]), float(v["x_range"][1]), float(v["mass"])) for k, v in d["halves"].items()}
    return ModuleType(
        name=name,
        movable=bool(d["movable"]),
        size=_vec(d["size"]),
        friction=tuple(float(v) for v in d["friction"]),  # type: ignore[arg-type]
        rgba=tuple(float(v) for v in d["rgba"]),  # type: ignore[arg-type]
        attach_point=_vec(d["parent_face"]["position"]),
        inward=_vec(d["parent_face"]["inward"]),
        sockets=sockets,
        mass=float(d.get("mass", 0.0)),
        halves=halves,
        joint_axis=_vec(joint["axis"]) if joint else None,
        joint_position=_vec(joint["position"]) if joint else None,
        joint_range=(float(joint["range"][0]), float(joint["range"][1])) if joint else None,
        actuator=dict(d["actuator"]) if "actuator" in d else None,
        moving_rgba=tuple(float(v) for v in d["moving_rgba"]) if "moving_rgba" in d else None,  # type: ignore[arg-type]
    )


@lru_cache(maxsize=1)
def load_library() -> ModuleLibrary:
    """The module catalogue shipped in sim_models/ (cached: it never changes in a process)."""
    text = resources.files("modbot.sim_models").joinpath("modules.yaml").read_text()
    raw = yaml.safe_load(text)
    placement = raw["placement"]
    return ModuleLibrary(
        types={name: _parse_type(name, d) for name, d in raw["modules"].items()},
        ground_friction=tuple(float(v) for v in raw["ground"]["friction"]),  # type: ignore[arg-type]
        spawn_clearance=float(placement["spawn_clearance"]),
        overlap_tolerance=float(placement["overlap_tolerance"]),
        collision_inset=float(placement["collision_inset"]),
    )


def sockets_of(module_type: str) -> tuple[str, ...]:
    """Socket names of a module type, in realisation order."""
    return load_library()[module_type].socket_names
