"""Hardware test settings: reply windows for cross-process emulator tests, fake pacing."""

from __future__ import annotations

from helpers.clock import FakeClock
from modbot.hardware.channels import ServoChannel
from modbot.hardware.control_tables import get_model
from modbot.hardware.dynamixel_bus import DynamixelBus
from modbot.hardware.emulator import BusTiming, EmulatedBus, FakeSerialFactory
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


def timed_bench(
    ids: list[int],
    model: str = "AX-18A",
    *,
    latency_s: float = 0.0,
    clock: FakeClock | None = None,
    **bus_options: object,
) -> tuple[EmulatedBus, DynamixelBus, FakeClock]:
    """An emulated bench with real bus timing on a virtual clock: the servos, the wire, the
    adapter's latency and the host all keep time on `clock`, which only moves while someone
    waits. Exact, instant, and the same on a loaded machine."""
    clock = clock or FakeClock(tick=1e-6)
    emulated = EmulatedBus.with_ids(ids, model, clock=clock, timing=BusTiming(latency_s=latency_s))
    spec = get_model(model)
    bus_options.setdefault("latency_ms", max(1.0, latency_s * 1000.0))
    bus = DynamixelBus(
        "bench0",
        [ServoChannel(i, spec) for i in ids],
        serial_factory=FakeSerialFactory(emulated, clock=clock),
        clock=clock,
        **bus_options,  # type: ignore[arg-type]
    )
    return emulated, bus, clock
