"""The serial port under a Dynamixel link: opening it (with advice when it cannot be), the
SDK's port handler with an injectable serial object, clock and reply window, and the
bytes of a packet (little-endian fields, a SYNC_WRITE's length on the wire)."""

from __future__ import annotations

import errno
import os
import time
from collections.abc import Callable, Iterable
from typing import Any

import dynamixel_sdk as sdk
import serial

from modbot.hardware.errors import PortError

SerialFactory = Callable[[str, int], Any]

#: Baud rates the SDK's port handler accepts.
SUPPORTED_BAUDRATES = (
    9600,
    19200,
    38400,
    57600,
    115200,
    230400,
    460800,
    500000,
    576000,
    921600,
    1000000,
    1152000,
    2000000,
    2500000,
    3000000,
    3500000,
    4000000,
)


def open_serial(port: str, baudrate: int) -> serial.Serial:
    """Open a serial port for the SDK, turning OS errors into advice on what to check."""
    if not os.path.exists(port):
        raise PortError(
            f"serial port {port} does not exist: is the U2D2/USB2Dynamixel plugged in? "
            "(check `ls /dev/ttyUSB* /dev/ttyACM*`)"
        )
    try:
        # timeout: block up to 1 ms for the bytes asked for, instead of the SDK's busy spin;
        # exclusive: fail fast if another program already holds the port.
        return serial.Serial(port=port, baudrate=baudrate, bytesize=serial.EIGHTBITS, timeout=0.001, exclusive=True)
    except serial.SerialException as exc:
        code = exc.errno
        if code in (errno.EACCES, errno.EPERM):
            raise PortError(
                f"permission denied on {port}: add your user to the 'dialout' group "
                "(sudo usermod -aG dialout $USER, then log in again)"
            ) from None
        if code in (errno.EBUSY, errno.EAGAIN) or "lock" in str(exc).lower():
            raise PortError(
                f"serial port {port} is busy: another program (another modbot, the Dynamixel "
                "Wizard, a serial monitor) is holding it; close it and retry"
            ) from None
        raise PortError(f"cannot open serial port {port}: {exc}") from None


class PortHandler(sdk.PortHandler):
    """SDK port handler with an injectable serial object, clock and reply window.

    The SDK hard-codes a 16 ms USB latency timer in its reply timeout; with a U2D2 whose
    latency timer is set to 1 ms (or an emulator) a shorter wait makes scans fast.
    reply_timeout_ms, when given, replaces the SDK's 2 x latency + 2 ms margin (the window
    is then that plus the packet's own wire time). Timeouts are measured on `clock`
    (seconds, monotonic by default) instead of the wall clock, so an emulated bus on a
    virtual clock times out exactly where a real one would.
    """

    is_open: bool  # set by the SDK's base class

    def __init__(
        self,
        port_name: str,
        serial_factory: SerialFactory,
        latency_ms: float,
        clock: Callable[[], float] = time.monotonic,
        reply_timeout_ms: float | None = None,
    ) -> None:
        super().__init__(port_name)
        self._serial_factory = serial_factory
        self.latency_ms = latency_ms
        self.reply_timeout_ms = reply_timeout_ms
        self._clock = clock
        self._read_after_timeout = False

    def getCurrentTime(self) -> float:
        return self._clock() * 1000.0

    def setupPort(self, cflag_baud: int) -> bool:
        if self.is_open:
            self.closePort()
        self.ser = self._serial_factory(self.port_name, self.baudrate)
        self.is_open = True
        self.ser.reset_input_buffer()
        self.tx_time_per_byte = (1000.0 / self.baudrate) * 10.0
        return True

    def setPacketTimeout(self, packet_length: int) -> None:
        self.packet_start_time = self.getCurrentTime()
        margin = 2.0 * self.latency_ms + 2.0 if self.reply_timeout_ms is None else self.reply_timeout_ms
        self.packet_timeout = self.tx_time_per_byte * packet_length + margin
        self._read_after_timeout = False

    def setPacketTimeoutMillis(self, msec: float) -> None:
        super().setPacketTimeoutMillis(msec)
        self._read_after_timeout = False

    def isPacketTimeout(self) -> bool:
        """The SDK looks at the clock after a read came back short. If this process was
        stalled in between (a busy host), the reply may be complete in the input buffer by
        now: read it once more before calling it a timeout (once per transfer, so a line
        that never falls silent still times out)."""
        if not super().isPacketTimeout():
            return False
        if self._read_after_timeout or not self.ser.in_waiting:
            return True
        self._read_after_timeout = True
        return False


#: Bits one byte takes on the wire (8N1: start, 8 data, stop).
BITS_PER_BYTE = 10


def sync_write_bytes(protocol: int, servos: int, size: int) -> int:
    """Length of a SYNC_WRITE packet of `size` bytes to each of `servos` servos (e-Manual):
    1.0: FF FF ID LEN INST ADDR SIZE (ID data)... SUM; 2.0: FF FF FD 00 ID LEN(2) INST
    ADDR(2) SIZE(2) (ID data)... CRC(2)."""
    return (8 if protocol == 1 else 14) + servos * (1 + size)


def le_bytes(value: int, size: int) -> list[int]:
    return [(value >> (8 * i)) & 0xFF for i in range(size)]


def from_le(data: Iterable[int]) -> int:
    """Little-endian unsigned integer from bytes."""
    return sum(int(b) << (8 * i) for i, b in enumerate(data))


def to_signed(value: int, size: int) -> int:
    bits = 8 * size
    return value - (1 << bits) if value & (1 << (bits - 1)) else value
