"""An emulated multidrop bus: routes instruction packets to servos, returns status bytes."""

from __future__ import annotations

import threading
from collections.abc import Iterable

from modbot.hardware.control_tables import ServoModel, get_model
from modbot.hardware.emulator.packets import Instruction, PacketParser, encode_status
from modbot.hardware.emulator.servo import EmulatedServo

PING, READ, WRITE, REG_WRITE, ACTION, RESET, REBOOT = 0x01, 0x02, 0x03, 0x04, 0x05, 0x06, 0x08
SYNC_READ, SYNC_WRITE = 0x82, 0x83
BROADCAST = 0xFE


class EmulatedBus:
    """Servos of one protocol sharing a wire. Thread-safe; `feed` is bytes in, bytes out."""

    def __init__(self, servos: Iterable[EmulatedServo], protocol: int | None = None) -> None:
        self.servos: list[EmulatedServo] = list(servos)
        protocols = {s.model.protocol for s in self.servos}
        if protocol is None:
            if len(protocols) != 1:
                raise ValueError("give the protocol: servos of several protocols on one bus")
            protocol = protocols.pop()
        self.protocol = protocol
        self.parser = PacketParser(protocol)
        self.instructions: list[Instruction] = []
        self._lock = threading.Lock()

    @classmethod
    def with_ids(cls, ids: Iterable[int], model: str | ServoModel = "AX-18A", **servo_kwargs: object) -> EmulatedBus:
        spec = get_model(model) if isinstance(model, str) else model
        return cls([EmulatedServo(i, spec, **servo_kwargs) for i in ids])  # type: ignore[arg-type]

    def servo(self, servo_id: int) -> EmulatedServo:
        for s in self.servos:
            if s.servo_id == servo_id:
                return s
        raise KeyError(f"no emulated servo with ID {servo_id}")

    def _by_id(self, servo_id: int) -> list[EmulatedServo]:
        return [s for s in self.servos if s.servo_id == servo_id]

    def torque_states(self) -> dict[int, bool]:
        return {s.servo_id: s.torque_enabled for s in self.servos}

    def feed(self, data: bytes) -> bytes:
        with self._lock:
            out = bytearray()
            for instruction in self.parser.feed(data):
                self.instructions.append(instruction)
                out += self._handle(instruction)
            return bytes(out)

    # --- dispatch -------------------------------------------------------------------------
    def _reply(self, servo: EmulatedServo, params: bytes = b"") -> bytes:
        packet = encode_status(self.protocol, servo.servo_id, servo.status_error(), params)
        return servo.shape_reply(packet)

    def _handle(self, ins: Instruction) -> bytes:
        p = ins.params
        if ins.instruction == SYNC_WRITE:
            return self._sync_write(p)
        if ins.instruction == SYNC_READ and self.protocol == 2:
            return self._sync_read(p)
        targets = self.servos if ins.servo_id == BROADCAST else self._by_id(ins.servo_id)
        out = bytearray()
        for servo in targets:
            if ins.instruction == PING:
                if self.protocol == 2:
                    number = servo.get("model_number")
                    out += self._reply(servo, bytes([number & 0xFF, number >> 8, servo.get("firmware_version")]))
                elif ins.servo_id != BROADCAST:
                    out += self._reply(servo)
            elif ins.instruction == READ:
                address, length = (p[0], p[1]) if self.protocol == 1 else (p[0] | p[1] << 8, p[2] | p[3] << 8)
                data = servo.read(address, length)
                if ins.servo_id != BROADCAST:
                    out += self._reply(servo, data)
            elif ins.instruction == WRITE:
                offset = 1 if self.protocol == 1 else 2
                address = p[0] if self.protocol == 1 else p[0] | p[1] << 8
                servo.write(address, p[offset:])
                if ins.servo_id != BROADCAST:
                    out += self._reply(servo)
            elif ins.instruction == REBOOT:
                servo.reboot()
                if ins.servo_id != BROADCAST:
                    out += self._reply(servo)
        return bytes(out)

    def _sync_write(self, p: bytes) -> bytes:
        if self.protocol == 1:
            address, length, rest = p[0], p[1], p[2:]
            stride = length + 1
        else:
            address, length, rest = p[0] | p[1] << 8, p[2] | p[3] << 8, p[4:]
            stride = length + 1
        for i in range(0, len(rest) - stride + 1, stride):
            for servo in self._by_id(rest[i]):
                servo.write(address, rest[i + 1 : i + stride])
        return b""

    def _sync_read(self, p: bytes) -> bytes:
        address, length = p[0] | p[1] << 8, p[2] | p[3] << 8
        out = bytearray()
        for servo_id in p[4:]:
            for servo in self._by_id(servo_id):
                out += self._reply(servo, servo.read(address, length))
        return bytes(out)
