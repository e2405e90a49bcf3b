"""Hardware test settings: reply windows for cross-process emulator tests, fake pacing."""

from __future__ import annotations

from helpers.clock import FakeClock
from modbot.hardware.pacing import RealTimePacer

#: Adapter latency (ms) for a client that is not in the emulator's process (a `modbot`
#: subprocess). The link waits 2 x latency + 2 ms for each reply, and the emulator answers
#: from a Python thread that a loaded machine may not schedule for tens of milliseconds, so
#: the window is a fifth of a second. Only absent servos ever wait it out. Clients in the
#: emulator's own process use ``PtyEmulator.serial_factory()`` instead, which needs no margin.
CROSS_PROCESS_LATENCY_MS = 100
#: The same reply window for a hardware config (its `reply_timeout_ms`), whose `latency_ms`
#: then stays the adapter latency the bus budget plans with (an in-process pty: none).
CROSS_PROCESS_REPLY_TIMEOUT_MS = 2 * CROSS_PROCESS_LATENCY_MS + 2


def fake_pacer(clock: FakeClock | None = None) -> RealTimePacer:
    """The real pacer on a fake clock: it keeps its schedule and nobody waits."""
    clock = clock or FakeClock()
    return RealTimePacer(clock=clock, sleep=clock.sleep)
