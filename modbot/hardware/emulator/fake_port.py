"""An in-process serial object wired straight to an EmulatedBus, for fast unit tests.

Pass ``FakeSerialFactory(bus)`` as ``serial_factory`` to DynamixelLink / DynamixelBus: the
SDK's packet code runs unchanged, only the wire is replaced by a function call.

Without a clock every reply is readable at once and the baud rate is not checked. With one (``FakeSerialFactory(bus,
clock=clock)``), replies become readable when the bus's timing says, and a read that finds
nothing waits on the clock like pyserial's 1 ms read timeout: a virtual clock then jumps to
the moment the bytes arrive, so bus timing is exact and costs no real time, and only
servos at the port's baud rate hear it. Give the link
and the bus the same clock. A vanished bus raises pyserial's SerialException, as an
unplugged adapter does.
"""

from __future__ import annotations

import serial

from modbot.hardware.emulator.bus import EmulatedBus
from modbot.hardware.emulator.timing import Clock, Reply

#: pyserial's read timeout as modbot opens real ports (hardware.dynamixel.port.open_serial).
READ_TIMEOUT_S = 0.001


class FakeSerial:
    """The subset of pyserial's Serial the Dynamixel SDK uses."""

    def __init__(self, bus: EmulatedBus, port: str, baudrate: int, clock: Clock | None = None) -> None:
        self.bus, self.port, self.baudrate = bus, port, baudrate
        self.clock = clock
        self._rx = bytearray()
        self._pending: list[Reply] = []
        self.is_open = True

    def _check(self) -> None:
        if self.bus.vanished:
            raise serial.SerialException(
                f"read failed: device reports readiness to read but returned no data ({self.port} disconnected)"
            )

    def _deliver(self) -> None:
        if not self._pending:
            return
        now = self.clock() if self.clock is not None else float("inf")
        while self._pending and self._pending[0].due <= now:
            self._rx += self._pending.pop(0).data

    @property
    def in_waiting(self) -> int:
        self._check()
        self._deliver()
        return len(self._rx)

    def reset_input_buffer(self) -> None:
        self._check()
        self._deliver()
        self._rx.clear()  # bytes still on their way arrive later, as on a real port

    def write(self, data: bytes | list[int]) -> int:
        self._check()
        raw = bytes(data)
        if self.clock is None:
            self._rx += self.bus.feed(raw)
        else:
            self._pending += self.bus.respond(raw, self.clock(), self.baudrate)
            self._pending.sort(key=lambda r: r.due)
        return len(raw)

    def read(self, size: int = 1) -> bytes:
        self._check()
        self._deliver()
        if self.clock is not None and len(self._rx) < size:
            deadline = self.clock() + READ_TIMEOUT_S
            while len(self._rx) < size:
                now = self.clock()
                due = self._pending[0].due if self._pending else None
                if due is None or due > deadline:
                    if deadline > now:
                        self.clock.sleep(deadline - now)
                    self._deliver()
                    break
                if due > now:
                    self.clock.sleep(due - now)
                self._deliver()
        out = bytes(self._rx[:size])
        del self._rx[:size]
        return out

    def close(self) -> None:
        self.is_open = False


class FakeSerialFactory:
    """Callable (port, baudrate) -> FakeSerial; remembers the serial objects it made."""

    def __init__(self, bus: EmulatedBus, clock: Clock | None = None) -> None:
        self.bus = bus
        self.clock = clock
        self.opened: list[FakeSerial] = []

    def __call__(self, port: str, baudrate: int) -> FakeSerial:
        ser = FakeSerial(self.bus, port, baudrate, self.clock)
        self.opened.append(ser)
        return ser
