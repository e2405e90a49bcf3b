"""ServoBus on real Dynamixel servos through dynamixel_sdk + pyserial.

Protocol 1.0 (AX-12A/AX-18A): goals in one SYNC_WRITE, state read servo by servo (one block
read of present position .. temperature each). Protocol 2.0 (XL430/XM430): SYNC_WRITE for
goals and one SYNC_READ for the state block. Torque switches are acknowledged writes to each
servo so "torque off" is confirmed, never assumed.
"""

from __future__ import annotations

import math
from collections.abc import Sequence

import numpy as np

from modbot.errors import HardwareError
from modbot.hardware.bus import JointState, ServoBus
from modbot.hardware.channels import ServoChannel
from modbot.hardware.control_tables import ServoModel, model_name
from modbot.hardware.dynamixel_link import (
    DynamixelLink,
    SerialFactory,
    from_le,
    to_signed,
)
from modbot.hardware.errors import CommError
from modbot.hardware.pacing import RealTimePacer

#: First and last field of the per-tick state block of each protocol.
_STATE_BLOCK = {1: ("present_position", "present_temperature"), 2: ("present_load", "present_temperature")}


def _field_value(model: ServoModel, block: Sequence[int], start: int, name: str, signed: bool = False) -> int:
    address, size = model.field(name)
    value = from_le(block[address - start : address - start + size])
    return to_signed(value, size) if signed else value


class DynamixelBus(ServoBus):
    """Dynamixel servos on one serial port, all speaking the same protocol.

    speed_limit (rad/s) and torque_limit (fraction of maximum, 0..1) are written to every
    servo each time torque is enabled; None leaves the servo's own setting.
    """

    def __init__(
        self,
        port: str,
        channels: Sequence[ServoChannel],
        *,
        baudrate: int = 1_000_000,
        retries: int = 3,
        latency_ms: float = 16.0,
        speed_limit: float | None = None,
        torque_limit: float | None = None,
        serial_factory: SerialFactory | None = None,
        pacer: RealTimePacer | None = None,
    ) -> None:
        super().__init__(channels)
        protocols = {c.model.protocol for c in self.channels}
        if len(protocols) != 1:
            raise ValueError("all servos on one bus must speak the same protocol")
        self.protocol = protocols.pop()
        if speed_limit is not None and speed_limit <= 0:
            raise ValueError("speed_limit must be > 0 rad/s")
        if torque_limit is not None and not 0 < torque_limit <= 1:
            raise ValueError("torque_limit must be in (0, 1]")
        self.port = port
        self.speed_limit, self.torque_limit = speed_limit, torque_limit
        self.link = DynamixelLink(
            port,
            protocol=self.protocol,
            baudrate=baudrate,
            retries=retries,
            latency_ms=latency_ms,
            serial_factory=serial_factory,
        )
        self._pacer = pacer or RealTimePacer()
        self._state_start, self._state_end = _STATE_BLOCK[self.protocol]

    # --- lifecycle ------------------------------------------------------------------------
    def open(self) -> None:
        """Open the serial port and restart the pacing schedule (robot time 0 is now)."""
        self.link.open()
        self._pacer.reset()

    def close(self) -> None:
        """Close the serial port (torque is the caller's: `with bus:` releases it first)."""
        self.link.close()

    # --- checks ---------------------------------------------------------------------------
    def _probe(self, ids: Sequence[int]) -> dict[int, str | None]:
        """Ping each ID (bounded retries): its model name, None where nothing answers."""
        found: dict[int, str | None] = {}
        for servo_id in ids:
            number = self.link.ping(servo_id)
            found[servo_id] = None if number is None else model_name(number)
        return found

    def _mismatch_prefix(self) -> str:
        return f"{self.port}: servos do not match the robot"

    # --- torque ---------------------------------------------------------------------------
    def set_torque(self, enabled: bool) -> None:
        """Acknowledged torque writes; releasing tries every servo and reports all failures."""
        if enabled:
            self._prepare_for_torque()
            for channel in self.channels:
                self.link.write(channel.servo_id, channel.model, "torque_enable", 1)
            return
        failures: list[str] = []
        for channel in self.channels:  # try every servo even if one fails
            try:
                self.link.write(channel.servo_id, channel.model, "torque_enable", 0, check_errors=False)
            except HardwareError as exc:
                failures.append(str(exc))
        if failures:
            raise CommError("could not release torque: " + "; ".join(failures))

    def _prepare_for_torque(self) -> None:
        """Goal := present position (no jump when torque comes on), then speed/torque limits."""
        for channel in self.channels:
            model, sid = channel.model, channel.servo_id
            present = self.link.read(sid, model, "present_position", signed=True)
            self.link.write(sid, model, "goal_position", present)
            if self.speed_limit is not None:
                rpm = self.speed_limit * 60.0 / (2.0 * math.pi)
                units = max(1, min(1023 if model.protocol == 1 else 32767, round(rpm / model.speed_unit_rpm)))
                self.link.write(sid, model, model.speed_field, units)
            if self.torque_limit is not None:
                units = max(1, round(self.torque_limit * model.torque_max))
                self.link.write(sid, model, model.torque_field, units)

    # --- motion ---------------------------------------------------------------------------
    def _send_goals(self, goals_rad: np.ndarray) -> None:
        """One SYNC_WRITE of goal ticks per control-table layout; no reply to wait for."""
        ticks = self.converter.to_ticks(goals_rad)  # the final guard: finite, inside the limits
        groups: dict[tuple[int, int], tuple[ServoModel, dict[int, int]]] = {}
        for channel, tick in zip(self.channels, ticks):
            key = channel.model.field("goal_position")
            groups.setdefault(key, (channel.model, {}))[1][channel.servo_id] = int(tick)
        for model, values in groups.values():
            self.link.sync_write(model, "goal_position", values)

    def read_state(self) -> JointState:
        """Position, load, voltage and temperature of every servo, in one block per servo."""
        blocks = self._read_blocks()
        n = self.n_joints
        ticks = np.empty(n)
        load, volt, temp = np.full(n, np.nan), np.full(n, np.nan), np.full(n, np.nan)
        for j, channel in enumerate(self.channels):
            model, block = channel.model, blocks[channel.servo_id]
            start = model.field(self._state_start)[0]
            ticks[j] = _field_value(model, block, start, "present_position", signed=True)
            volt[j] = _field_value(model, block, start, model.voltage_field) * model.voltage_unit
            temp[j] = _field_value(model, block, start, "present_temperature")
            if model.load_field is not None:
                load[j] = channel.sign * self._load_fraction(model, block, start)
        return JointState(self.converter.to_rad(ticks), load, volt, temp, self._pacer.elapsed)

    def _read_blocks(self) -> dict[int, list[int]]:
        if self.protocol == 2:
            model = self.channels[0].model
            return self.link.sync_read(model, self._state_start, self._state_end, self.ids)
        return {
            c.servo_id: self.link.read_block(c.servo_id, c.model, self._state_start, self._state_end)
            for c in self.channels
        }

    @staticmethod
    def _load_fraction(model: ServoModel, block: Sequence[int], start: int) -> float:
        if model.protocol == 1:
            raw = _field_value(model, block, start, "present_load")
            magnitude = (raw & 0x3FF) / 1023.0  # bit 10 set = clockwise
            return -magnitude if raw & 0x400 else magnitude
        return _field_value(model, block, start, "present_load", signed=True) * model.load_unit

    def advance(self, dt: float) -> float:
        """Sleep until the next slot of the absolute schedule; returns robot time."""
        return self._pacer.advance(dt)
