"""One servo module on a bench, in MuJoCo: what `modbot calibrate` fits to a real servo.

The fixed half is clamped to the world; the moving half turns on the same hinge, with the
same actuator (simulation.servo.apply_servo), as in every robot. Unloaded, the horn's axis
is vertical, so gravity does not act on the joint; with a load arm (a mass at a distance
along the moving half's +x) the axis is horizontal and the arm hangs straight down at angle
0, a pendulum: its weight pulls back toward 0 with m·g·r·sin(angle), whichever way the
servo is mounted. Nothing touches anything: contacts are off. Batches of such models
(different parameters, one size) simulate together.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import mujoco
import numpy as np

from modbot.genome.library import SERVO, load_library
from modbot.simulation.builder import _box_inertia, add_servo_joint, apply_physics
from modbot.simulation.physics import PhysicsSettings, default_physics
from modbot.simulation.replay import goal_controls, initial_state, rollout_qpos, sample
from modbot.simulation.servo import ServoParams, apply_servo, history_samples

#: Radius of the load's sphere (m): a small, dense mass, nearly a point.
LOAD_RADIUS = 0.01
#: Orientation of the loaded bench: module z (the horn's axis) along world y, module x
#: (the arm) straight down, i.e. a turn of -90 deg about x, then +90 deg about y.
HANGING = (0.5, -0.5, 0.5, 0.5)


@dataclass(frozen=True)
class Load:
    """A known mass (kg) at a distance (m) from the horn's axis, along the moving half."""

    mass: float
    arm: float

    def __post_init__(self) -> None:
        if not (np.isfinite(self.mass) and np.isfinite(self.arm) and self.mass > 0 and self.arm > 0):
            raise ValueError(f"a load needs a positive mass and arm: {self}")

    def text(self) -> str:
        return f"{self.mass:g} kg at {self.arm:g} m"


def bench_spec(
    servo: ServoParams, load: Load | None = None, physics: PhysicsSettings | None = None, nsample: int = 0
) -> mujoco.MjSpec:
    """The MjSpec of one servo module clamped on a bench (joint `j0`, actuator `a0`)."""
    lib = load_library()
    mtype = lib[SERVO]
    assert mtype.halves is not None
    ph = physics or default_physics()
    spec = mujoco.MjSpec()
    spec.modelname = "modbot_servo_bench"
    apply_physics(spec, ph)
    spec.option.disableflags |= int(mujoco.mjtDisableBit.mjDSBL_CONTACT)
    spec.compiler.inertiafromgeom = mujoco.mjtInertiaFromGeom.mjINERTIAFROMGEOM_FALSE
    spec.compiler.degree = False
    fixed = spec.worldbody.add_body()
    fixed.name = "fixed"
    fixed.pos = [0.0, 0.0, 0.5]
    if load is not None:  # horn axis horizontal (module z -> world y), the arm hanging down at 0
        fixed.quat = HANGING
    x0, x1, mass = mtype.halves["fixed"]
    _half(fixed, mtype.size, x0, x1, mass, "fixed")
    moving = fixed.add_body()
    moving.name = "moving"
    x0, x1, mass = mtype.halves["moving"]
    _half(moving, mtype.size, x0, x1, mass, "moving")
    if load is not None:
        arm = moving.add_body()
        arm.name = "load"
        arm.pos = [load.arm, 0.0, 0.0]
        geom = arm.add_geom()
        geom.type = mujoco.mjtGeom.mjGEOM_SPHERE
        geom.size = [LOAD_RADIUS, 0.0, 0.0]
        arm.explicitinertial = True
        arm.mass = load.mass
        arm.ipos = [0.0, 0.0, 0.0]
        arm.inertia = [0.4 * load.mass * LOAD_RADIUS**2] * 3
    joint, actuator = add_servo_joint(spec, moving, mtype, "0")
    apply_servo(joint, actuator, servo, ph.timestep, nsample)
    return spec


def _half(body: mujoco.MjsBody, size: np.ndarray, x0: float, x1: float, mass: float, name: str) -> None:
    box = np.array([x1 - x0, size[1], size[2]])
    centre = np.array([(x0 + x1) / 2, 0.0, 0.0])
    geom = body.add_geom()
    geom.name = name
    geom.type = mujoco.mjtGeom.mjGEOM_BOX
    geom.size = box / 2.0
    geom.pos = centre
    body.explicitinertial = True
    body.mass = mass
    body.ipos = centre
    body.inertia = _box_inertia(mass, box)


def bench_model(
    servo: ServoParams, load: Load | None = None, physics: PhysicsSettings | None = None, max_delay: float = 0.0
) -> mujoco.MjModel:
    """The compiled bench; `max_delay` sizes the control history so models with any delay
    up to it share one size (a batch of a fit)."""
    ph = physics or default_physics()
    return bench_spec(servo, load, ph, history_samples(max_delay, ph.timestep)).compile()


def simulate_bench(
    models: Sequence[mujoco.MjModel],
    send_times: np.ndarray,
    goals: np.ndarray,
    sample_times: np.ndarray,
    start_angle: float,
) -> np.ndarray:
    """(len(models), len(sample_times)) joint angles of each bench model under the goals,
    starting at rest at `start_angle` with the first goal held before t = 0."""
    model = models[0]
    dt = float(model.opt.timestep)
    duration = float(max(np.max(sample_times), np.max(send_times))) + dt
    controls = goal_controls(send_times, np.asarray(goals, dtype=float).reshape(-1, 1), dt, duration)
    state0 = initial_state(model, np.array([start_angle]), controls[0])
    qpos = rollout_qpos(models, state0, controls)
    return sample(qpos[:, :, 0], dt, np.asarray(sample_times, dtype=float))
