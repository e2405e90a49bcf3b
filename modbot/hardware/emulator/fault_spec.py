"""Faults of an emulated bus written as short words, for `modbot emulator --fault ...`.

``ID:KIND[=VALUE]`` sets a fault on one servo, ``vanish=WHEN`` on the whole bus:

    2:silent            never answers            2:corrupt[=N]      corrupted replies (N, or all)
    2:error=overload    error bits (overload, overheat, voltage; several joined by +)
    2:slow=30ms         every reply 30 ms late   2:stop-after=200   answers 200 more replies, then dies
    2:stop-at=5s        dies 5 s after start     2:model=29         reports model number 29
    2:baud=57600        listens at another baud  2:temperature=80   is at 80 deg C
    2:voltage=8.5       is supplied 8.5 V        2:load=0.9         an outside load of 0.9 on its horn
    vanish=3s           the adapter is unplugged 3 s after start (vanish=N: after N packets)

Every problem is one ModbotError line that names the spec.
"""

from __future__ import annotations

import math
from dataclasses import replace

from modbot.errors import ModbotError
from modbot.hardware.control_tables import baud_register
from modbot.hardware.emulator.bus import EmulatedBus

ERROR_WORDS = {"overload": 0x20, "overheat": 0x04, "overheating": 0x04, "voltage": 0x01}
_KINDS = (
    "silent",
    "corrupt",
    "error",
    "slow",
    "stop-after",
    "stop-at",
    "model",
    "baud",
    "temperature",
    "voltage",
    "load",
)


def _seconds(text: str, spec: str) -> float:
    word = text.strip().lower()
    scale = 1e-3 if word.endswith("ms") else 1.0
    word = word.removesuffix("ms").removesuffix("s")
    try:
        value = float(word) * scale
    except ValueError:
        raise ModbotError(f"bad fault {spec!r}: {text!r} is not a time such as 30ms or 2.5s") from None
    if not math.isfinite(value) or value < 0 or value > 86400:
        raise ModbotError(f"bad fault {spec!r}: the time must be between 0 and 86400 s")
    return value


def _number(text: str, spec: str, lo: float, hi: float) -> float:
    try:
        value = float(text)
    except ValueError:
        raise ModbotError(f"bad fault {spec!r}: {text!r} is not a number") from None
    if not (math.isfinite(value) and lo <= value <= hi):
        raise ModbotError(f"bad fault {spec!r}: the value must be between {lo:g} and {hi:g}")
    return value


def apply_fault(bus: EmulatedBus, spec: str, start: float) -> str:
    """Set the fault `spec` on `bus` (time-based faults count from `start`); returns it in words."""
    head, _, value = spec.partition("=")
    head, value = head.strip().lower(), value.strip()
    if head == "vanish":
        if not value:
            raise ModbotError(f"bad fault {spec!r}: say when, e.g. vanish=3s or vanish=200 (packets)")
        if value.lower().endswith("s"):
            bus.vanish_at = start + _seconds(value, spec)
            return f"the port vanishes {bus.vanish_at - start:g} s after start"
        bus.vanish_after_packets = int(_number(value, spec, 0, 1e9))
        return f"the port vanishes after {bus.vanish_after_packets} packets"
    sid_text, _, kind = head.partition(":")
    if kind not in _KINDS:
        raise ModbotError(
            f"bad fault {spec!r}: use ID:KIND[=VALUE] with KIND one of {', '.join(_KINDS)}, or vanish=WHEN"
        )
    try:
        servo = bus.servo(int(sid_text))
    except (ValueError, KeyError):
        raise ModbotError(f"bad fault {spec!r}: {sid_text!r} is not the ID of an emulated servo") from None
    f = servo.faults
    if kind == "silent":
        f.silent = -1
    elif kind == "corrupt":
        f.corrupt = int(_number(value, spec, 1, 1e9)) if value else -1
    elif kind == "error":
        bits = 0
        for word in value.lower().split("+"):
            if word not in ERROR_WORDS:
                raise ModbotError(f"bad fault {spec!r}: error bits are {', '.join(sorted(ERROR_WORDS))}")
            bits |= ERROR_WORDS[word]
        f.error_bits = bits
    elif kind == "slow":
        f.delay_s = _seconds(value, spec)
    elif kind == "stop-after":
        f.stop_after_packets = servo.replies + int(_number(value, spec, 0, 1e9))
    elif kind == "stop-at":
        servo.restart_fault_clock()
        f.stop_after_s = _seconds(value, spec)
    elif kind == "model":
        servo.set_model_number(int(_number(value, spec, 0, 65535)))
    elif kind == "baud":
        try:
            servo.set_baud_register(baud_register(servo.model.protocol, int(_number(value, spec, 1, 1e8))))
        except KeyError as exc:
            raise ModbotError(f"bad fault {spec!r}: {exc.args[0]}") from None
    elif kind == "temperature":
        servo.set_temperature(_number(value, spec, -20, 150))
    elif kind == "voltage":
        servo.set_voltage(_number(value, spec, 0, 30))
    elif kind == "load":
        servo.dynamics = replace(servo.dynamics, external_load=_number(value, spec, -1, 1))
    return f"ID {servo.servo_id}: {kind}{'=' + value if value else ''}"
