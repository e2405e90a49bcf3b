"""Servo set-up before the first move: write what modbot needs, read it back, refuse the rest.

Written (only where the servo differs, so EEPROM is not worn) and read back: Status Return
Level 2 (every instruction acknowledged, which torque release relies on), torque off (the
EEPROM is only writable then), the hardware config's Return Delay Time, and on protocol 2.0
Operating Mode 3 (position) and Drive Mode 0 (normal direction: modbot's own `inverted`
handles mounting; velocity-based profile, so Profile Velocity is a speed).

Checked, never written: the angle limits (AX CW/CCW Angle Limit, X Min/Max Position Limit).
They are the builder's mechanical safety; a servo in wheel mode, or whose limits cut the
joint's range, is refused with the command that fixes it. Every problem of every servo is
reported at once, in one line.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

from modbot.hardware.channels import ServoChannel, TickConverter
from modbot.hardware.dynamixel.link import DynamixelLink
from modbot.hardware.errors import CommError, ServoSetupError

STATUS_RETURN_ALL = 2
POSITION_MODE = 3
NORMAL_DRIVE = 0


def _ensure(link: DynamixelLink, channel: ServoChannel, field: str, want: int, changes: list[str], label: str) -> None:
    sid, model = channel.servo_id, channel.model
    have = link.read(sid, model, field)
    if have == want:
        return
    link.write(sid, model, field, want)
    back = link.read(sid, model, field)
    if back != want:
        raise ServoSetupError(
            f"{link.port}: ID {sid}: wrote {label} {want} but it reads {back} (is its EEPROM locked? power-cycle it)"
        )
    changes.append(f"ID {sid}: {label} {have} -> {want}")


def _status_return_level(link: DynamixelLink, channel: ServoChannel, changes: list[str]) -> None:
    sid, model = channel.servo_id, channel.model
    try:
        level = link.read(sid, model, "status_return_level")
    except CommError:
        level = 0  # answers pings but not reads: level 0
    if level == STATUS_RETURN_ALL:
        return
    link.write_unacknowledged(sid, model, "status_return_level", STATUS_RETURN_ALL)
    if link.read(sid, model, "status_return_level") != STATUS_RETURN_ALL:
        raise ServoSetupError(f"{link.port}: ID {sid}: its Status Return Level cannot be set to 2 (reply to all)")
    changes.append(f"ID {sid}: Status Return Level {level} -> 2")


def _limit_problem(link: DynamixelLink, channel: ServoChannel) -> str | None:
    """Why the servo's own angle limits do not fit the joint's range, or None."""
    sid, model = channel.servo_id, channel.model
    fix = f"run `modbot servos joint-mode --port {link.port} --id {sid} --protocol {model.protocol}`"
    if model.protocol == 1:
        low, high = link.read(sid, model, "cw_angle_limit"), link.read(sid, model, "ccw_angle_limit")
        if low == 0 and high == 0:
            return f"ID {sid} is in wheel mode (CW and CCW Angle Limit 0): {fix}"
        names = "CW/CCW Angle Limit"
    else:
        low = link.read(sid, model, "min_position_limit")
        high = link.read(sid, model, "max_position_limit")
        names = "Min/Max Position Limit"
    conv = TickConverter([channel])
    need_lo, need_hi = int(conv.tick_low[0]), int(conv.tick_high[0])
    if low <= need_lo and high >= need_hi:
        return None
    ends = np.sort(conv.to_rad(np.array([float(low)])).tolist() + conv.to_rad(np.array([float(high)])).tolist())
    return (
        f"ID {sid}'s {names} {low}..{high} ticks cut its joint range (it needs {need_lo}..{need_hi}): {fix}, "
        f"or narrow this joint's limits in the hardware config to within [{ends[0]:.2f}, {ends[1]:.2f}] rad"
    )


def prepare_servos(
    link: DynamixelLink, channels: Sequence[ServoChannel], *, return_delay_us: int | None = None
) -> list[str]:
    """Set up every servo for a play; returns what was changed, in words.

    Raises ServoSetupError naming every servo whose angle limits forbid the play (nothing
    is moved and torque stays off).
    """
    changes: list[str] = []
    problems: list[str] = []
    for channel in channels:
        sid, model = channel.servo_id, channel.model
        _status_return_level(link, channel, changes)
        link.write(sid, model, "torque_enable", 0, check_errors=False)
        if return_delay_us is not None:
            _ensure(
                link, channel, "return_delay_time", int(return_delay_us) // 2, changes, "Return Delay Time (x 2 us)"
            )
        if model.protocol == 2:
            _ensure(link, channel, "operating_mode", POSITION_MODE, changes, "Operating Mode")
            _ensure(link, channel, "drive_mode", NORMAL_DRIVE, changes, "Drive Mode")
        problem = _limit_problem(link, channel)
        if problem:
            problems.append(problem)
    if problems:
        raise ServoSetupError(f"{link.port}: servo set-up refused: " + "; ".join(problems))
    return changes
