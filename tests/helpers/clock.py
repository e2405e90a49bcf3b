"""A fake monotonic clock for RealTimePacer and the emulated servos: robot time without waiting."""

from __future__ import annotations

import threading


class FakeClock:
    """Time that passes only when something sleeps, plus `tick` per reading.

    The small tick models the code's own running time, so a busy-wait on the clock (the
    pacer spins the last half millisecond) always ends. Thread-safe: the pty emulator's
    thread reads it too.
    """

    def __init__(self, start: float = 1000.0, tick: float = 1e-5) -> None:
        self._now = start
        self.tick = tick
        self.slept = 0.0
        self._lock = threading.Lock()

    def __call__(self) -> float:
        with self._lock:
            self._now += self.tick
            return self._now

    def sleep(self, seconds: float) -> None:
        if seconds < 0:
            raise ValueError("sleep length must be non-negative")
        with self._lock:
            self._now += seconds
            self.slept += seconds

    def advance(self, seconds: float) -> None:
        """Let time pass without anyone sleeping (a stall, a slow transfer)."""
        with self._lock:
            self._now += seconds
