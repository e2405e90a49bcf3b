"""Bench tools for preparing real modules: scan a bus, change an ID, move one servo."""

from __future__ import annotations

import time
from collections.abc import Iterable
from dataclasses import dataclass

import numpy as np

from modbot.control.wave import JOINT_LIMITS
from modbot.errors import HardwareError
from modbot.hardware.channels import ServoChannel, TickConverter
from modbot.hardware.control_tables import MODELS_BY_NUMBER, ServoModel, model_name
from modbot.hardware.dynamixel_link import DynamixelLink
from modbot.hardware.errors import CommError

MAX_ID = 253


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


def _known_model(link: DynamixelLink, servo_id: int, number: int) -> ServoModel:
    model = MODELS_BY_NUMBER.get(number)
    if model is None:
        raise HardwareError(
            f"{link.port}: ID {servo_id} is a {model_name(number)}, which modbot has no control table for"
        )
    return model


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
            out.append(ServoInfo(servo_id, number, model_name(number), -1, -1, float("nan"), float("nan")))
            continue
        firmware = link.read(servo_id, model, "firmware_version")
        ticks = link.read(servo_id, model, "present_position", signed=True)
        volts = link.read(servo_id, model, model.voltage_field) * model.voltage_unit
        rad = float(TickConverter([ServoChannel(servo_id, model)]).to_rad(np.array([ticks]))[0])
        out.append(ServoInfo(servo_id, number, model.name, firmware, ticks, rad, volts))
    return out


def set_id(link: DynamixelLink, old: int, new: int) -> str:
    """Change a servo's ID; refuses if `new` is out of 0..253 or already taken."""
    if not 0 <= new <= MAX_ID:
        raise HardwareError(f"new ID {new} is outside 0..{MAX_ID}")
    if old == new:
        raise HardwareError(f"servo already has ID {new}")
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


def move(link: DynamixelLink, servo_id: int, angle: float, hold: float = 1.0) -> tuple[float, float]:
    """Move one servo to `angle` rad (clamped to the joint limits), wait, release torque.

    Returns (commanded, reached) in rad.
    """
    number = link.ping(servo_id)
    if number is None:
        raise HardwareError(f"{link.port}: no servo answers at ID {servo_id}")
    model = _known_model(link, servo_id, number)
    conv = TickConverter([ServoChannel(servo_id, model, limits=JOINT_LIMITS)])
    commanded = float(conv.clamp(np.array([angle]))[0])
    goal = int(conv.to_ticks(np.array([commanded]))[0])
    try:
        present = link.read(servo_id, model, "present_position", signed=True)
        link.write(servo_id, model, "goal_position", present)
        link.write(servo_id, model, "torque_enable", 1)
        link.write(servo_id, model, "goal_position", goal)
        deadline = time.monotonic() + hold
        while time.monotonic() < deadline:
            time.sleep(0.02)
        reached = link.read(servo_id, model, "present_position", signed=True)
    finally:
        link.write(servo_id, model, "torque_enable", 0)
    return commanded, float(conv.to_rad(np.array([reached]))[0])
