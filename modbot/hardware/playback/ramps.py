"""Ramps: to a pose at a bounded joint speed, and the torque fade before a release.

The control loop runs them as its phases (`ControlLoop`); `ramp_to` and `hold_pose` run the
same ramp and hold for the pose check, which moves one joint after another.
"""

from __future__ import annotations

import contextlib
import math
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from modbot.errors import HardwareError
from modbot.hardware.bus import ServoBus
from modbot.hardware.playback.schedule import Schedule

#: The torque fade of a ramp-down: fractions of the torque limit, one per step.
RAMP_DOWN_STEPS = (0.75, 0.5, 0.25, 0.0)
RAMP_DOWN_STEP_S = 0.1


def ramp_poses(start: np.ndarray, goal: np.ndarray, speed: float, period: float) -> np.ndarray:
    """Intermediate poses (K, J) from start to goal, no joint faster than `speed` rad/s.

    Ends exactly at goal; empty when the robot is already there.
    """
    if speed <= 0:
        raise ValueError("ramp speed must be > 0")
    distance = float(np.max(np.abs(goal - start))) if start.size else 0.0
    steps = int(math.ceil(distance / (speed * period)))
    if steps == 0:
        return np.empty((0, start.size))
    fractions = np.arange(1, steps + 1) / steps
    return start + np.outer(fractions, goal - start)


@dataclass(frozen=True)
class Ramp:
    """A straight move from `start` to `goal` taking `total` s (whole periods)."""

    start: np.ndarray
    goal: np.ndarray
    total: float

    def pose(self, elapsed: float, period: float) -> tuple[np.ndarray, bool]:
        """The goal of the tick `elapsed` s into the ramp (it covers the next period), and
        whether it is the last one."""
        fraction = min(1.0, (elapsed + period) / self.total)
        return self.start + fraction * (self.goal - self.start), fraction >= 1.0


def plan_ramp(
    bus: ServoBus, goal: np.ndarray, speed: float, period: float, on_warning: Callable[[str], None] | None = None
) -> Ramp | None:
    """The ramp from the present pose (as read) to `goal` at <= speed rad/s; None when the
    robot is there already or no ramp is asked for (infinite speed).

    A joint that starts outside its limits is brought in at the ramp speed, never stepped:
    the goals run from the present pose along the clamp (write_goals clamps them).
    """
    present = bus.read_state().position
    inside = bus.clamp(np.where(np.isfinite(present), present, goal))
    outside = [
        f"ID {c.servo_id} at {p:+.2f} rad" for c, p, q in zip(bus.channels, present, inside) if abs(p - q) > 1e-6
    ]
    if outside and on_warning is not None:
        on_warning(
            f"outside the joint limits at start: {', '.join(outside)}; brought in at {speed:g} rad/s (the servos' "
            "own speed limit holds them to it)"
        )
    start = np.where(np.isfinite(present), present, inside)
    distance = float(np.max(np.abs(goal - start))) if start.size else 0.0
    if distance == 0.0 or math.isinf(speed):
        return None
    return Ramp(start, goal, math.ceil(distance / (speed * period)) * period)


def run_ramp(bus: ServoBus, schedule: Schedule, ramp: Ramp, speed: float) -> float:
    """Play `ramp` on the schedule's grid (started now); returns the scheduled time it took.

    The servos' own speed limit is the ramp speed while ramping (where the backend has one).
    """
    schedule.rebase()  # the ramp starts now: a set-up that took long is not part of it
    bus.cap_speed(speed)
    began, first = schedule.now(), schedule.at
    done = False
    while not done:
        pose, done = ramp.pose(schedule.now() - began, schedule.period)
        bus.write_goals(pose)  # clamped there: out-of-range joints wait at the limit
        schedule.next()
    bus.cap_speed(None)
    return schedule.at - first


def ramp_to(
    bus: ServoBus, goal: np.ndarray, speed: float, period: float, on_warning: Callable[[str], None] | None = None
) -> float:
    """Move from the present pose to `goal` at <= speed rad/s; returns the scheduled time it took.

    Time-true like the wave (each pose from the measured time since the ramp began).
    """
    ramp = plan_ramp(bus, goal, speed, period, on_warning)
    return 0.0 if ramp is None else run_ramp(bus, Schedule(bus, period), ramp, speed)


def hold_pose(bus: ServoBus, seconds: float) -> None:
    """Let `seconds` pass on the bus (its goals stay), counted from now."""
    if seconds <= 0:
        return
    schedule = Schedule(bus, seconds, math.inf)
    schedule.rebase()
    schedule.next()


def fade_torque(bus: ServoBus, hold: np.ndarray | None) -> None:
    """Stop moving (hold `hold`, if given) and fade the torque out before it is released.

    Best effort: the release follows whatever happens here.
    """
    try:
        if hold is not None:
            bus.write_goals(hold)
        schedule = Schedule(bus, RAMP_DOWN_STEP_S)
        schedule.rebase()
        for fraction in RAMP_DOWN_STEPS:
            bus.limit_torque(fraction)
            schedule.next()
    except HardwareError:
        pass


def restore_torque_limit(bus: ServoBus) -> None:
    """The configured torque limit again, after a fade and a confirmed release (a servo keeps
    its torque-limit register until it is powered off; the next play must not start at 0)."""
    with contextlib.suppress(HardwareError):
        bus.limit_torque(1.0)
