"""Progress into a log: bars on a terminal, plain lines at most every so often elsewhere.

A run of hours with stderr in a file (a cluster job, `2> run.log`) must leave a log a person
can read, not megabytes of progress-bar redraws.
"""

from __future__ import annotations

import sys
import time
from collections.abc import Callable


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
