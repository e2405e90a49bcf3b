"""When the bytes of an emulated bus become available to the host: the wire and the adapter.

One model for every way the emulator is used. A byte is 10 bits on the wire (8N1) at the
host's baud rate; the bus is half duplex, so an instruction waits for the wire to be free.
A servo starts its status packet its Return Delay Time (register x 2 us) after the
instruction ends, or after the previous servo's status in a SYNC_READ; the adapter then
holds each status packet for its latency (an FTDI latency timer: 16 ms at factory
settings, 1 ms when lowered) before the host can read it. Writes from the host are not
delayed: a USB adapter sends them at once.

Times are seconds on whatever clock the caller uses: the pty server passes
``time.monotonic()``, an in-process :class:`~modbot.hardware.emulator.fake_port.FakeSerial`
passes its (usually virtual) clock, so a test can make time pass only while the host waits.
"""

from __future__ import annotations

from dataclasses import dataclass

from modbot.hardware.pacing import Clock, RealClock

__all__ = ["BITS_PER_BYTE", "DEFAULT_BAUD", "BusTiming", "Clock", "RealClock", "Reply"]

#: Bits a byte takes on the wire: start bit, 8 data bits, stop bit.
BITS_PER_BYTE = 10
#: The baud rate assumed when the host's is unknown (the bus default of both families).
DEFAULT_BAUD = 1_000_000


@dataclass(frozen=True)
class BusTiming:
    """Wire and adapter timing of one emulated bus (see the module docstring).

    latency_s: how long the adapter holds each status packet before the host sees it.
    baudrate: the wire's baud rate when the host does not say (``EmulatedBus.feed``).
    """

    latency_s: float = 0.0
    baudrate: int = DEFAULT_BAUD

    def __post_init__(self) -> None:
        if not 0.0 <= self.latency_s < 10.0:
            raise ValueError(f"latency must be in [0, 10) s, got {self.latency_s}")
        if self.baudrate <= 0:
            raise ValueError(f"baud rate must be > 0, got {self.baudrate}")

    def byte_time(self, host_baud: float | None = None) -> float:
        """Seconds one byte takes on the wire at the host's baud rate (or the default)."""
        return BITS_PER_BYTE / float(host_baud or self.baudrate)


@dataclass(frozen=True)
class Reply:
    """Status bytes and the time the host can first read them."""

    due: float
    data: bytes
