"""Simulation settings (timestep, solver, stability limits) loaded from sim_models/physics.yaml."""

from __future__ import annotations

from dataclasses import dataclass, replace
from functools import lru_cache
from importlib import resources

import yaml


@dataclass(frozen=True)
class PhysicsSettings:
    """How MuJoCo integrates a robot, and when a rollout counts as unstable."""

    timestep: float
    integrator: str
    solver: str
    iterations: int
    ls_iterations: int
    tolerance: float
    cone: str
    gravity: tuple[float, float, float]
    max_root_speed: float
    max_root_height: float
    max_step_jump: float

    def with_timestep(self, dt: float) -> PhysicsSettings:
        return replace(self, timestep=dt)


@lru_cache(maxsize=1)
def default_physics() -> PhysicsSettings:
    raw = yaml.safe_load(resources.files("modbot.sim_models").joinpath("physics.yaml").read_text())
    stab = raw["stability"]
    return PhysicsSettings(
        timestep=float(raw["timestep"]),
        integrator=str(raw["integrator"]),
        solver=str(raw["solver"]),
        iterations=int(raw["iterations"]),
        ls_iterations=int(raw["ls_iterations"]),
        tolerance=float(raw["tolerance"]),
        cone=str(raw["cone"]),
        gravity=tuple(float(g) for g in raw["gravity"]),  # type: ignore[arg-type]
        max_root_speed=float(stab["max_root_speed"]),
        max_root_height=float(stab["max_root_height"]),
        max_step_jump=float(stab["max_step_jump"]),
    )
