"""Progress into a log: bars on a terminal, plain lines at most every so often elsewhere.

A run of hours with stderr in a file (a cluster job, `2> run.log`) must leave a log a person
can read, not megabytes of progress-bar redraws.
"""

from __future__ import annotations

import sys
import time
from collections.abc import Callable
from typing import Any


class LogLines:
    """Whether progress is drawn as bars (stderr is a terminal) or written as plain lines
    (a log), and when the next plain line is due."""

    def __init__(
        self,
        enabled: bool,
        *,
        terminal: bool | None = None,
        clock: Callable[[], float] = time.monotonic,
        every: float = 30.0,
    ) -> None:
        terminal = sys.stderr.isatty() if terminal is None else terminal
        self.bars = enabled and terminal
        self.log = enabled and not terminal
        self.clock = clock
        self.every = every
        self.started = clock()
        self._last: float | None = None

    def due(self) -> float | None:
        """The seconds since the start when a log line is due now (it counts as written),
        else None (a terminal, quiet, or the last line was less than `every` ago)."""
        if not self.log:
            return None
        now = self.clock()
        if self._last is not None and now - self._last < self.every:
            return None
        self._last = now
        return now - self.started


class CountBar:
    """Progress of one long step counted in units (frames, runs): on a terminal a tqdm bar,
    in a log a plain line ("video: 120/661 frames after 30 s") at most every 30 s (`LogLines`).
    Called as on_progress(done, total); safe from several threads."""

    def __init__(self, what: str, unit: str, lines: LogLines) -> None:
        import threading

        self.what, self.unit, self.lines = what, unit, lines
        self.bar: Any = None
        self._lock = threading.Lock()

    def __call__(self, done: int, total: int) -> None:
        with self._lock:
            if self.lines.bars:
                if self.bar is None:
                    from tqdm import tqdm

                    self.bar = tqdm(total=total, unit=self.unit, desc=self.what, file=sys.stderr, leave=False)
                self.bar.total = total
                self.bar.update(done - self.bar.n)
                return
            elapsed = self.lines.due()
            if elapsed is not None:
                print(f"{self.what}: {done}/{total} {self.unit}s after {elapsed:.0f} s", file=sys.stderr, flush=True)

    def close(self) -> None:
        with self._lock:
            if self.bar is not None:
                self.bar.close()
                self.bar = None
