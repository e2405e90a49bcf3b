"""Bench tools for preparing real modules: scan (at every baud rate), info, IDs, baud rates,
joint mode, reboot, and a bench move. Library code: returns what the CLI prints, never prints."""

from __future__ import annotations

import math
import time
from collections.abc import Callable, Iterable, Sequence
from dataclasses import dataclass

import numpy as np

from modbot.control.wave import JOINT_LIMITS
from modbot.errors import HardwareError
from modbot.hardware.channels import ServoChannel, TickConverter
from modbot.hardware.control_tables import (
    MODELS_BY_NUMBER,
    P1_ERROR_BITS,
    P2_HARDWARE_ERROR_BITS,
    ServoModel,
    baud_from_register,
    baud_problem,
    baud_rates,
    baud_register,
    decode_bits,
    model_name,
    servo_id_problem,
)
from modbot.hardware.dynamixel.link import DynamixelLink
from modbot.hardware.dynamixel.port import SUPPORTED_BAUDRATES, from_le, to_signed
from modbot.hardware.errors import BusLostError, CommError, InvalidGoalError, ServoFaultError
from modbot.hardware.playback.failures import with_torque_words
from modbot.hardware.playback.signals import StopSignals

MAX_ID = 253
#: Speed of a bench move unless told otherwise (rad/s): slow enough to stop by hand.
BENCH_SPEED = 1.0


@dataclass(frozen=True)
class ServoInfo:
    """One servo found on the bus; position/voltage NaN for an unknown model."""

    servo_id: int
    model_number: int
    model: str
    firmware: int
    position_ticks: int
    position_rad: float
    voltage: float
    baudrate: int = 0
    alarm: str = ""  # the error bits the servo reports ("overheating"), if any


def _known_model(link: DynamixelLink, servo_id: int, number: int) -> ServoModel:
    model = MODELS_BY_NUMBER.get(number)
    if model is None:
        raise HardwareError(
            f"{link.port}: ID {servo_id} is a {model_name(number)}, which modbot has no control table for"
        )
    return model


def _answering(link: DynamixelLink, servo_id: int) -> ServoModel:
    number = link.ping(servo_id)
    if number is None:
        raise HardwareError(f"{link.port}: no servo answers at ID {servo_id} ({link.baudrate} baud)")
    return _known_model(link, servo_id, number)


def scan(link: DynamixelLink, ids: Iterable[int] = range(MAX_ID + 1)) -> list[ServoInfo]:
    """Every servo answering on an open link, with model, firmware, position and voltage."""
    wanted = list(ids)
    if link.protocol == 2 and len(wanted) > 20:
        found = {i: n for i, n in link.broadcast_ping().items() if i in wanted}
    else:
        found = {}
        for servo_id in wanted:
            number = link.ping(servo_id, tries=1)
            if number is not None:
                found[servo_id] = number
    out = []
    for servo_id, number in sorted(found.items()):
        model = MODELS_BY_NUMBER.get(number)
        if model is None:
            out.append(
                ServoInfo(servo_id, number, model_name(number), -1, -1, float("nan"), float("nan"), link.baudrate)
            )
            continue
        alarm = ""
        try:
            firmware = link.read(servo_id, model, "firmware_version")
        except ServoFaultError as exc:  # list it anyway, with what it reports
            alarm = ", ".join(exc.words)
            firmware = link.read(servo_id, model, "firmware_version", check_errors=False)
        ticks = link.read(servo_id, model, "present_position", signed=True, check_errors=False)
        volts = link.read(servo_id, model, model.voltage_field, check_errors=False) * model.voltage_unit
        rad = float(TickConverter([ServoChannel(servo_id, model)]).to_rad(np.array([ticks]))[0])
        out.append(ServoInfo(servo_id, number, model.name, firmware, ticks, rad, volts, link.baudrate, alarm))
    return out


def scan_all_bauds(
    link: DynamixelLink, ids: Sequence[int] = range(MAX_ID + 1), on_baud: Callable[[int], None] | None = None
) -> list[ServoInfo]:
    """Scan at every baud rate the protocol's servos can be set to (fastest first).

    `link` gives the port, protocol and timing; it is opened at each rate in turn.
    on_baud(rate) is called before each rate is tried (progress for a slow scan).
    """
    found: list[ServoInfo] = []
    for rate in baud_rates(link.protocol):
        if rate not in SUPPORTED_BAUDRATES:
            continue
        if on_baud is not None:
            on_baud(rate)
        at_rate = link.at_baudrate(rate)
        at_rate.open()
        try:
            found += scan(at_rate, ids)
        finally:
            at_rate.close()
    return found


def set_id(link: DynamixelLink, old: int, new: int) -> str:
    """Change a servo's ID; refuses if `new` is outside the protocol's IDs (0..253 on 1.0,
    0..252 on 2.0) or already taken."""
    problem = servo_id_problem(link.protocol, new)
    if problem is not None:
        raise InvalidGoalError(f"new {problem}; nothing was written")
    if old == new:
        raise InvalidGoalError(f"servo already has ID {new}; nothing was written")
    number = link.ping(old)
    if number is None:
        raise HardwareError(f"{link.port}: no servo answers at ID {old}")
    taken = link.ping(new)
    if taken is not None:
        raise HardwareError(
            f"{link.port}: ID {new} is already taken by a {model_name(taken)}; "
            "pick a free ID (modbot servos scan lists them)"
        )
    model = _known_model(link, old, number)
    link.write(old, model, "torque_enable", 0)  # ID lives in EEPROM: torque must be off
    link.write_unacknowledged(old, model, "id", new)  # its reply would come from `new`
    time.sleep(0.01)
    if link.ping(new) != number:
        raise CommError(f"{link.port}: servo did not answer at its new ID {new}")
    return model.name


def set_baud(link: DynamixelLink, servo_id: int, baudrate: int) -> str:
    """Put a servo on another baud rate and check it answers there; returns its model name.

    The link stays at its own rate: talk to the servo at the new one from now on.
    """
    problem = baud_problem(link.protocol, baudrate)  # before a byte is sent (a 0 baud divided by zero)
    if problem is not None:
        raise HardwareError(problem)
    model = _answering(link, servo_id)
    value = baud_register(model.protocol, baudrate)
    if baudrate not in SUPPORTED_BAUDRATES:
        raise HardwareError(f"the adapter cannot run at {baudrate} baud: the servo would be unreachable")
    link.write(servo_id, model, "torque_enable", 0)  # the baud rate lives in EEPROM
    link.write_unacknowledged(servo_id, model, "baud_rate", value)  # the status may come at either rate
    time.sleep(0.01)
    link.close()  # the port is opened exclusively: one link at a time
    check = link.at_baudrate(baudrate)
    check.open()
    try:
        answered = check.ping(servo_id) is not None
    finally:
        check.close()
        link.open()
    if not answered:
        raise CommError(f"{link.port}: ID {servo_id} does not answer at {baudrate} baud after the change")
    return model.name


def joint_mode(link: DynamixelLink, servo_id: int) -> list[str]:
    """Joint (position) mode over the servo's whole travel; returns what was written.

    AX: CW/CCW Angle Limit 0 and 1023 (wheel mode off). X series: Operating Mode 3 and
    Min/Max Position Limit 0 and 4095. Narrow a joint's range in the hardware config
    instead, where modbot clamps every goal.
    """
    model = _answering(link, servo_id)
    link.write(servo_id, model, "torque_enable", 0)
    wanted = (
        [("cw_angle_limit", 0), ("ccw_angle_limit", model.max_tick)]
        if model.protocol == 1
        else [("operating_mode", 3), ("min_position_limit", 0), ("max_position_limit", model.max_tick)]
    )
    done = []
    for field, value in wanted:
        link.write(servo_id, model, field, value)
        back = link.read(servo_id, model, field)
        if back != value:
            raise HardwareError(f"{link.port}: ID {servo_id}: wrote {field} {value} but it reads {back}")
        done.append(f"{field} = {value}")
    return done


def reboot(link: DynamixelLink, servo_id: int) -> str:
    """Protocol 2.0 REBOOT (clears a latched hardware error) and wait until it answers again."""
    if link.protocol != 2:
        raise HardwareError(
            "protocol 1.0 servos (AX) have no reboot instruction: switch their power off and on "
            "(an AX clears an error by itself once its cause is gone)"
        )
    model = _answering(link, servo_id)
    link.reboot(servo_id)
    while link.sent_ago() < 2.0:  # since the reboot went out, on the link's clock (unanswered pings pace it)
        if link.ping(servo_id, tries=1) is not None:
            return model.name
    raise CommError(f"{link.port}: ID {servo_id} did not answer within 2 s of its reboot")


def move(
    link: DynamixelLink, servo_id: int, angle: float, hold: float = 1.0, speed: float = BENCH_SPEED
) -> tuple[float, float]:
    """Move one servo to `angle` rad (clamped to the joint limits) at <= `speed` rad/s, wait,
    release torque. Returns (commanded, reached) in rad.

    A non-finite angle or speed is refused before anything is written. The torque release
    runs whatever happens, and a second Ctrl-C cannot cut it short.
    """
    if not math.isfinite(angle):
        raise InvalidGoalError(f"angle {angle} is not a finite number; nothing was written")
    if not (math.isfinite(speed) and speed > 0):
        raise InvalidGoalError(f"speed {speed} must be a positive finite number of rad/s; nothing was written")
    model = _answering(link, servo_id)
    conv = TickConverter([ServoChannel(servo_id, model, limits=JOINT_LIMITS)])
    commanded = float(conv.clamp(np.array([angle]))[0])
    goal = int(conv.to_ticks(np.array([commanded]))[0])
    with StopSignals():
        try:
            link.write(servo_id, model, model.speed_field, model.speed_register(speed))
            present = link.read(servo_id, model, "present_position", signed=True)
            # no jump at torque-on, and never a goal outside the joint limits' ticks
            held = min(max(present, int(conv.tick_low[0])), int(conv.tick_high[0]))
            link.write(servo_id, model, "goal_position", held)
            link.write(servo_id, model, "torque_enable", 1)
            link.write(servo_id, model, "goal_position", goal)
            deadline = time.monotonic() + hold
            while time.monotonic() < deadline:
                time.sleep(0.02)
            reached = link.read(servo_id, model, "present_position", signed=True)
        except BaseException as exc:  # noqa: BLE001 - released, then re-raised (a SIGTERM as PlaybackStopped)
            StopSignals.hold()
            _release(link, servo_id, model)
            raise StopSignals.as_error(exc) from None
        StopSignals.hold()
        _release(link, servo_id, model)
    return commanded, float(conv.to_rad(np.array([reached]))[0])


def _release(link: DynamixelLink, servo_id: int, model: ServoModel) -> None:
    """Torque off, acknowledged; if it is not, the error says the servo may still hold torque."""
    try:
        link.write(servo_id, model, "torque_enable", 0, check_errors=False)
    except BusLostError as exc:
        raise BusLostError(with_torque_words(str(exc), (servo_id,))) from None
    except HardwareError as exc:
        raise CommError(with_torque_words(str(exc), (servo_id,)), servo_id) from None


# ---- the control table in units ------------------------------------------------------------
_POSITIONS = {"cw_angle_limit", "ccw_angle_limit", "goal_position", "present_position"}
_POSITIONS |= {"min_position_limit", "max_position_limit", "homing_offset"}
_SIGNED = {"homing_offset", "present_load", "present_velocity", "goal_velocity", "present_pwm", "goal_pwm"}
_SIGNED |= {"velocity_trajectory", "position_trajectory", "present_position", "goal_position"}
_ON_OFF = {"torque_enable", "led", "moving", "registered", "registered_instruction", "lock"}
_STATUS_LEVELS = {0: "ping only", 1: "reads only", 2: "every instruction"}
_OPERATING_MODES = {0: "current", 1: "velocity", 3: "position", 4: "extended position", 5: "current-based position"}
_OPERATING_MODES[16] = "PWM"
_SLOPE_STEPS = (128, 64, 32, 16, 8, 4)


@dataclass(frozen=True)
class TableRow:
    """One control-table field of one servo: raw value and its meaning in units."""

    field: str
    address: int
    raw: int
    text: str


def _in_units(model: ServoModel, field: str, value: int) -> str:
    angle = math.degrees(model.rad_per_tick)
    if field == "model_number":
        return model_name(value)
    if field == "baud_rate":
        try:
            return f"{baud_from_register(model.protocol, value):.0f} baud"
        except KeyError:
            return "undefined"
    if field == "return_delay_time":
        return f"{2 * value} us"
    if field in _POSITIONS:
        joint = (value - model.centre) * model.rad_per_tick if field != "homing_offset" else value * model.rad_per_tick
        return f"{value * angle:.1f} deg of the servo, {joint:+.3f} rad from centre"
    if "temperature" in field:
        return f"{value} °C"
    if "voltage" in field:
        return f"{value * model.voltage_unit:.1f} V"
    if field in ("max_torque", "torque_limit"):
        return f"{value / 1023:.1%} of the maximum torque"
    if field in ("pwm_limit", "goal_pwm", "present_pwm"):
        return f"{value * 0.113:.1f} % PWM"
    if field == "status_return_level":
        return _STATUS_LEVELS.get(value, "undefined")
    if field in ("alarm_led", "shutdown"):
        words = decode_bits(value, P1_ERROR_BITS if model.protocol == 1 else P2_HARDWARE_ERROR_BITS)
        return ", ".join(words) or "none"
    if field == "hardware_error_status":
        return ", ".join(decode_bits(value, P2_HARDWARE_ERROR_BITS)) or "none"
    if field in _ON_OFF:
        return "on" if value else "off"
    if field in ("cw_compliance_slope", "ccw_compliance_slope"):
        return f"{next((s for s in _SLOPE_STEPS if value >= s), 2)} (representative step)"
    if field in ("cw_compliance_margin", "ccw_compliance_margin"):
        return f"{value} ticks ({value * angle:.2f} deg)"
    if field == "moving_speed":
        return "no limit (top speed)" if value == 0 else f"{value * model.speed_unit_rpm:.1f} rpm"
    if field == "present_speed":
        return f"{(value & 0x3FF) * model.speed_unit_rpm:.1f} rpm {'CW' if value & 0x400 else 'CCW'}"
    if field == "present_load" and model.protocol == 1:
        return f"{(value & 0x3FF) / 1023:.1%} {'CW' if value & 0x400 else 'CCW'}"
    if field == "present_load":
        return f"{value * 0.1:.1f} %"
    if field in ("velocity_limit", "profile_velocity", "goal_velocity", "present_velocity", "moving_threshold"):
        return ("no limit" if value == 0 and field == "profile_velocity" else "") or f"{value * 0.229:.1f} rpm"
    if field == "profile_acceleration":
        return "no limit" if value == 0 else f"{value * 214.577:.0f} rev/min²"
    if field == "operating_mode":
        return _OPERATING_MODES.get(value, "undefined")
    if field == "drive_mode":
        return ", ".join(
            w for bit, w in ((0x01, "reverse direction"), (0x04, "time-based profile")) if value & bit
        ) or ("normal direction, velocity-based profile")
    if field == "realtime_tick":
        return f"{value} ms"
    return ""


def info(link: DynamixelLink, servo_id: int) -> tuple[str, list[TableRow], str]:
    """(model name, every control-table field in address order with its value in units, the
    alarm: the error bits the servo reports, "" when none). A servo with an error bit set is
    read all the same, as `scan` lists it: its table is what tells why."""
    model = _answering(link, servo_id)
    fields = sorted(model.table.items(), key=lambda kv: kv[1][0])
    first, last = fields[0][0], fields[-1][0]
    alarm = ""
    try:
        block = link.read_block(servo_id, model, first, last)
    except ServoFaultError as exc:
        alarm = ", ".join(exc.words)
        block = link.read_block(servo_id, model, first, last, check_errors=False)
    start = fields[0][1][0]
    rows = []
    for name, (address, size) in fields:
        raw = from_le(block[address - start : address - start + size])
        value = to_signed(raw, size) if name in _SIGNED else raw
        rows.append(TableRow(name, address, value, _in_units(model, name, value)))
    return model.name, rows, alarm
