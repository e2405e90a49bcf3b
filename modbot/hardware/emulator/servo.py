"""One emulated Dynamixel servo: control-table memory, motion toward the goal, faults."""

from __future__ import annotations

import math
import threading
import time
from collections.abc import Callable
from dataclasses import dataclass

from modbot.hardware.control_tables import ServoModel

_TABLE_SIZE = 256


@dataclass
class Faults:
    """Faults to inject on one servo; counters count replies, -1 means 'always'.

    silent: no reply at all. corrupt: reply with a broken checksum/CRC. drop_bytes: reply
    with its last N bytes missing. error_bits: protocol 1.0 status error bits, or for
    protocol 2.0 the Hardware Error Status bits (the status then carries the alert flag).
    """

    silent: int = 0
    corrupt: int = 0
    drop_bytes: int = 0
    drop_count: int = 0
    error_bits: int = 0

    @staticmethod
    def _take(counter: int) -> tuple[bool, int]:
        if counter == 0:
            return False, 0
        return True, counter if counter < 0 else counter - 1


class EmulatedServo:
    """Control table in memory plus a first-order motion model running on real time.

    Present position moves toward the goal at the servo's moving speed (0 = the model's
    no-load speed) while torque is on. Every torque-enable write is recorded with its time
    in `torque_log`, so tests can prove that torque was released.
    """

    def __init__(
        self,
        servo_id: int,
        model: ServoModel,
        *,
        position: int | None = None,
        voltage: float = 12.0,
        temperature: int = 32,
        firmware: int = 44,
        clock: Callable[[], float] = time.monotonic,
    ) -> None:
        self.model = model
        self.memory = bytearray(_TABLE_SIZE)
        self.faults = Faults()
        self.torque_log: list[tuple[float, bool]] = []
        self.writes: list[tuple[str, int]] = []
        self._clock = clock
        self._lock = threading.RLock()
        self._pos = float(model.centre if position is None else position)
        self._last = clock()
        self._set("model_number", model.model_number)
        self._set("firmware_version", firmware)
        self._set("id", servo_id)
        self._set("baud_rate", 1 if model.protocol == 1 else 3)
        if model.protocol == 1:
            self._set("cw_angle_limit", 0)
            self._set("ccw_angle_limit", model.max_tick)
            self._set("max_torque", 1023)
            self._set("torque_limit", 1023)
            self._set("status_return_level", 2)
        else:
            self._set("operating_mode", 3)
            self._set("max_position_limit", model.max_tick)
            self._set("min_position_limit", 0)
            self._set("pwm_limit", 885)
            self._set("goal_pwm", 885)
            self._set("status_return_level", 2)
        self._set("present_temperature", temperature)
        self.set_voltage(voltage)
        self._set("goal_position", int(round(self._pos)))
        self._set("present_position", int(round(self._pos)))

    # --- memory ---------------------------------------------------------------------------
    def _set(self, name: str, value: int) -> None:
        address, size = self.model.field(name)
        self.memory[address : address + size] = (int(value) & ((1 << (8 * size)) - 1)).to_bytes(size, "little")

    def get(self, name: str) -> int:
        address, size = self.model.field(name)
        return int.from_bytes(self.memory[address : address + size], "little")

    @property
    def servo_id(self) -> int:
        return self.get("id")

    @property
    def torque_enabled(self) -> bool:
        return bool(self.get("torque_enable"))

    @property
    def position(self) -> float:
        """Present position in ticks (float, the motion model's state)."""
        with self._lock:
            self.update()
            return self._pos

    def set_voltage(self, volts: float) -> None:
        self._set(self.model.voltage_field, int(round(volts / self.model.voltage_unit)))

    def set_temperature(self, celsius: int) -> None:
        self._set("present_temperature", celsius)

    # --- motion ---------------------------------------------------------------------------
    def speed_ticks_per_s(self) -> float:
        units = self.get(self.model.speed_field)
        rad_s = (units * self.model.speed_unit_rpm * 2 * math.pi / 60.0) if units else self.model.max_speed_rad_s
        return min(rad_s, self.model.max_speed_rad_s) / self.model.rad_per_tick

    def update(self) -> None:
        with self._lock:
            now = self._clock()
            dt, self._last = now - self._last, now
            if self.torque_enabled and not self.faults.error_bits:
                goal = float(self.get("goal_position"))
                step = self.speed_ticks_per_s() * dt
                delta = goal - self._pos
                self._pos = goal if abs(delta) <= step else self._pos + math.copysign(step, delta)
            tick = int(round(self._pos))
            self._set("present_position", tick)
            moving = self.torque_enabled and abs(self.get("goal_position") - self._pos) > 0.5
            self._set("moving", int(moving))

    # --- instruction handlers ---------------------------------------------------------------
    def read(self, address: int, length: int) -> bytes:
        with self._lock:
            self.update()
            return bytes(self.memory[address : address + length])

    def write(self, address: int, data: bytes) -> None:
        with self._lock:
            self.update()
            end = address + len(data)
            self.memory[address:end] = data
            torque_addr = self.model.field("torque_enable")[0]
            if address <= torque_addr < end:
                self.torque_log.append((self._clock(), bool(self.memory[torque_addr])))
            goal_addr, goal_size = self.model.field("goal_position")
            if address <= goal_addr and goal_addr + goal_size <= end:
                self.writes.append(("goal_position", self.get("goal_position")))

    def reboot(self) -> None:
        with self._lock:
            self._set("torque_enable", 0)
            self.torque_log.append((self._clock(), False))
            self.faults.error_bits = 0
            self._set("hardware_error_status", 0) if self.model.protocol == 2 else None

    # --- faults ---------------------------------------------------------------------------
    def status_error(self) -> int:
        """Error byte of the next status packet (and protocol 2.0 hardware status)."""
        bits = self.faults.error_bits
        if self.model.protocol == 1:
            return bits & 0x7F
        self._set("hardware_error_status", bits)
        return 0x80 if bits else 0

    def shape_reply(self, packet: bytes) -> bytes:
        """Apply the injected reply faults to an outgoing status packet."""
        f = self.faults
        hit, f.silent = f._take(f.silent)
        if hit:
            return b""
        hit, f.corrupt = f._take(f.corrupt)
        if hit:
            packet = packet[:-1] + bytes([packet[-1] ^ 0x5A])
        hit, f.drop_count = f._take(f.drop_count)
        if hit and f.drop_bytes:
            packet = packet[: max(0, len(packet) - f.drop_bytes)]
        return packet
