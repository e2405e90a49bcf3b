"""An emulated multidrop bus: routes instruction packets to servos and times their replies.

``respond(data, now, host_baud)`` is the whole wire: it returns each status packet with the
time the host can read it (:mod:`modbot.hardware.emulator.timing`). A servo only hears a
host at its own baud rate, answers writes only at Status Return Level 2 and reads at 1 or 2,
and a vanished bus (the adapter unplugged) answers nothing. ``feed(data)`` is the same
without time, for callers that want the bytes at once.
"""

from __future__ import annotations

import threading
import time
from collections.abc import Callable, Iterable

from modbot.hardware.control_tables import ServoModel, get_model
from modbot.hardware.emulator.packets import Instruction, PacketParser, encode_status
from modbot.hardware.emulator.servo import EmulatedServo
from modbot.hardware.emulator.timing import BusTiming, Reply

PING, READ, WRITE, REG_WRITE, ACTION, RESET, REBOOT = 0x01, 0x02, 0x03, 0x04, 0x05, 0x06, 0x08
SYNC_READ, SYNC_WRITE = 0x82, 0x83
BROADCAST = 0xFE


class EmulatedBus:
    """Servos of one protocol sharing a wire. Thread-safe.

    timing: the wire's and the adapter's timing (default: 1 Mbps, no adapter latency).
    vanish_after_packets / vanish_at: the bus disappears (as if the adapter were unplugged)
    after that many instruction packets / once its clock reaches that time; `vanished` says
    whether it has, and ``vanish()`` makes it happen now.
    """

    def __init__(
        self,
        servos: Iterable[EmulatedServo],
        protocol: int | None = None,
        *,
        timing: BusTiming | None = None,
        clock: Callable[[], float] = time.monotonic,
    ) -> None:
        self.servos: list[EmulatedServo] = list(servos)
        protocols = {s.model.protocol for s in self.servos}
        if protocol is None:
            if len(protocols) != 1:
                raise ValueError("give the protocol: servos of several protocols on one bus")
            protocol = protocols.pop()
        self.protocol = protocol
        self.timing = timing or BusTiming()
        self.clock = clock
        self.parser = PacketParser(protocol)
        self.instructions: list[Instruction] = []
        self.vanish_after_packets: int | None = None
        self.vanish_at: float | None = None
        self._vanished = False
        self._wire_free = float("-inf")
        self._lock = threading.Lock()

    @classmethod
    def with_ids(
        cls,
        ids: Iterable[int],
        model: str | ServoModel = "AX-18A",
        *,
        timing: BusTiming | None = None,
        **servo_kwargs: object,
    ) -> EmulatedBus:
        """Servos of one model at these IDs; servo_kwargs go to every EmulatedServo (clock=...)."""
        spec = get_model(model) if isinstance(model, str) else model
        clock = servo_kwargs.get("clock", time.monotonic)
        servos = [EmulatedServo(i, spec, **servo_kwargs) for i in ids]  # type: ignore[arg-type]
        return cls(servos, timing=timing, clock=clock)  # type: ignore[arg-type]

    def servo(self, servo_id: int) -> EmulatedServo:
        for s in self.servos:
            if s.servo_id == servo_id:
                return s
        raise KeyError(f"no emulated servo with ID {servo_id}")

    def _by_id(self, servo_id: int) -> list[EmulatedServo]:
        return [s for s in self.servos if s.servo_id == servo_id]

    def torque_states(self) -> dict[int, bool]:
        return {s.servo_id: s.torque_enabled for s in self.servos}

    # --- the port ---------------------------------------------------------------------------
    @property
    def vanished(self) -> bool:
        """True once the bus has disappeared (it never comes back)."""
        if not self._vanished and self.vanish_at is not None and self.clock() >= self.vanish_at:
            self._vanished = True
        return self._vanished

    def vanish(self) -> None:
        """The adapter is unplugged now: nothing is heard or answered any more."""
        self._vanished = True

    def respond(self, data: bytes, now: float, host_baud: float | None = None) -> list[Reply]:
        """Status packets for the instruction bytes `data` the host wrote at time `now`."""
        with self._lock:
            if self.vanished:
                return []
            timing = self.timing
            byte = timing.byte_time(host_baud)
            cursor = max(now, self._wire_free)
            replies: list[Reply] = []
            for instruction in self.parser.feed(data):
                if self.vanish_after_packets is not None and len(self.instructions) >= self.vanish_after_packets:
                    self._vanished = True
                    return replies
                self.instructions.append(instruction)
                cursor += instruction.size * byte
                for servo, packet in self._handle(instruction, host_baud):
                    start = cursor + servo.return_delay_s()
                    cursor = start + len(packet) * byte
                    replies.append(Reply(cursor + timing.latency_s, packet))
            self._wire_free = cursor
            return replies

    def feed(self, data: bytes) -> bytes:
        """The reply bytes for `data` at once (no timing, any baud rate)."""
        return b"".join(r.data for r in self.respond(data, self.clock()))

    # --- dispatch -------------------------------------------------------------------------
    def _reply(self, servo: EmulatedServo, params: bytes = b"") -> list[tuple[EmulatedServo, bytes]]:
        packet = servo.shape_reply(encode_status(self.protocol, servo.servo_id, servo.status_error(), params))
        return [(servo, packet)] if packet else []

    def _handle(self, ins: Instruction, host_baud: float | None) -> list[tuple[EmulatedServo, bytes]]:
        p = ins.params
        if ins.instruction == SYNC_WRITE:
            self._sync_write(p, host_baud)
            return []
        if ins.instruction == SYNC_READ and self.protocol == 2:
            return self._sync_read(p, host_baud)
        targets = self.servos if ins.servo_id == BROADCAST else self._by_id(ins.servo_id)
        answer = ins.servo_id != BROADCAST
        out: list[tuple[EmulatedServo, bytes]] = []
        for servo in targets:
            if not servo.hears(host_baud):
                continue
            if ins.instruction == PING:
                if self.protocol == 2:
                    number = servo.get("model_number")
                    out += self._reply(servo, bytes([number & 0xFF, number >> 8, servo.get("firmware_version")]))
                elif answer:
                    out += self._reply(servo)
            elif ins.instruction == READ:
                address, length = (p[0], p[1]) if self.protocol == 1 else (p[0] | p[1] << 8, p[2] | p[3] << 8)
                data = servo.read(address, length)
                if answer and servo.status_return_level() >= 1:
                    out += self._reply(servo, data)
            elif ins.instruction == WRITE:
                offset = 1 if self.protocol == 1 else 2
                address = p[0] if self.protocol == 1 else p[0] | p[1] << 8
                level = servo.status_return_level()
                servo.write(address, p[offset:])
                # the status of a write to the Status Return Level itself follows the old level
                if answer and level >= 2:
                    out += self._reply(servo)
            elif ins.instruction == REBOOT and self.protocol == 2:
                servo.reboot()
                if answer:
                    out += self._reply(servo)
        return out

    def _sync_write(self, p: bytes, host_baud: float | None) -> None:
        if self.protocol == 1:
            address, length, rest = p[0], p[1], p[2:]
        else:
            address, length, rest = p[0] | p[1] << 8, p[2] | p[3] << 8, p[4:]
        stride = length + 1
        for i in range(0, len(rest) - stride + 1, stride):
            for servo in self._by_id(rest[i]):
                if servo.hears(host_baud):
                    servo.write(address, rest[i + 1 : i + stride])

    def _sync_read(self, p: bytes, host_baud: float | None) -> list[tuple[EmulatedServo, bytes]]:
        address, length = p[0] | p[1] << 8, p[2] | p[3] << 8
        out: list[tuple[EmulatedServo, bytes]] = []
        for servo_id in p[4:]:
            for servo in self._by_id(servo_id):
                if servo.hears(host_baud):
                    out += self._reply(servo, servo.read(address, length))
        return out
