"""The bench excitation of one servo: holds, steps and chirps inside its limits.

Steps (small ones for the dead band and the compliance, large ones for the top speed) are
commanded as steps: the servo's own speed limit, written from the hardware config, governs
how fast it gets there. Chirps (a sine sweeping up in frequency) test how the servo follows
a moving goal; their commanded speed never exceeds the configured speed limit. Everything
stays inside the joint's limits with a margin, and starts and ends at rest at the centre.
`play()` plays it like a gait (time-true, ramped, torque released on every way out).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

#: Share of the joint's half-range kept free at each end.
MARGIN = 0.1
#: Step levels, as fractions of the usable half-range from the centre.
STEP_LEVELS = (0.5, -0.5, 0.15, -0.15, 0.05, -0.05, 0.9, -0.9, 0.3, 0.0)
#: Default length of an excitation (s).
DEFAULT_SECONDS = 30.0
#: The shortest excitation that still has every part (s).
MIN_SECONDS = 6.0


@dataclass(frozen=True)
class Segment:
    """From `start` for `length` s: hold `level`, or sweep a chirp of `amplitude` around it
    from `f0` to `f1` Hz (linear in time)."""

    start: float
    length: float
    level: float
    amplitude: float = 0.0
    f0: float = 0.0
    f1: float = 0.0

    def at(self, t: np.ndarray) -> np.ndarray:
        if self.amplitude == 0.0:
            return np.full_like(t, self.level)
        tau = t - self.start
        phase = 2 * math.pi * (self.f0 * tau + (self.f1 - self.f0) * tau**2 / (2 * self.length))
        return np.asarray(self.level + self.amplitude * np.sin(phase))


class Excitation:
    """Setpoints of one joint from time (the interface `play` needs, like WaveController)."""

    def __init__(self, segments: list[Segment]) -> None:
        self.segments = segments
        self._starts = np.array([s.start for s in segments])

    @property
    def n_joints(self) -> int:
        return 1

    @property
    def duration(self) -> float:
        last = self.segments[-1]
        return last.start + last.length

    def setpoints(self, t: float | np.ndarray) -> np.ndarray:
        """Goal(s) at time(s) t: shape (1,) for a scalar, (len(t), 1) for an array."""
        tt = np.atleast_1d(np.asarray(t, dtype=float))
        index = np.clip(np.searchsorted(self._starts, tt, side="right") - 1, 0, len(self.segments) - 1)
        out = np.empty_like(tt)
        for k, seg in enumerate(self.segments):
            mask = index == k
            if mask.any():
                out[mask] = seg.at(tt[mask])
        return out.reshape(1) if np.ndim(t) == 0 else out.reshape(-1, 1)

    def start_pose(self) -> np.ndarray:
        return self.setpoints(0.0)

    def max_speed(self) -> float:
        """Largest commanded speed of the chirps (rad/s); steps are steps."""
        return max((2 * math.pi * s.amplitude * max(s.f0, s.f1) for s in self.segments), default=0.0)


def excitation(limits: tuple[float, float], speed_limit: float, seconds: float = DEFAULT_SECONDS) -> Excitation:
    """The excitation for a joint with these limits (rad) and speed limit (rad/s), `seconds`
    long (>= MIN_SECONDS): a hold, the steps, a large and a small chirp (whole cycles, so each
    ends at the centre without a jump), a hold to the end."""
    lo, hi = limits
    if not (math.isfinite(lo) and math.isfinite(hi) and lo < hi):
        raise ValueError(f"joint limits must be finite and increasing, got {limits}")
    if not (math.isfinite(speed_limit) and speed_limit > 0):
        raise ValueError(f"speed limit must be > 0, got {speed_limit}")
    if not (math.isfinite(seconds) and seconds >= MIN_SECONDS):
        raise ValueError(f"an excitation needs at least {MIN_SECONDS:g} s, got {seconds}")
    centre, half = (lo + hi) / 2, (1 - MARGIN) * (hi - lo) / 2
    scale = seconds / DEFAULT_SECONDS
    segments: list[Segment] = []
    t = 0.0

    def add(length: float, level: float, amplitude: float = 0.0, f0: float = 0.0, f1: float = 0.0) -> None:
        nonlocal t
        segments.append(Segment(t, length, level, amplitude, f0, f1))
        t += length

    add(1.0 * scale, centre)
    for level in STEP_LEVELS:
        add(1.0 * scale, centre + level * half)
    for share, f0, f1, length in ((0.6, 0.2, 2.0, 9.0), (0.15, 0.3, 3.0, 7.0)):
        amplitude = min(share * half, 0.95 * speed_limit / (2 * math.pi * f1))  # commanded speed <= the limit
        cycles = max(1, math.floor(length * scale * (f0 + f1) / 2))  # whole cycles: it ends at the centre
        add(cycles / ((f0 + f1) / 2), centre, amplitude, f0, f1)
    add(seconds - t, centre)
    return Excitation(segments)
