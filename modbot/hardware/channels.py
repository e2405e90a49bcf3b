"""Per-servo channel data and the rad <-> tick conversion that reads it.

A joint angle q (rad, the controller's frame, 0 = the module's straight pose) maps to the
servo's own angle s = sign * q + offset (sign = -1 when the servo is mounted inverted,
offset = the servo angle at which the joint is straight), and s maps to ticks around the
model's centre tick with the model's resolution, rounded half to even (``np.rint``, as the
firmware's C core does). Nothing here knows a servo family: the numbers come from
:mod:`modbot.hardware.control_tables`.

:meth:`TickConverter.clamp` is the one clamp of goal angles to the joint limits (a bus
applies it once, in ``ServoBus.write_goals``). :meth:`TickConverter.to_ticks` is the one
place goal-register ticks are made, and it carries the final safety guard: a non-finite
angle raises InvalidGoalError, and every tick stays inside the tick range of the joint's
limits (itself inside the register's 0..max_tick). The guard is not a second clamp: for an
angle inside the limits it changes nothing, and for one outside it gives the same tick as
clamping first would (rounding is monotonic), so it only stops a caller that skipped the
clamp from ever writing past a limit.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from modbot.control.wave import JOINT_LIMITS, clamp_setpoints
from modbot.hardware.control_tables import ServoModel
from modbot.hardware.errors import InvalidGoalError


@dataclass(frozen=True)
class ServoChannel:
    """One joint's servo: bus ID, model, mounting direction, zero offset and joint limits."""

    servo_id: int
    model: ServoModel
    inverted: bool = False
    offset: float = 0.0
    limits: tuple[float, float] = JOINT_LIMITS

    def __post_init__(self) -> None:
        if not 0 <= self.servo_id <= 253:
            raise ValueError(f"servo ID {self.servo_id} is outside 0..253")
        if not self.limits[0] < self.limits[1]:
            raise ValueError(f"joint limits {self.limits} of ID {self.servo_id} are not increasing")

    @property
    def sign(self) -> float:
        """-1 for an inverted servo (a positive joint angle turns it the negative way), else 1."""
        return -1.0 if self.inverted else 1.0


def channel_arrays(channels: Sequence[ServoChannel]) -> dict[str, np.ndarray]:
    """Per-joint arrays (sign, offset, centre, rad_per_tick, max_tick, low, high)."""
    return {
        "sign": np.array([c.sign for c in channels], dtype=float),
        "offset": np.array([c.offset for c in channels], dtype=float),
        "centre": np.array([c.model.centre for c in channels], dtype=float),
        "rad_per_tick": np.array([c.model.rad_per_tick for c in channels], dtype=float),
        "max_tick": np.array([c.model.max_tick for c in channels], dtype=float),
        "low": np.array([c.limits[0] for c in channels], dtype=float),
        "high": np.array([c.limits[1] for c in channels], dtype=float),
    }


class TickConverter:
    """Vectorised rad <-> ticks for a fixed list of channels (joint order = channel order).

    low/high: joint limits (rad); tick_low/tick_high: the goal ticks those limits give,
    inside the register range, i.e. the window to_ticks never leaves.
    """

    def __init__(self, channels: Sequence[ServoChannel]) -> None:
        self.channels = tuple(channels)
        a = channel_arrays(self.channels)
        self._sign, self._offset = a["sign"], a["offset"]
        self._centre, self._rpt, self._max = a["centre"], a["rad_per_tick"], a["max_tick"]
        self.low, self.high = a["low"], a["high"]
        ends = np.vstack([self._rounded_ticks(self.low), self._rounded_ticks(self.high)])
        self.tick_low = np.clip(ends.min(axis=0), 0, self._max)
        self.tick_high = np.clip(ends.max(axis=0), 0, self._max)

    def _finite(self, angles_rad: np.ndarray) -> np.ndarray:
        """Angles as one float per joint; InvalidGoalError naming each non-finite one."""
        q = np.asarray(angles_rad, dtype=float).reshape(len(self.channels))
        bad = ~np.isfinite(q)
        if bad.any():
            which = ", ".join(f"ID {c.servo_id}: {v}" for c, v, b in zip(self.channels, q, bad) if b)
            raise InvalidGoalError(f"goal angle is not a finite number ({which}); nothing was written")
        return q

    def _rounded_ticks(self, q: np.ndarray) -> np.ndarray:
        servo_angle = self._sign * q + self._offset
        ticks: np.ndarray = np.rint(self._centre + servo_angle / self._rpt)
        return ticks

    def clamp(self, angles_rad: np.ndarray) -> np.ndarray:
        """Joint angles clamped to each joint's limits (through the shared clamp_setpoints).

        The one clamp of goals on the hardware path. Raises InvalidGoalError on a non-finite
        angle: NaN has no nearest limit, and clipping would quietly turn inf into a limit.
        """
        q = self._finite(angles_rad)
        clamped: np.ndarray = clamp_setpoints(q, (self.low, self.high))  # type: ignore[arg-type]
        return clamped

    def to_ticks(self, angles_rad: np.ndarray) -> np.ndarray:
        """Goal-register ticks for joint angles, behind the final safety guard.

        Non-finite angles raise InvalidGoalError; ticks are kept inside [tick_low, tick_high]
        (the joint limits' ticks within the register range). For clamped angles that is a
        no-op; for others it is the tick of the nearest limit, exactly as if clamped first.
        """
        q = self._finite(angles_rad)
        ticks: np.ndarray = np.clip(self._rounded_ticks(q), self.tick_low, self.tick_high)
        return ticks.astype(np.int64)

    def to_rad(self, ticks: np.ndarray) -> np.ndarray:
        """Joint angles for present ticks (no clamping: report what the servo says)."""
        t = np.asarray(ticks, dtype=float).reshape(len(self.channels))
        servo_angle = (t - self._centre) * self._rpt
        angles: np.ndarray = self._sign * (servo_angle - self._offset)
        return angles
