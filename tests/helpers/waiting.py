"""Deterministic synchronisation for tests that watch another thread or process."""

from __future__ import annotations

import time
from collections.abc import Callable
from typing import TypeVar

T = TypeVar("T")

#: Only a safety net for a hung test on a loaded machine; no test passes *because* of it.
SAFETY_TIMEOUT = 120.0


def wait_until(condition: Callable[[], T], what: str, *, timeout: float = SAFETY_TIMEOUT, interval: float = 0.005) -> T:
    """Poll `condition` until it returns something truthy and return that.

    The test states what it waits for (a row in a store, a line on a pipe) instead of
    sleeping a guessed time; `timeout` only turns a hang into a failure naming `what`.
    """
    deadline = time.monotonic() + timeout
    while True:
        value = condition()
        if value:
            return value
        if time.monotonic() > deadline:
            raise AssertionError(f"gave up after {timeout:.0f} s waiting for {what}")
        time.sleep(interval)
