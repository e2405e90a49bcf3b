"""How the wave's setpoints reach the simulated servos: per physics step (the paper), or as a
bench plays them (a zero-order hold at the bench's control rate, a dead time, and the speed
and torque limits the bench writes to every servo's registers), and the small perturbations
of the transfer-risk check (friction, mass, a tick of setpoint noise).

All are transformations of the precomputed control sequence (or of the compiled model),
so the evaluation keeps its one `mujoco.rollout`: the setpoint of step k is the wave at
the last control instant i / rate at or before k dt - delay (before the delay has passed,
the start pose: the wave at 0). A speed limit (the Moving Speed / Profile Velocity register)
moves the setpoint toward that goal at most speed_limit * dt a step, from the start pose, as
the bench twin's servo does (twin/physics.py); a torque limit (the Torque Limit / Goal PWM
register, a fraction of the maximum) scales the actuators' force range.
"""

from __future__ import annotations

import itertools
import math
from dataclasses import dataclass

import mujoco
import numpy as np

from modbot.control.wave import clamp_setpoints, wave_setpoints

#: Longest dead time a control path may have (s): longer is no bench, it is a mistake.
MAX_DELAY_S = 1.0
#: Tolerance of the hold's floor, so a step that starts on a control instant takes it
#: (k dt r is computed in floats: 0.25 * 4 may be 0.9999999999999999).
_FLOOR_EPS = 1e-9


@dataclass(frozen=True)
class ControlPath:
    """A bench's control path: setpoints updated `rate_hz` times a second (None: every physics
    step) and applied `delay_s` seconds late; the servos' speed limit (rad/s) and torque
    limit (fraction of the stall torque), None where the bench leaves the register alone."""

    rate_hz: float | None = None
    delay_s: float = 0.0
    speed_limit: float | None = None
    torque_limit: float | None = None

    def __post_init__(self) -> None:
        if self.rate_hz is not None and not (math.isfinite(self.rate_hz) and self.rate_hz > 0):
            raise ValueError(f"control rate must be a finite number > 0 Hz, got {self.rate_hz}")
        if not (math.isfinite(self.delay_s) and 0.0 <= self.delay_s <= MAX_DELAY_S):
            raise ValueError(f"control delay must be in [0, {MAX_DELAY_S:g}] s, got {self.delay_s}")
        if self.speed_limit is not None and not (math.isfinite(self.speed_limit) and self.speed_limit > 0):
            raise ValueError(f"speed limit must be a finite number > 0 rad/s, got {self.speed_limit}")
        if self.torque_limit is not None and not (math.isfinite(self.torque_limit) and 0 < self.torque_limit <= 1):
            raise ValueError(f"torque limit must be in (0, 1], got {self.torque_limit}")

    @property
    def per_step(self) -> bool:
        """True for the paper's control: every step's own setpoint, no delay, no limits."""
        return self.rate_hz is None and self.delay_s == 0.0 and self.limits_free

    @property
    def limits_free(self) -> bool:
        """True when the bench writes neither a speed nor a torque limit."""
        return self.speed_limit is None and self.torque_limit is None

    def describe(self) -> str:
        """The path in a few words: '44.7 Hz, 17.9 ms late, speed 6 rad/s, torque x0.832'."""
        rate = f"{self.rate_hz:.1f} Hz" if self.rate_hz is not None else "per step"
        parts = [rate, f"{1e3 * self.delay_s:.1f} ms late"]
        if self.speed_limit is not None:
            parts.append(f"speed {self.speed_limit:.3g} rad/s")
        if self.torque_limit is not None:
            parts.append(f"torque x{self.torque_limit:.3g}")
        return ", ".join(parts)

    def apply(self, model: mujoco.MjModel) -> None:
        """The torque limit on the compiled model (its actuators' force range, in place)."""
        limit_torque(model, self.torque_limit)

    def sample_times(self, times: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """(when the wave is sampled for each step, the index of the control update it holds)."""
        late = np.maximum(times - self.delay_s, 0.0)
        if self.rate_hz is None:
            return late, np.arange(times.size)
        ticks = np.floor(late * self.rate_hz + _FLOOR_EPS)
        return ticks / self.rate_hz, ticks.astype(np.int64)


@dataclass(frozen=True)
class Perturbation:
    """A slightly different world: ground and module friction and every body's mass (and
    inertia) scaled, and Gaussian noise of `noise_rad` (one servo tick, say) added to each
    control update, drawn from `noise_seed` (so the same perturbation is the same rollout
    in any process)."""

    friction: float = 1.0
    mass: float = 1.0
    noise_rad: float = 0.0
    noise_seed: int = 0

    def __post_init__(self) -> None:
        if not all(math.isfinite(v) and v > 0 for v in (self.friction, self.mass)):
            raise ValueError(f"friction and mass scales must be finite and > 0: {self}")
        if not (math.isfinite(self.noise_rad) and self.noise_rad >= 0):
            raise ValueError(f"setpoint noise must be finite and >= 0: {self}")

    def apply(self, model: mujoco.MjModel) -> None:
        """Scale the compiled model's sliding friction, masses and inertias in place."""
        model.geom_friction[:, 0] *= self.friction
        model.body_mass[1:] *= self.mass
        model.body_inertia[1:] *= self.mass


def limit_torque(model: mujoco.MjModel, fraction: float | None) -> None:
    """Scale every actuator's force range by `fraction` (a Torque Limit register; None: as is)."""
    if fraction is not None:
        model.actuator_forcerange[:] *= fraction


def slew(controls: np.ndarray, speed_limit: float | None, dt: float) -> np.ndarray:
    """`controls` (steps, joints) as a servo with this Moving Speed follows them: each step's
    setpoint moves toward the step's goal by at most speed_limit * dt, from the first goal
    (None: the goals themselves). Where no goal moves faster, the goals come back unchanged.

    Computed a held goal at a time (a bench's goals change once per control tick): within one,
    the setpoint moves k steps' worth toward it, or reaches it."""
    if speed_limit is None or controls.shape[0] < 2:
        return controls
    step = speed_limit * dt
    if float(np.abs(np.diff(controls, axis=0)).max(initial=0.0)) <= step:
        return controls
    changes = np.flatnonzero(np.any(controls[1:] != controls[:-1], axis=1)) + 1
    bounds = np.concatenate([[0], changes, [controls.shape[0]]])
    out = np.empty(controls.shape, dtype=float)
    setpoint = controls[0].astype(float)
    for a, b in itertools.pairwise(bounds.tolist()):
        gap = controls[a] - setpoint
        moved = np.minimum(np.arange(1, b - a + 1)[:, None] * step, np.abs(gap))
        out[a:b] = setpoint + np.sign(gap) * moved
        setpoint = out[b - 1]
    return out


def control_sequence(
    params: np.ndarray,
    times: np.ndarray,
    path: ControlPath | None = None,
    perturbation: Perturbation | None = None,
) -> np.ndarray:
    """The setpoints of every step, shape (len(times), n_joints); the per-step default is
    exactly `wave_setpoints(params, times)`."""
    control = _held_sequence(params, times, path, perturbation)
    if path is None or path.speed_limit is None or times.size < 2:
        return control
    return slew(control, path.speed_limit, float(times[1] - times[0]))


def _held_sequence(
    params: np.ndarray, times: np.ndarray, path: ControlPath | None, perturbation: Perturbation | None
) -> np.ndarray:
    """The goals of every step: the wave as the path holds and delays it, with the noise."""
    if path is None or (path.rate_hz is None and path.delay_s == 0.0):
        if perturbation is None or perturbation.noise_rad == 0.0:
            return wave_setpoints(params, times)
        at, ticks = times, np.arange(times.size)
    else:
        at, ticks = path.sample_times(times)
    control = wave_setpoints(params, at)
    if perturbation is not None and perturbation.noise_rad > 0.0 and control.size:
        rng = np.random.default_rng(perturbation.noise_seed)
        noise = rng.normal(0.0, perturbation.noise_rad, size=(int(ticks[-1]) + 1, control.shape[1]))
        control = clamp_setpoints(control + noise[ticks])
    return control
