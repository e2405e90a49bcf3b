"""The simulated servo's parameters: what a MuJoCo servo module is made of, in one record.

The shipped values are the `actuator` entry of sim_models/modules.yaml (docs/simulation.md
§2); a calibrated servo profile (`modbot calibrate`, docs/calibration.md) replaces them.
One function, :func:`apply_servo`, turns the record into a hinge and a position actuator,
so a robot (builder.py) and the one-module calibration bench (servo_bench.py) simulate
exactly the same servo.
"""

from __future__ import annotations

import math
from dataclasses import asdict, dataclass
from typing import Any

import mujoco

from modbot.genome.library import SERVO, load_library

#: The keys of a servo's actuator entry, in the order files list them.
ACTUATOR_KEYS: tuple[str, ...] = (
    "model",
    "stall_torque",
    "no_load_speed",
    "compliance_slope",
    "armature",
    "frictionloss",
    "delay",
)
#: Plausible range of every numeric actuator value (SI units): a typo, not a servo, is outside
#: (servo profiles and world files check their values against it).
ACTUATOR_BOUNDS: dict[str, tuple[float, float, bool]] = {  # key: (low, high, low excluded)
    "stall_torque": (0.0, 100.0, True),
    "no_load_speed": (0.0, 100.0, True),
    "compliance_slope": (0.0, 3.15, True),
    "armature": (0.0, 1.0, True),
    "frictionloss": (0.0, 100.0, False),
    "delay": (0.0, 1.0, False),
}
#: How the actuator interpolates its control history under a delay (MuJoCo: 1 = linear), so
#: the response moves smoothly with the delay (the fit needs that).
DELAY_INTERP = 1


@dataclass(frozen=True, kw_only=True)
class ServoParams:
    """One servo as MuJoCo simulates it (SI units).

    stall_torque: the actuator's force range (N·m). no_load_speed: rad/s at which back-EMF
    damping cancels the stall torque (damping = stall_torque / no_load_speed).
    compliance_slope: rad from the goal at which the drive reaches stall torque
    (kp = stall_torque / compliance_slope). armature: reflected rotor inertia (kg·m²).
    frictionloss: dry friction of the joint (N·m). delay: dead time of the goal (s; MuJoCo's
    actuator delay, interpolated from one physics step up: any delay above 0 and below one
    timestep acts as one timestep).
    """

    model: str
    stall_torque: float
    no_load_speed: float
    compliance_slope: float
    armature: float
    frictionloss: float = 0.0
    delay: float = 0.0

    def __post_init__(self) -> None:
        positive = (self.stall_torque, self.no_load_speed, self.compliance_slope, self.armature)
        if not all(math.isfinite(v) and v > 0 for v in positive):
            raise ValueError(f"servo parameters must be finite and positive: {self}")
        if not all(math.isfinite(v) and v >= 0 for v in (self.frictionloss, self.delay)):
            raise ValueError(f"frictionloss and delay must be finite and >= 0: {self}")

    @property
    def kp(self) -> float:
        """Position gain (N·m/rad)."""
        return self.stall_torque / self.compliance_slope

    @property
    def damping(self) -> float:
        """Back-EMF damping of the joint (N·m·s/rad)."""
        return self.stall_torque / self.no_load_speed

    def to_dict(self) -> dict[str, Any]:
        """The actuator entry as a plain mapping (the keys of sim_models/modules.yaml)."""
        return asdict(self)

    @classmethod
    def from_dict(cls, data: dict[str, Any]) -> ServoParams:
        """From an actuator entry whose values are already checked (missing optional keys: 0)."""
        return cls(
            model=str(data["model"]),
            stall_torque=float(data["stall_torque"]),
            no_load_speed=float(data["no_load_speed"]),
            compliance_slope=float(data["compliance_slope"]),
            armature=float(data["armature"]),
            frictionloss=float(data.get("frictionloss", 0.0)),
            delay=float(data.get("delay", 0.0)),
        )


def shipped_servo() -> ServoParams:
    """The servo of sim_models/modules.yaml (what every run uses without a profile)."""
    actuator = load_library()[SERVO].actuator
    assert actuator is not None
    return ServoParams.from_dict(actuator)


def history_samples(delay: float, timestep: float) -> int:
    """Control-history length that covers `delay` at this timestep (0 without a delay)."""
    return 0 if delay <= 0 else int(math.ceil(delay / timestep)) + 2


def apply_servo(
    joint: mujoco.MjsJoint, actuator: mujoco.MjsActuator, servo: ServoParams, timestep: float, nsample: int = 0
) -> None:
    """Make `joint` (a hinge) and `actuator` (on it) this servo: damping, armature, friction,
    a position actuator with the servo's gain and torque limit, and its delay.

    `nsample` may reserve a longer control history than the delay needs (models that must
    share one size, e.g. a fit's batch); it is raised to what the delay needs.
    """
    joint.damping = [servo.damping, 0.0, 0.0]
    joint.armature = servo.armature
    joint.frictionloss = servo.frictionloss
    actuator.set_to_position(kp=servo.kp)
    actuator.forcerange = [-servo.stall_torque, servo.stall_torque]
    actuator.forcelimited = mujoco.mjtLimited.mjLIMITED_TRUE
    samples = max(nsample, history_samples(servo.delay, timestep))
    if samples:
        actuator.nsample = samples
        actuator.interp = DELAY_INTERP
        actuator.delay = servo.delay
