"""Replies that are late, or that only look late because this process was stalled.

A reply that misses its timeout (the adapter's USB latency timer is longer than the link
assumes) arrives during the next transfer and is read as the answer to the next
instruction: that must be an ordinary failed try, never a crash. A reply that arrived in
time while the host was stalled must not count as missing at all.
"""

from __future__ import annotations

import time

import pytest

from modbot.hardware.dynamixel.bus import BusSettings, DynamixelBus
from modbot.hardware.dynamixel.link import DynamixelLink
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
    on_time = DynamixelLink("fake0", latency_ms=0.5, serial_factory=lambda p, b: FakeSerial(emulated, p, b))
    on_time.open()
    try:
        assert on_time.ping(1) == emulated.servo(1).get("model_number")
    finally:
        on_time.close()


def test_verify_on_late_replies_is_a_mismatch_error(make_channels) -> None:
    emulated = EmulatedBus.with_ids([1, 2], "AX-18A")
    settings = BusSettings(latency_ms=0.5)
    bus = DynamixelBus("late0", make_channels([1, 2]), settings, serial_factory=_late_factory(emulated))
    with pytest.raises(BusMismatchError, match="missing ID 1, 2"), bus:
        bus.verify()


class StalledHostSerial(FakeSerial):
    """The first read after each instruction finds nothing and returns only after the
    reply window has passed, by when the reply is complete in the buffer."""

    def __init__(self, bus: EmulatedBus, port: str, baudrate: int) -> None:
        super().__init__(bus, port, baudrate)
        self._stall = False

    def write(self, data: bytes | list[int]) -> int:
        self._stall = True
        return super().write(data)

    def read(self, size: int = 1) -> bytes:
        if self._stall:
            self._stall = False
            time.sleep(0.02)  # > the 2 x 1 + 2 ms window: a lower bound, no race
            return b""
        return super().read(size)


def test_a_reply_waiting_after_a_host_stall_is_read_not_timed_out() -> None:
    emulated = EmulatedBus.with_ids([1], "AX-18A")
    link = DynamixelLink(
        "stall0", latency_ms=1.0, retries=1, serial_factory=lambda p, b: StalledHostSerial(emulated, p, b)
    )
    link.open()
    try:
        assert link.ping(1) == emulated.servo(1).get("model_number")
        assert link.read(1, emulated.servo(1).model, "present_position") == 512
    finally:
        link.close()
