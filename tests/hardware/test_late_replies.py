"""Replies that miss their timeout and arrive during the next transfer.

On a bench this happens when the adapter's USB latency timer is longer than the link
assumes, or the host stalls; each reply is then read as the answer to the next instruction.
The result must be an ordinary failed try (and in the end a one-line error), never a crash.
"""

from __future__ import annotations

import pytest

from modbot.hardware.dynamixel_bus import DynamixelBus
from modbot.hardware.dynamixel_link import DynamixelLink
from modbot.hardware.emulator import EmulatedBus, FakeSerial
from modbot.hardware.errors import BusMismatchError


class LateSerial(FakeSerial):
    """Every reply is delivered one transfer late (after the SDK has flushed its input)."""

    def __init__(self, bus: EmulatedBus, port: str, baudrate: int) -> None:
        super().__init__(bus, port, baudrate)
        self._held = b""

    def write(self, data: bytes | list[int]) -> int:
        raw = bytes(data)
        self._rx += self._held
        self._held = self.bus.feed(raw)
        return len(raw)


def _late_factory(bus: EmulatedBus):  # type: ignore[no-untyped-def]
    return lambda port, baudrate: LateSerial(bus, port, baudrate)


def test_late_ping_replies_make_a_servo_absent_not_a_crash() -> None:
    emulated = EmulatedBus.with_ids([1], "AX-18A")
    link = DynamixelLink("late0", latency_ms=0.5, serial_factory=_late_factory(emulated))
    link.open()
    try:
        # the SDK's ping takes a late ping status for its model-number read: too short
        assert link.ping(1) is None
    finally:
        link.close()
    on_time = DynamixelLink("fake0", latency_ms=0.5,
                            serial_factory=lambda p, b: FakeSerial(emulated, p, b))
    on_time.open()
    try:
        assert on_time.ping(1) == emulated.servo(1).get("model_number")
    finally:
        on_time.close()


def test_verify_on_late_replies_is_a_mismatch_error(make_channels) -> None:
    emulated = EmulatedBus.with_ids([1, 2], "AX-18A")
    bus = DynamixelBus("late0", make_channels([1, 2]), latency_ms=0.5,
                       serial_factory=_late_factory(emulated))
    with pytest.raises(BusMismatchError, match="missing ID 1, 2"), bus:
        bus.verify()
