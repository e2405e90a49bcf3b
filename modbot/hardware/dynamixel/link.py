"""Bytes on a Dynamixel bus: open the port, move named fields in a bounded retry loop.

This is the serial middle layer shared by :class:`~modbot.hardware.dynamixel.bus.DynamixelBus`
and the servo tools (scan, set-id, move). Public methods take field names and plain ints;
every failure becomes a one-line HardwareError that names the port, the ID, the field and
the number of tries. Nothing here prints or prompts.
"""

from __future__ import annotations

import termios
import time
from collections.abc import Callable, Iterable, Mapping
from functools import partial
from typing import Any, TypeVar

import dynamixel_sdk as sdk

from modbot.hardware.control_tables import (
    P1_ERROR_BITS,
    P2_ALERT,
    P2_ERROR_NUMBERS,
    P2_HARDWARE_ERROR_BITS,
    ServoModel,
    decode_bits,
    servo_id_problem,
)
from modbot.hardware.dynamixel.port import (
    BITS_PER_BYTE,
    SUPPORTED_BAUDRATES,
    PortHandler,
    SerialFactory,
    from_le,
    le_bytes,
    open_serial,
    sync_write_bytes,
    to_signed,
)
from modbot.hardware.dynamixel.status import (
    PROBE_BYTES,
    RESULT_WORDS,
    RESYNC_PACKETS,
    is_probe_reply,
    parameter_count,
    retryable_error,
)
from modbot.hardware.errors import BusLostError, CommError, InvalidGoalError, PortError, ServoFaultError

T = TypeVar("T")


class DynamixelLink:
    """One serial port, one protocol: ping, read, write and sync transfers by field name."""

    def __init__(
        self,
        port: str,
        *,
        protocol: int = 1,
        baudrate: int = 1_000_000,
        retries: int = 3,
        latency_ms: float = 16.0,
        serial_factory: SerialFactory | None = None,
        clock: Callable[[], float] | None = None,
        reply_timeout_ms: float | None = None,
    ) -> None:
        if protocol not in (1, 2):
            raise ValueError(f"protocol must be 1 or 2, got {protocol}")
        if baudrate not in SUPPORTED_BAUDRATES:
            raise ValueError(f"baud rate {baudrate} is not supported by the Dynamixel SDK")
        if retries < 1:
            raise ValueError("retries must be >= 1")
        self.port, self.protocol, self.baudrate = port, protocol, baudrate
        self.retries = retries
        self.latency_ms = latency_ms
        self._factory, self._clock, self._reply_timeout_ms = serial_factory, clock, reply_timeout_ms
        self._handler = PortHandler(
            port, serial_factory or open_serial, latency_ms, clock or time.monotonic, reply_timeout_ms
        )
        self._packet = sdk.PacketHandler(float(protocol))
        self._last_rx: list[int] | None = None
        self._packet.rxPacket = self._recorded(self._packet.rxPacket)
        #: IDs sent an instruction whose reply may still come: resynchronised before the next
        #: transfer to them that waits for a reply
        self._unanswered: set[int] = set()
        self._probes: dict[int, int] = {}  # probes sent to an ID whose reply was not read yet
        self._sent_at = float("nan")
        #: when the last SYNC_WRITE was handed to the port (link clock) and how long its packet
        #: takes on the wire (s): the servos act on it at about their sum
        self.written_at = float("nan")
        self.wire_s = 0.0

    def _now(self) -> float:
        return (self._clock or time.monotonic)()

    def sent_ago(self) -> float:
        """Seconds since the instruction of the last try was sent (the try that answered, after
        a successful transfer): when a read servo sampled, on the link's clock."""
        return self._now() - self._sent_at

    def written_ago(self) -> float:
        """Seconds since the last SYNC_WRITE was handed to the port, on the link's clock."""
        return self._now() - self.written_at

    def at_baudrate(self, baudrate: int) -> DynamixelLink:
        """A closed link like this one at another baud rate (same port, protocol and timing)."""
        return DynamixelLink(
            self.port,
            protocol=self.protocol,
            baudrate=baudrate,
            retries=self.retries,
            latency_ms=self.latency_ms,
            serial_factory=self._factory,
            clock=self._clock,
            reply_timeout_ms=self._reply_timeout_ms,
        )

    def _recorded(self, rx_packet: Callable[..., tuple[list[int], int]]) -> Callable[..., tuple[list[int], int]]:
        """The SDK's rxPacket, keeping the last status packet: its LEN says how many
        parameters it carries, which the SDK's read slices away."""

        def call(*args: Any) -> tuple[list[int], int]:
            packet, result = rx_packet(*args)
            self._last_rx = list(packet) if result == sdk.COMM_SUCCESS else None
            return packet, result

        return call

    def _reply_problem(self, params: int, alone: bool = True) -> str | None:
        """Why the status packet just read cannot be the reply to an instruction that asks
        for `params` parameter bytes (0: a write's or a ping's status), or None.

        Status packets carry no instruction or address; what tells a late reply of another
        instruction from this one's is its length, and a second packet waiting behind it
        (two replies in flight: the first is an earlier instruction's; `alone` False for a
        SYNC_READ, whose other servos' replies follow). Both checks cost no wait."""
        packet = self._last_rx
        if packet is None or parameter_count(self.protocol, packet) != params:
            return "reply of another instruction"
        if alone and self._guard(lambda: int(self._handler.ser.in_waiting)):
            return "reply of an earlier instruction"
        return None

    def _drain(self) -> None:
        """After an instruction went unanswered, let its late reply arrive and drop it, so the
        next transfer cannot take it for its own (the reply of a read of another field would be
        read as this one). Waits the SDK's own reply margin, on the link's clock. Runs before
        the next try and, when a transfer ended on such a try (or needed one), before the next
        transfer that waits for a reply: a good transfer never waits here."""
        sleep = getattr(self._clock, "sleep", None) or time.sleep
        sleep((2.0 * self.latency_ms + 2.0) / 1000.0)
        self._guard(self._handler.clearPort)
        self._unanswered.clear()

    def _settle(self, servo_id: int, model: ServoModel | None) -> str | None:
        """Before a transfer to a servo that left an instruction unanswered: resynchronise,
        i.e. send a probe and read (and drop) status packets until the probe's own reply is
        in. A servo answers in order, so every late reply of that servo has then been read.
        The probe is a 3-byte read from address 0 (model number, then the firmware version
        on 1.0), a length modbot reads nowhere else, checked against the model number when
        known; an earlier probe's late reply does not count (probes are counted). One probe, so
        a silent servo costs one reply window per try, as the drain did. Returns why the servo
        is still out of step (the probe went unanswered), or None: a try out of step must not
        be made, since whatever reply it read could be an earlier instruction's."""
        if servo_id not in self._unanswered:
            return None
        self._handler.is_using = False
        words = "reply of another instruction"
        sent = self._guard(lambda: self._packet.readTx(self._handler, servo_id, 0, PROBE_BYTES))
        if sent != sdk.COMM_SUCCESS:
            words = RESULT_WORDS.get(sent, self._packet.getTxRxResult(sent))
        else:
            self._probes[servo_id] = self._probes.get(servo_id, 0) + 1
            args = (self._handler,) if self.protocol == 1 else (self._handler, False)
            seen = False
            for _ in range(RESYNC_PACKETS):
                self._handler.setPacketTimeout(PROBE_BYTES + (6 if self.protocol == 1 else 11))
                self._last_rx = None
                _, result = self._guard(lambda: self._packet.rxPacket(*args))
                if result != sdk.COMM_SUCCESS:
                    words = RESULT_WORDS.get(result, self._packet.getTxRxResult(result))
                    # quiet for a whole window after a probe's reply: what was coming has come
                    # (a reply lost on the wire never will)
                    if seen:
                        self._probes[servo_id] = 0
                        self._unanswered.discard(servo_id)
                    break
                if is_probe_reply(self.protocol, self._last_rx, servo_id, model):
                    seen = True
                    self._probes[servo_id] -= 1
                    if self._probes[servo_id] <= 0:  # the last probe's own reply: in step again
                        self._probes[servo_id] = 0
                        self._unanswered.discard(servo_id)
                        break
        self._handler.is_using = False
        return words if servo_id in self._unanswered else None

    def _guard(self, call: Callable[[], T]) -> T:
        """Run an SDK call; a port that went away (OSError, pyserial's SerialException) is BusLostError."""
        try:
            return call()
        except (OSError, termios.error) as exc:  # pyserial's SerialException is an OSError
            raise BusLostError(f"{self.port}: the port went away ({exc})") from None

    # --- port ------------------------------------------------------------------------------
    @property
    def is_open(self) -> bool:
        return bool(self._handler.is_open)

    def open(self) -> None:
        if self.is_open:
            return
        self._handler.baudrate = self.baudrate
        if not self._handler.setBaudRate(self.baudrate):
            raise PortError(f"cannot set baud rate {self.baudrate} on {self.port}")

    def close(self) -> None:
        if self._handler.ser is not None and self.is_open:
            try:
                self._handler.closePort()
            except (OSError, termios.error):
                self._handler.is_open = False  # the port is already gone

    def _require_open(self) -> None:
        if not self.is_open:
            raise CommError(f"{self.port}: bus is not open")
        # The SDK marks the port busy during a transfer and clears the mark when the reply
        # is in. A transfer cut short (Ctrl-C, SIGTERM) leaves it set, which would refuse
        # every later transfer, including the torque release. One link = one user, so a
        # set mark here is always stale.
        self._handler.is_using = False

    # --- error handling ----------------------------------------------------------------------
    def _fault_words(self, servo_id: int, error: int, model: ServoModel | None) -> list[str]:
        if self.protocol == 1:
            return decode_bits(error, P1_ERROR_BITS)
        words = []
        number = error & ~P2_ALERT
        if number:
            words.append(P2_ERROR_NUMBERS.get(number, f"error number {number}"))
        if error & P2_ALERT:
            hw = self._hardware_error_status(servo_id, model)
            words.extend(decode_bits(hw, P2_HARDWARE_ERROR_BITS) if hw else ["hardware alert"])
        return words

    def _hardware_error_status(self, servo_id: int, model: ServoModel | None) -> int:
        address = model.field("hardware_error_status")[0] if model else 70
        data, result, _ = self._guard(lambda: self._packet.readTxRx(self._handler, servo_id, address, 1))
        return int(data[0]) if result == sdk.COMM_SUCCESS and data else 0

    def _transfer(
        self,
        what: str,
        servo_id: int | str,
        field: str,
        call: Callable[[], tuple[Any, int, int]],
        model: ServoModel | None = None,
        check_errors: bool = True,
        params: int | None = None,
    ) -> Any:
        """Run one SDK transfer up to `retries` times; returns its payload or raises.

        params: the number of parameter bytes its status packet must carry (0 for a write's
        status), or None for an instruction without a status packet."""
        self._require_open()
        last = "no reply"
        failed = False
        for _attempt in range(self.retries):
            self._handler.is_using = False
            waits = params is not None and isinstance(servo_id, int)
            out_of_step = self._settle(int(servo_id), model) if waits else None
            if out_of_step is not None:
                last, failed = out_of_step, True
                continue
            self._sent_at = self._now()
            self._last_rx = None
            payload, result, error = self._guard(call)
            if result != sdk.COMM_SUCCESS:
                last = RESULT_WORDS.get(result, self._packet.getTxRxResult(result))
                failed = True
                if waits:
                    self._unanswered.add(int(servo_id))
                continue
            problem = None if params is None else self._reply_problem(params)
            if problem is not None:
                last, failed = problem, True
                self._unanswered.add(int(servo_id))
                continue
            if failed and waits:
                # a try that answered after a failed one may have read that one's reply:
                # this try's own may still be coming, so the next transfer resynchronises
                self._unanswered.add(int(servo_id))
            if error and check_errors:
                if retryable_error(self.protocol, error):
                    last = "servo saw a garbled instruction"
                    continue
                sid = servo_id if isinstance(servo_id, int) else -1
                words = self._fault_words(sid, error, model)
                raise ServoFaultError(
                    f"{self.port}: ID {servo_id} reports {', '.join(words)} ({what} {field})", sid, words
                )
            return payload
        raise CommError(
            f"{self.port}: ID {servo_id} {what} {field} failed after {self.retries} tries ({last})",
            servo_id if isinstance(servo_id, int) else None,
        )

    # --- single-servo transfers -----------------------------------------------------------
    def ping(self, servo_id: int, tries: int | None = None) -> int | None:
        """Model number of `servo_id`, or None if it does not answer in `tries` tries."""
        self._require_open()
        failed = False
        for _ in range(tries or self.retries):
            self._handler.is_using = False
            if self._settle(servo_id, None) is not None:
                failed = True
                continue
            self._last_rx = None
            try:
                number, result, _error = self._guard(lambda: self._packet.ping(self._handler, servo_id))
            except IndexError:
                # Protocol 1.0: the SDK's ping reads the model number in a second transfer
                # and indexes that reply unchecked. A reply that missed its timeout (a slow
                # adapter, a stalled host) arrives during the next transfer, is taken for
                # its reply, and is too short. That try failed; the next may not.
                failed = True
                self._unanswered.add(servo_id)
                continue
            # the last status packet is the model number's: a 2-byte read (1.0), the ping's 3 bytes (2.0)
            if result == sdk.COMM_SUCCESS and self._reply_problem(2 if self.protocol == 1 else 3) is None:
                if failed:
                    self._unanswered.add(servo_id)
                return int(number)
            failed = True
            self._unanswered.add(servo_id)
        return None

    def broadcast_ping(self) -> dict[int, int]:
        """Protocol 2.0 only: {id: model number} of every servo answering one broadcast."""
        self._require_open()
        found, result = self._guard(lambda: self._packet.broadcastPing(self._handler))
        if result not in (sdk.COMM_SUCCESS, sdk.COMM_RX_TIMEOUT, sdk.COMM_RX_CORRUPT):
            raise CommError(f"{self.port}: broadcast ping failed ({RESULT_WORDS.get(result, result)})")
        return {int(k): int(v[0]) for k, v in (found or {}).items()}

    def read_block(
        self, servo_id: int, model: ServoModel, first: str, last: str, check_errors: bool = True
    ) -> list[int]:
        """Raw bytes from field `first` through field `last` (inclusive) of one servo.

        check_errors=False accepts a reply that carries an error bit (e.g. to look at an
        overheated servo)."""
        start = model.field(first)[0]
        stop = sum(model.field(last))
        data = self._transfer(
            "read",
            servo_id,
            first if first == last else f"{first}..{last}",
            lambda: self._packet.readTxRx(self._handler, servo_id, start, stop - start),
            model,
            check_errors,
            params=stop - start,
        )
        if len(data) != stop - start:
            raise CommError(
                f"{self.port}: ID {servo_id} returned {len(data)} bytes for {first}, expected {stop - start}", servo_id
            )
        return [int(b) for b in data]

    def read(
        self, servo_id: int, model: ServoModel, field: str, signed: bool = False, check_errors: bool = True
    ) -> int:
        """One field of one servo as an int."""
        size = model.field(field)[1]
        value = from_le(self.read_block(servo_id, model, field, field, check_errors))
        return to_signed(value, size) if signed else value

    def write(self, servo_id: int, model: ServoModel, field: str, value: int, check_errors: bool = True) -> None:
        """Write one field of one servo and wait for its acknowledgement.

        check_errors=False accepts an acknowledged write from a servo that reports an error
        bit (releasing torque on an overloaded servo must succeed).
        """
        self._check_id_value(field, value)
        address, size = model.field(field)
        data = le_bytes(int(value), size)

        def call() -> tuple[None, int, int]:
            result, error = self._packet.writeTxRx(self._handler, servo_id, address, size, data)
            return None, result, error

        self._transfer("write", servo_id, field, call, model, check_errors, params=0)

    def _check_id_value(self, field: str, value: int) -> None:
        """The last guard before the ID register: an ID outside the protocol's range (254, the
        broadcast ID; 253 on protocol 2.0) never reaches a servo."""
        if field == "id":
            problem = servo_id_problem(self.protocol, int(value))
            if problem is not None:
                raise InvalidGoalError(f"{self.port}: {problem}; nothing was written")

    def write_unacknowledged(self, servo_id: int, model: ServoModel, field: str, value: int) -> None:
        """Write without waiting for a status packet (e.g. the ID, whose reply comes from
        the new ID); the caller confirms the effect by pinging."""
        self._check_id_value(field, value)
        address, size = model.field(field)

        def call() -> tuple[None, int, int]:
            return (
                None,
                self._packet.writeTxOnly(self._handler, servo_id, address, size, le_bytes(int(value), size)),
                0,
            )

        self._transfer("write", servo_id, field, call, model)
        self._unanswered.add(servo_id)  # a servo that does answer (Status Return Level 2) replies anyway

    # --- group transfers ------------------------------------------------------------------
    def sync_write(self, model: ServoModel, field: str, values: Mapping[int, int]) -> None:
        """One SYNC_WRITE of `field` to many servos (broadcast: no acknowledgement)."""
        address, size = model.field(field)
        group = sdk.GroupSyncWrite(self._handler, self._packet, address, size)
        for servo_id, value in values.items():
            group.addParam(servo_id, le_bytes(int(value), size))

        def call() -> tuple[None, int, int]:
            self.written_at = self._now()  # the packet is built in microseconds and written at once
            return None, group.txPacket(), 0

        self._transfer("sync write", "broadcast", field, call, model)
        self.wire_s = sync_write_bytes(self.protocol, len(values), size) * BITS_PER_BYTE / self.baudrate

    def sync_read(self, model: ServoModel, first: str, last: str, ids: Iterable[int]) -> dict[int, list[int]]:
        """Protocol 2.0 SYNC_READ of fields first..last from many servos: {id: raw bytes}.

        Uses the SDK's GroupSyncRead to send, then reads each status packet itself so the
        per-servo error byte is not discarded.
        """
        if self.protocol != 2:
            raise CommError(f"{self.port}: sync read needs protocol 2.0")
        start = model.field(first)[0]
        length = sum(model.field(last)) - start
        id_list = list(ids)
        group = sdk.GroupSyncRead(self._handler, self._packet, start, length)
        for servo_id in id_list:
            group.addParam(servo_id)

        last_words, failed = "no reply", id_list[0] if id_list else -1
        self._require_open()
        for attempt in range(self.retries):
            self._handler.is_using = False
            if attempt or self._unanswered:
                self._drain()
            self._sent_at = self._now()
            result = self._guard(group.txPacket)
            if result != sdk.COMM_SUCCESS:
                last_words = RESULT_WORDS.get(result, self._packet.getTxRxResult(result))
                continue
            out: dict[int, list[int]] = {}
            for servo_id in id_list:
                self._last_rx = None
                data, result, error = self._guard(partial(self._packet.readRx, self._handler, servo_id, length))
                alone = servo_id == id_list[-1]
                problem = self._reply_problem(length, alone) if result == sdk.COMM_SUCCESS else None
                if result != sdk.COMM_SUCCESS or problem is not None:
                    last_words = problem or RESULT_WORDS.get(result, self._packet.getTxRxResult(result))
                    failed = servo_id
                    self._unanswered.update(id_list)
                    break
                if error and retryable_error(self.protocol, error):
                    last_words, failed = "servo saw a garbled instruction", servo_id
                    break
                if error:
                    words = self._fault_words(servo_id, error, model)
                    raise ServoFaultError(
                        f"{self.port}: ID {servo_id} reports {', '.join(words)} (sync read {first}..{last})",
                        servo_id,
                        words,
                    )
                out[servo_id] = [int(b) for b in data]
            else:
                if attempt:  # an earlier try's replies may still be coming
                    self._unanswered.update(id_list)
                return out
        raise CommError(
            f"{self.port}: ID {failed} sync read {first}..{last} failed after {self.retries} tries ({last_words})",
            failed if failed >= 0 else None,
        )

    # --- instructions -------------------------------------------------------------------------
    def reboot(self, servo_id: int) -> None:
        """Protocol 2.0 REBOOT of one servo (clears its hardware error; torque comes back off)."""
        if self.protocol != 2:
            raise CommError(f"{self.port}: protocol 1.0 servos have no reboot instruction; power-cycle them instead")

        def call() -> tuple[None, int, int]:
            result, error = self._packet.reboot(self._handler, servo_id)
            return None, result, error

        self._transfer("reboot", servo_id, "(instruction)", call, check_errors=False, params=0)
