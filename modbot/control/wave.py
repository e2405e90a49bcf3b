"""The clamped wave controller, shared by the simulator, the hardware player and firmware tests.

theta_i(t) = alpha_i * sin(omega_i * t + phi_i) + o_i, clamped to the joint range
(paper eq. 1, §III-A). One vectorised function computes the setpoints of any number
of joints at any number of times, so a whole rollout costs one numpy call.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

#: Parameter order of a joint's wave, as stored in genomes and arrays.
PARAM_NAMES: tuple[str, ...] = ("amplitude", "frequency", "phase", "offset")

#: Allowed range of each wave parameter (paper Table IV).
PARAM_RANGES: dict[str, tuple[float, float]] = {
    "amplitude": (-1.57, 1.57),
    "frequency": (0.2, 2.0),
    "phase": (-2.0 * np.pi, 2.0 * np.pi),
    "offset": (-1.57, 1.57),
}

#: Setpoint range of a joint (Table IV's theta; the AX-18A module's joint range).
JOINT_LIMITS: tuple[float, float] = (-1.57, 1.57)

_LOW = np.array([PARAM_RANGES[n][0] for n in PARAM_NAMES])
_HIGH = np.array([PARAM_RANGES[n][1] for n in PARAM_NAMES])


@dataclass(frozen=True)
class WaveParams:
    """The four wave parameters of one joint."""

    amplitude: float
    frequency: float
    phase: float
    offset: float

    def as_array(self) -> np.ndarray:
        return np.array([self.amplitude, self.frequency, self.phase, self.offset], dtype=float)

    @classmethod
    def from_array(cls, values: np.ndarray) -> WaveParams:
        a, w, p, o = (float(v) for v in values)
        return cls(a, w, p, o)

    @classmethod
    def random(cls, rng: np.random.Generator) -> WaveParams:
        return cls.from_array(rng.uniform(_LOW, _HIGH))


def param_bounds() -> tuple[np.ndarray, np.ndarray]:
    """Lower and upper bounds of (amplitude, frequency, phase, offset) as arrays."""
    return _LOW.copy(), _HIGH.copy()


def clamp_setpoints(theta: np.ndarray, limits: tuple[float, float] = JOINT_LIMITS) -> np.ndarray:
    """Clamp joint angles to the joint range; every setpoint path goes through here."""
    return np.asarray(np.clip(theta, limits[0], limits[1]))


def wave_setpoints(params: np.ndarray, t: np.ndarray | float, limits: tuple[float, float] = JOINT_LIMITS) -> np.ndarray:
    """Clamped setpoints of every joint at every time.

    params: (n_joints, 4) array in PARAM_NAMES order. t: scalar or (n_times,) array of
    seconds since the controller started. Returns (n_times, n_joints), or (n_joints,)
    for a scalar t.
    """
    p = np.asarray(params, dtype=float).reshape(-1, 4)
    tt = np.asarray(t, dtype=float)
    theta = p[:, 0] * np.sin(np.multiply.outer(tt, p[:, 1]) + p[:, 2]) + p[:, 3]
    return clamp_setpoints(theta, limits)


class WaveController:
    """Open-loop wave controller for a fixed set of joints."""

    def __init__(self, params: np.ndarray, limits: tuple[float, float] = JOINT_LIMITS) -> None:
        self.params = np.asarray(params, dtype=float).reshape(-1, 4)
        self.limits = limits

    @property
    def n_joints(self) -> int:
        return int(self.params.shape[0])

    def setpoints(self, t: np.ndarray | float) -> np.ndarray:
        """Clamped joint angles (rad) at time(s) t (s since start)."""
        return wave_setpoints(self.params, t, self.limits)

    def start_pose(self) -> np.ndarray:
        """Setpoints at t = 0: the pose to ramp to before playing."""
        return self.setpoints(0.0)
