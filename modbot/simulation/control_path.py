"""How the wave's setpoints reach the simulated servos: per physics step (the paper), or as a
bench plays them (a zero-order hold at the bench's control rate and a dead time), and the
small perturbations of the transfer-risk check (friction, mass, a tick of setpoint noise).

Both are transformations of the precomputed control sequence (or of the compiled model),
so the evaluation keeps its one `mujoco.rollout`: the setpoint of step k is the wave at
the last control instant i / rate at or before k dt - delay (before the delay has passed,
the start pose: the wave at 0).
"""

from __future__ import annotations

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
    step) and applied `delay_s` seconds late."""

    rate_hz: float | None = None
    delay_s: float = 0.0

    def __post_init__(self) -> None:
        if self.rate_hz is not None and not (math.isfinite(self.rate_hz) and self.rate_hz > 0):
            raise ValueError(f"control rate must be a finite number > 0 Hz, got {self.rate_hz}")
        if not (math.isfinite(self.delay_s) and 0.0 <= self.delay_s <= MAX_DELAY_S):
            raise ValueError(f"control delay must be in [0, {MAX_DELAY_S:g}] s, got {self.delay_s}")

    @property
    def per_step(self) -> bool:
        """True for the paper's control: every step's own setpoint, no delay."""
        return self.rate_hz is None and self.delay_s == 0.0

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


def control_sequence(
    params: np.ndarray,
    times: np.ndarray,
    path: ControlPath | None = None,
    perturbation: Perturbation | None = None,
) -> np.ndarray:
    """The setpoints of every step, shape (len(times), n_joints); the per-step default is
    exactly `wave_setpoints(params, times)`."""
    if path is None or path.per_step:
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
