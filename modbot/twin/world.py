"""The twin's world file: how the bench twin differs from the model the search used.

A world file (YAML or JSON, ``format: modbot-twin-world``) changes the floor's friction,
the modules' masses and inertias (all, or per module path), the servo (the servo-profile
actuator keys, factors on them, backlash and dead band), the supply, and where the robot
starts. Every field is optional: an empty world (or none at all) is the search's own
physics and servo. docs/twin.md documents each field.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field, replace
from pathlib import Path
from typing import Any

from modbot.config.servo_profile import ACTUATOR_BOUNDS
from modbot.errors import ConfigError
from modbot.simulation.servo import ServoParams
from modbot.userfiles import parse_json, parse_yaml, read_user_file
from modbot.validation import Section, Value

FORMAT = "modbot-twin-world"
_TOP = ("format", "floor", "mass", "servo", "supply", "start")
_FLOOR = ("friction", "friction_scale")
_MASS = ("scale", "inertia_scale", "modules")
_MODULE = ("scale", "inertia_scale")
_SERVO = ("actuator", "scale", "backlash", "deadband")
_SUPPLY = ("voltage", "resistance", "stall_current", "idle_current")
_START = ("x", "y", "heading")
#: How a world file names the root module (its path is empty).
ROOT_KEY = "root"
#: Largest factor a world may put on a mass, inertia, friction or servo value.
MAX_SCALE = 10.0


class WorldError(ConfigError):
    """A world file is missing, malformed or out of range."""


@dataclass(frozen=True)
class Supply:
    """The servos' shared supply: open-circuit voltage (V), series resistance (ohm) and the
    current one servo draws at full load / at rest (A): the bus voltage sags by R * total."""

    voltage: float = 12.0
    resistance: float = 0.1
    stall_current: float = 2.2
    idle_current: float = 0.05


@dataclass(frozen=True)
class World:
    """What the twin changes (defaults: nothing).

    floor_friction: (sliding, torsional, rolling) of the floor, or None for the search's;
    a world that sets it makes the floor's friction the contact's (geom priority).
    mass_scale / inertia_scale: factors on every module; per_module: path -> (mass, inertia)
    factors on top. actuator: servo-profile keys that replace the search's servo values;
    servo_scale: factors on them. backlash / deadband: rad of free play / of goal error
    the servo ignores. start: (x, y, heading rad) of the root.
    """

    floor_friction: tuple[float, float, float] | None = None
    mass_scale: float = 1.0
    inertia_scale: float = 1.0
    per_module: dict[str, tuple[float, float]] = field(default_factory=dict)
    actuator: dict[str, float] = field(default_factory=dict)
    servo_scale: dict[str, float] = field(default_factory=dict)
    backlash: float = 0.0
    deadband: float = 0.0
    supply: Supply = Supply()
    start: tuple[float, float, float] = (0.0, 0.0, 0.0)
    source: str = ""

    def servo(self, base: ServoParams) -> ServoParams:
        """The twin's servo: the search's `base` with this world's values and factors."""
        values = {k: float(getattr(base, k)) for k in ACTUATOR_BOUNDS}
        values.update(self.actuator)
        for key, factor in self.servo_scale.items():
            values[key] *= factor
        return replace(
            base,
            stall_torque=values["stall_torque"],
            no_load_speed=values["no_load_speed"],
            compliance_slope=values["compliance_slope"],
            armature=values["armature"],
            frictionloss=values["frictionloss"],
            delay=values["delay"],
        )

    def mass_factors(self, path: str) -> tuple[float, float]:
        """(mass, inertia) factors of the module at `path` (inertia follows mass by default)."""
        m, i = self.per_module.get(path, (1.0, 1.0))
        return self.mass_scale * m, self.inertia_scale * self.mass_scale * i * m


def _factor(value: Value) -> float:
    return value.number(lo=0.0, hi=MAX_SCALE, lo_open=True)


def _floor(s: Section) -> tuple[float, float, float] | None:
    if not s:
        return None
    from modbot.genome.library import load_library

    base = load_library().ground_friction
    if "friction" in s:
        items = s["friction"].items(min_len=3, max_len=3)
        base = (items[0].number(lo=0.0, hi=5.0), items[1].number(lo=0.0, hi=1.0), items[2].number(lo=0.0, hi=1.0))
    k = _factor(s["friction_scale"]) if "friction_scale" in s else 1.0
    return (base[0] * k, base[1] * k, base[2] * k)


def _servo(s: Section) -> tuple[dict[str, float], dict[str, float], float, float]:
    actuator: dict[str, float] = {}
    if "actuator" in s:
        a = s["actuator"].mapping(allowed=tuple(ACTUATOR_BOUNDS))
        for key, item in a.entries():
            lo, hi, lo_open = ACTUATOR_BOUNDS[key]
            actuator[key] = item.number(lo=lo, hi=hi, lo_open=lo_open)
    scale: dict[str, float] = {}
    if "scale" in s:
        sc = s["scale"].mapping(allowed=tuple(ACTUATOR_BOUNDS))
        scale = {key: _factor(item) for key, item in sc.entries()}
    backlash = s["backlash"].number(lo=0.0, hi=0.5) if "backlash" in s else 0.0
    deadband = s["deadband"].number(lo=0.0, hi=0.5) if "deadband" in s else 0.0
    return actuator, scale, backlash, deadband


def parse_world(data: Any, source: str) -> World:
    """Validate a parsed world mapping (None or empty: the search's own world)."""
    if data is None:
        return World(source=source)
    top = Value(data, source=source, error=WorldError).mapping(allowed=_TOP)
    if "format" in top and top["format"].raw != FORMAT:
        raise top["format"].fail(f"expected {FORMAT!r}: this is not a twin world file")
    floor = _floor(top["floor"].mapping(allowed=_FLOOR)) if "floor" in top else None
    mass_scale = inertia_scale = 1.0
    per_module: dict[str, tuple[float, float]] = {}
    if "mass" in top:
        m = top["mass"].mapping(allowed=_MASS)
        mass_scale = _factor(m["scale"]) if "scale" in m else 1.0
        inertia_scale = _factor(m["inertia_scale"]) if "inertia_scale" in m else 1.0
        if "modules" in m:
            for key, item in m["modules"].mapping().entries():
                if not isinstance(key, str):
                    raise item.fail("a module is named by its path as a string, e.g. '+x/+y' (the root: root)")
                path = "" if key == ROOT_KEY else key
                e = item.mapping(allowed=_MODULE)
                per_module[path] = (
                    _factor(e["scale"]) if "scale" in e else 1.0,
                    _factor(e["inertia_scale"]) if "inertia_scale" in e else 1.0,
                )
    actuator, scale, backlash, deadband = (
        _servo(top["servo"].mapping(allowed=_SERVO)) if "servo" in top else ({}, {}, 0.0, 0.0)
    )
    supply = Supply()
    if "supply" in top:
        p = top["supply"].mapping(allowed=_SUPPLY)
        supply = Supply(
            voltage=p["voltage"].number(lo=0.0, hi=30.0, lo_open=True) if "voltage" in p else supply.voltage,
            resistance=p["resistance"].number(lo=0.0, hi=10.0) if "resistance" in p else supply.resistance,
            stall_current=p["stall_current"].number(lo=0.0, hi=20.0) if "stall_current" in p else supply.stall_current,
            idle_current=p["idle_current"].number(lo=0.0, hi=5.0) if "idle_current" in p else supply.idle_current,
        )
    start = (0.0, 0.0, 0.0)
    if "start" in top:
        st = top["start"].mapping(allowed=_START)
        start = (
            st["x"].number(lo=-10.0, hi=10.0) if "x" in st else 0.0,
            st["y"].number(lo=-10.0, hi=10.0) if "y" in st else 0.0,
            math.radians(st["heading"].number(lo=-360.0, hi=360.0)) if "heading" in st else 0.0,
        )
    return World(
        floor, mass_scale, inertia_scale, per_module, actuator, scale, backlash, deadband, supply, start, source
    )


def load_world(path: str | Path) -> World:
    """Read and validate a world file (.yaml/.yml or .json)."""
    p = Path(path)
    text = read_user_file(p, "world file", WorldError)
    data = parse_json(text, str(p), WorldError) if p.suffix.lower() == ".json" else parse_yaml(text, str(p), WorldError)
    return parse_world(data, str(p))
