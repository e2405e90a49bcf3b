"""Dynamixel protocol 1.0 and 2.0 packet framing, written from the ROBOTIS protocol pages.

Protocol 1.0: FF FF ID LEN INST/ERR PARAMS... CHECKSUM, checksum = ~(sum of ID..params).
Protocol 2.0: FF FF FD 00 ID LEN_L LEN_H INST/0x55 [ERR] PARAMS... CRC_L CRC_H, with
CRC-16 (polynomial 0x8005, initial 0, no reflection) over everything before it, and byte
stuffing: inside INST..PARAMS any FF FF FD gets an extra FD so it never looks like a header.
"""

from __future__ import annotations

from dataclasses import dataclass

HEADER1 = b"\xff\xff"
HEADER2 = b"\xff\xff\xfd\x00"
STATUS2 = 0x55


def checksum1(body: bytes) -> int:
    """Protocol 1.0 checksum of ID..last parameter."""
    return (~sum(body)) & 0xFF


def _crc_table() -> list[int]:
    table = []
    for byte in range(256):
        crc = byte << 8
        for _ in range(8):
            crc = ((crc << 1) ^ 0x8005) if crc & 0x8000 else (crc << 1)
        table.append(crc & 0xFFFF)
    return table


_CRC_TABLE = _crc_table()


def crc16(data: bytes) -> int:
    """CRC-16 of protocol 2.0 (poly 0x8005, MSB first, init 0)."""
    crc = 0
    for byte in data:
        crc = ((crc << 8) ^ _CRC_TABLE[((crc >> 8) ^ byte) & 0xFF]) & 0xFFFF
    return crc


def stuff(payload: bytes) -> bytes:
    """Insert FD after every FF FF FD inside a protocol 2.0 payload."""
    out = bytearray()
    for b in payload:
        out.append(b)
        if b == 0xFD and len(out) >= 3 and out[-3] == 0xFF and out[-2] == 0xFF:
            out.append(0xFD)
    return bytes(out)


def unstuff(payload: bytes) -> bytes:
    """Remove the FD that stuffing added after FF FF FD."""
    out = bytearray()
    i = 0
    while i < len(payload):
        b = payload[i]
        out.append(b)
        if (
            b == 0xFD
            and len(out) >= 3
            and out[-3] == 0xFF
            and out[-2] == 0xFF
            and i + 1 < len(payload)
            and payload[i + 1] == 0xFD
        ):
            i += 1  # skip the stuffed copy
        i += 1
    return bytes(out)


@dataclass(frozen=True)
class Instruction:
    """A decoded instruction packet; `size` is its length on the wire (bytes)."""

    servo_id: int
    instruction: int
    params: bytes
    size: int = 0


def encode_instruction(protocol: int, servo_id: int, instruction: int, params: bytes) -> bytes:
    """An instruction packet (used by tests to talk to the emulator without the SDK)."""
    if protocol == 1:
        body = bytes([servo_id, len(params) + 2, instruction]) + params
        return HEADER1 + body + bytes([checksum1(body)])
    payload = stuff(bytes([instruction]) + params)
    length = len(payload) + 2
    head = HEADER2 + bytes([servo_id, length & 0xFF, length >> 8])
    crc = crc16(head + payload)
    return head + payload + bytes([crc & 0xFF, crc >> 8])


def encode_status(protocol: int, servo_id: int, error: int, params: bytes) -> bytes:
    """A status packet from one servo."""
    if protocol == 1:
        body = bytes([servo_id, len(params) + 2, error]) + params
        return HEADER1 + body + bytes([checksum1(body)])
    payload = stuff(bytes([STATUS2, error]) + params)
    length = len(payload) + 2
    head = HEADER2 + bytes([servo_id, length & 0xFF, length >> 8])
    crc = crc16(head + payload)
    return head + payload + bytes([crc & 0xFF, crc >> 8])


class PacketParser:
    """Incremental instruction-packet parser: feed bytes, get whole valid packets.

    Garbage before a header is skipped; a packet with a bad checksum/CRC is dropped whole
    (a real servo ignores it and stays silent), and `bad_packets` counts it.
    """

    def __init__(self, protocol: int) -> None:
        if protocol not in (1, 2):
            raise ValueError("protocol must be 1 or 2")
        self.protocol = protocol
        self._buf = bytearray()
        self.bad_packets = 0

    def feed(self, data: bytes) -> list[Instruction]:
        self._buf.extend(data)
        out: list[Instruction] = []
        while True:
            packet = self._next()
            if packet is None:
                return out
            out.append(packet)

    def _next(self) -> Instruction | None:
        header = HEADER1 if self.protocol == 1 else HEADER2[:3]
        while True:
            start = self._buf.find(header)
            if start < 0:
                # keep a possible partial header at the end
                del self._buf[: max(0, len(self._buf) - (len(header) - 1))]
                return None
            del self._buf[:start]
            if self.protocol == 1:
                if len(self._buf) < 4:
                    return None
                if self._buf[2] == 0xFF:  # FF FF FF ...: shift by one
                    del self._buf[0]
                    continue
                total = self._buf[3] + 4
                if len(self._buf) < total:
                    return None
                packet = bytes(self._buf[:total])
                del self._buf[:total]
                if packet[3] < 2 or checksum1(packet[2:-1]) != packet[-1]:
                    self.bad_packets += 1
                    continue
                return Instruction(packet[2], packet[4], packet[5:-1], total)
            if len(self._buf) < 7:
                return None
            total = (self._buf[5] | (self._buf[6] << 8)) + 7
            if self._buf[3] != 0x00 or total < 10 or total > 1024:
                del self._buf[0]
                continue
            if len(self._buf) < total:
                return None
            packet = bytes(self._buf[:total])
            del self._buf[:total]
            if crc16(packet[:-2]) != (packet[-2] | (packet[-1] << 8)):
                self.bad_packets += 1
                continue
            payload = unstuff(packet[7:-2])
            return Instruction(packet[4], payload[0], payload[1:], total)
