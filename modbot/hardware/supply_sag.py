"""When a sagging supply stops a play: a sustained sag, or one below the servo's own alarm.

A foot pushing through its stance draws several servos' stall currents for a moment, and a
bench supply behind its cable sags under it for that moment. The dip does no harm: a servo
runs, weaker, down to its own input-voltage alarm (its factory Min Voltage Limit: 6.0 V on the
AX-12A/18A and the XL430, 9.5 V on the XM430 and XM540), and the AX's factory Alarm
Shutdown does not even drop the torque there. What the datasheet's input range (AX 9-12 V)
protects is rated performance, sustained: a servo supplied below its minimum for a while is
weak through the whole gait, and a supply held there is overloaded. So a play stops when the
voltage a servo reads, averaged over the last `window_s` (SAG_WINDOW_S by default: longer than
a stance, shorter than the gait cycles the search makes, 0.5-2 s), is below the datasheet's
minimum, or when a single read is below the servo's own alarm. The mean counts once a whole
window has been read (a play's first dip is a dip like any other; the supply at rest was checked
before the play started).

One rule for the bench (hardware/playback/limits.py: each servo's reads, at the times they were
made) and the evaluation (simulation/protection.py: the simulated bus voltage of every step).
"""

from __future__ import annotations

import math
from collections import deque

import numpy as np

#: How long the supply must stay below the minimum, on average, to stop a play (s).
SAG_WINDOW_S = 1.0
#: Times this close are equal (a simulation's steps are multiples of a float time step).
TIME_TOL = 1e-9


def first_sag(times: np.ndarray, volts: np.ndarray, minimum: float, floor: float, window_s: float) -> int | None:
    """Index of the first read (times ascending, s; volts, V) at which the play stops: the
    reads over the last `window_s` up to it average below `minimum` (a window of 0: the read
    itself), a whole window after the first read, or the read is below `floor`. None: the
    supply never stops it."""
    t = np.asarray(times, dtype=float)
    v = np.asarray(volts, dtype=float)
    if v.size == 0:
        return None
    sums = np.concatenate(([0.0], np.cumsum(v)))
    start = np.searchsorted(t, t - window_s, side="right") if window_s > 0 else np.arange(v.size)
    stop = np.arange(1, v.size + 1)
    mean = (sums[stop] - sums[start]) / (stop - start)
    full = t - t[0] >= window_s - TIME_TOL
    low = np.flatnonzero((full & (mean < minimum)) | (v < floor))
    return int(low[0]) if low.size else None


class SagWatch:
    """`first_sag` one read at a time, for one servo (the bench's reads arrive during a play)."""

    def __init__(self, minimum: float, floor: float, window_s: float) -> None:
        self.minimum, self.floor, self.window_s = minimum, floor, window_s
        self._reads: deque[tuple[float, float]] = deque()
        self._first = math.nan

    def mean(self) -> float:
        """The mean of the reads in the window (NaN before the first)."""
        return sum(v for _, v in self._reads) / len(self._reads) if self._reads else math.nan

    def add(self, t: float, volts: float) -> bool:
        """A read of this servo at t (s): True when it stops the play."""
        while self._reads and self._reads[0][0] <= t - self.window_s:
            self._reads.popleft()
        self._reads.append((t, volts))
        if math.isnan(self._first):
            self._first = t
        full = t - self._first >= self.window_s - TIME_TOL
        return volts < self.floor or (full and self.mean() < self.minimum)
