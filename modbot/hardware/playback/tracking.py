"""How closely the servos followed their goals in one play: per joint, from its PlaybackLog.

The error of a joint is its measured angle minus the goal of the same tick (the goal sent
just before the read-back), over the ticks where the joint was read: failed ticks and the
joints a rotating read-back skipped (NaN) do not count. RMS and max say how far the servo
was from where it was told to be; the lag says how late it got there: the delay that best
lines the measured angles up with the commanded trajectory, by cross-correlation (the
commanded setpoints interpolated linearly between ticks, shifted on a grid finer than a
tick, the peak refined by a parabola through its neighbours).
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np

from modbot.hardware.playback.loop import PlaybackLog

#: Longest lag looked for (s): far above a servo's, far below a gait's period (>= pi s).
MAX_LAG_S = 0.5
#: Lag grid steps per control period (sub-tick resolution before the parabola).
STEPS_PER_TICK = 8
#: Below this spread (rad) a joint's goals barely move: no lag can be measured.
MIN_SPREAD_RAD = 1e-3


@dataclass(frozen=True)
class JointTracking:
    """One joint's tracking: samples used, RMS and max |error| (rad), lag (s; None if its
    goals did not move enough to tell)."""

    servo_id: int
    samples: int
    rms: float
    max: float
    lag: float | None

    def text(self) -> str:
        if self.samples == 0:
            return f"ID {self.servo_id}: not measured"
        lag = "lag -" if self.lag is None else f"lag {1000 * self.lag:.0f} ms"
        return f"ID {self.servo_id}: RMS {self.rms:.3f} rad, max {self.max:.3f} rad, {lag} ({self.samples} samples)"

    def to_dict(self) -> dict[str, Any]:
        return {
            "id": self.servo_id,
            "samples": self.samples,
            "rms_rad": _finite(self.rms),
            "max_rad": _finite(self.max),
            "lag_s": self.lag,
        }


def _finite(value: float) -> float | None:
    return value if math.isfinite(value) else None


def errors(log: PlaybackLog) -> np.ndarray:
    """(T, J) measured minus commanded angle per tick (rad), NaN where not measured."""
    measured = np.where(_failed(log)[:, None], np.nan, log.measured)
    return np.asarray(measured - log.commanded, dtype=float)


def _failed(log: PlaybackLog) -> np.ndarray:
    return log.failed if log.failed is not None else np.zeros(len(log.times), dtype=bool)


def _sample_times(log: PlaybackLog) -> np.ndarray:
    if log.sampled is not None:
        return log.sampled
    return np.broadcast_to(log.times[:, None], log.measured.shape)  # an old log: the tick times


def lag_by_correlation(
    command_times: np.ndarray,
    commanded: np.ndarray,
    sample_times: np.ndarray,
    measured: np.ndarray,
    *,
    max_lag: float = MAX_LAG_S,
    step: float,
) -> float | None:
    """The delay tau in [0, max_lag] maximising the correlation of measured(t) with
    commanded(t - tau); None when the commanded signal is (nearly) constant."""
    if commanded.size < 3 or np.ptp(commanded) < MIN_SPREAD_RAD:
        return None
    keep = sample_times >= command_times[0] + max_lag
    ts, ms = sample_times[keep], measured[keep]
    if ts.size < 3 or np.ptp(ms) < MIN_SPREAD_RAD:
        return None
    lags = np.arange(0.0, max_lag + step / 2, step)
    shifted = np.vstack([np.interp(ts - tau, command_times, commanded) for tau in lags])
    a = shifted - shifted.mean(axis=1, keepdims=True)
    b = ms - ms.mean()
    denom = np.sqrt((a * a).sum(axis=1) * (b * b).sum())
    corr = np.where(denom > 0, (a @ b) / np.where(denom > 0, denom, 1.0), -np.inf)
    k = int(np.argmax(corr))
    if 0 < k < len(lags) - 1:
        left, mid, right = corr[k - 1], corr[k], corr[k + 1]
        curve = left - 2 * mid + right
        if curve < 0:
            return float(lags[k] + step * 0.5 * (left - right) / curve)
    return float(lags[k])


def track(log: PlaybackLog, ids: Sequence[int], max_lag: float = MAX_LAG_S) -> tuple[JointTracking, ...]:
    """Every joint's tracking over the play in `log` (joint order = `ids`)."""
    err = errors(log)
    when = _sample_times(log)
    period = float(np.median(np.diff(log.times))) if len(log.times) > 1 else 0.02
    step = max(period / STEPS_PER_TICK, 1e-4)
    out = []
    for j, servo_id in enumerate(ids):
        valid = np.isfinite(err[:, j]) & np.isfinite(when[:, j])
        e = err[valid, j]
        if not e.size:
            out.append(JointTracking(servo_id, 0, math.nan, math.nan, None))
            continue
        lag = lag_by_correlation(
            log.times, log.commanded[:, j], when[valid, j], log.measured[valid, j], max_lag=max_lag, step=step
        )
        out.append(JointTracking(servo_id, int(e.size), float(np.sqrt(np.mean(e**2))), float(np.abs(e).max()), lag))
    return tuple(out)
