"""The rate guard of a play: achieved control rate and period jitter, live and at the end.

Fed the measured time of every tick actually sent. While playing it warns (once per dip)
when the rate over the last second falls below 90 % of the target; at the end it reports
the achieved rate, the period percentiles and the jitter, as ros2_control's controller
manager does for its loop.
"""

from __future__ import annotations

from collections import deque
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

WARN_BELOW = 0.9
WINDOW_S = 1.0


@dataclass(frozen=True)
class RateReport:
    """How the control loop kept time; periods in milliseconds."""

    target_hz: float
    ticks: int
    duration_s: float
    achieved_hz: float
    p50_ms: float
    p99_ms: float
    max_ms: float
    jitter_ms: float
    skipped_slots: int

    def summary(self) -> str:
        if self.ticks < 2:
            return f"{self.ticks} tick{'s' if self.ticks != 1 else ''} sent"
        return (
            f"{self.achieved_hz:.1f} Hz achieved (target {self.target_hz:.1f} Hz), period p50 {self.p50_ms:.1f} ms, "
            f"p99 {self.p99_ms:.1f} ms, jitter {self.jitter_ms:.2f} ms"
            + (f", {self.skipped_slots} late slots skipped" if self.skipped_slots else "")
        )


class RateGuard:
    """Collects tick times; calls on_warning when the recent rate dips below WARN_BELOW."""

    def __init__(self, target_hz: float, on_warning: Callable[[str], None] | None = None) -> None:
        self.target_hz = target_hz
        self.on_warning = on_warning
        self.times: list[float] = []
        self.skipped = 0
        self._recent: deque[float] = deque()
        self._low = False

    def tick(self, t: float) -> None:
        """A tick was sent at measured time t (s since the wave started)."""
        self.times.append(t)
        self._recent.append(t)
        while self._recent and self._recent[0] <= t - WINDOW_S:
            self._recent.popleft()
        if t < WINDOW_S:
            return
        rate = len(self._recent) / WINDOW_S
        low = rate < WARN_BELOW * self.target_hz
        if low and not self._low and self.on_warning is not None:
            self.on_warning(
                f"control rate {rate:.1f} Hz over the last second is below {WARN_BELOW:.0%} of the "
                f"planned {self.target_hz:.1f} Hz (the gait keeps its timing; it is sampled more coarsely)"
            )
        self._low = low

    def report(self, end: float | None = None) -> RateReport:
        """The loop's timing. duration_s is how long the gait was played: from the first tick
        to the last, whose setpoint is held one period (`end`, if given, instead)."""
        times = np.asarray(self.times)
        n = len(times)
        last = times[-1] + 1.0 / self.target_hz if n else 0.0
        duration = max((last if end is None else end) - times[0], 0.0) if n else 0.0
        periods = np.diff(times) * 1e3 if n > 1 else np.array([np.nan])
        return RateReport(
            target_hz=self.target_hz,
            ticks=n,
            duration_s=duration,
            achieved_hz=n / duration if duration > 0 else float("nan"),
            p50_ms=float(np.percentile(periods, 50)),
            p99_ms=float(np.percentile(periods, 99)),
            max_ms=float(np.max(periods)),
            jitter_ms=float(np.std(periods)),
            skipped_slots=self.skipped,
        )
