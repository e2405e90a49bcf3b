"""What a Dynamixel status packet says: the SDK's result codes in words, how many parameters
a reply carries (its LEN, which tells a late reply of another instruction from this one's),
the resynchronising probe's reply, and which servo errors are worth another try."""

from __future__ import annotations

import dynamixel_sdk as sdk

from modbot.hardware.control_tables import P2_ALERT, ServoModel

RESULT_WORDS = {
    sdk.COMM_RX_TIMEOUT: "no reply",
    sdk.COMM_RX_CORRUPT: "corrupted reply",
    sdk.COMM_TX_FAIL: "could not write to the port",
    sdk.COMM_PORT_BUSY: "port in use by another transfer",
    sdk.COMM_TX_ERROR: "bad instruction packet",
    sdk.COMM_NOT_AVAILABLE: "not supported by this protocol",
}
#: bytes the resynchronising probe reads from address 0, and the status packets it reads
#: (and drops) at most while waiting for the probe's own reply
PROBE_BYTES = 3
RESYNC_PACKETS = 8
_P1_RETRYABLE = 0x10  # checksum error: the instruction was garbled on the wire
_P2_CRC_ERROR = 3


def parameter_count(protocol: int, packet: list[int]) -> int:
    """Parameter bytes a status packet carries, from its LEN field."""
    return packet[3] - 2 if protocol == 1 else (packet[5] | packet[6] << 8) - 4


def is_probe_reply(protocol: int, packet: list[int] | None, servo_id: int, model: ServoModel | None) -> bool:
    """Whether `packet` is `servo_id`'s reply to the probe (PROBE_BYTES from address 0,
    starting with the model number when the model is known)."""
    if packet is None or packet[2 if protocol == 1 else 4] != servo_id:
        return False
    first = 5 if protocol == 1 else 9
    if parameter_count(protocol, packet) != PROBE_BYTES or len(packet) < first + 2:
        return False
    return model is None or (packet[first] | packet[first + 1] << 8) == model.model_number


def retryable_error(protocol: int, error: int) -> bool:
    """A status error that says the instruction was garbled on the wire (try again)."""
    if protocol == 1:
        return error == _P1_RETRYABLE
    return (error & ~P2_ALERT) == _P2_CRC_ERROR and not error & P2_ALERT
