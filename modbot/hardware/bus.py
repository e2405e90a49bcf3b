"""The one servo-bus interface every backend implements (Dynamixel, MuJoCo, ...).

Kept deliberately small and free of Dynamixel specifics: a backend opens and closes, checks
that the servos it drives are the robot's, switches torque, takes goal angles for all joints
at once, reports the joints' state, and lets robot time pass. Joint order is always the
order of the channels the bus was created with. Angles are radians in the controller's frame.

Two public operations are template methods written once here, so no backend can differ:

- ``write_goals(angles)`` is **the one clamp** of the hardware layer: it clamps the goals to
  every joint's limits (:meth:`ServoBus.clamp`, through the shared ``clamp_setpoints``) and
  hands exactly those goals to the backend's ``_send_goals``; callers (the playback loop,
  bench tools) pass raw setpoints and never clamp again. A non-finite goal is refused with
  :class:`~modbot.hardware.errors.InvalidGoalError` before anything is sent. The only other
  check is the **final safety guard** where a Dynamixel goal becomes register ticks
  (:meth:`~modbot.hardware.channels.TickConverter.to_ticks`): finite, and inside the tick
  range of the joint's limits. On clamped goals the guard never changes a value; it exists so
  that no caller, however it got its ticks, can write past a joint's limits or write garbage.
- ``verify(expected)`` compares the expected ID -> model map with what the backend's
  ``_probe(ids)`` finds (Dynamixel pings, MuJoCo reports its channels' models) and raises
  :class:`~modbot.hardware.errors.BusMismatchError` naming every missing ID and wrong model.
"""

from __future__ import annotations

import abc
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from types import TracebackType
from typing import Self

import numpy as np

from modbot.hardware.channels import ServoChannel, TickConverter
from modbot.hardware.errors import BusMismatchError
from modbot.hardware.verify import ServoMismatch, VerifyReport


@dataclass(frozen=True)
class JointState:
    """Measured state of every joint, in channel order; NaN where a backend cannot measure.

    position: rad; load: signed fraction of the servo's maximum (-1..1); voltage: V;
    temperature: deg C; time: robot time (s) since the bus was opened. sampled, where the
    backend knows it: when each joint's values were sampled (s, on the same clock as `time`;
    the playback loop hands `on_tick` the wave's time instead), NaN where not read; a retried
    read is stamped with the try that answered.
    """

    position: np.ndarray
    load: np.ndarray
    voltage: np.ndarray
    temperature: np.ndarray
    time: float = float("nan")
    sampled: np.ndarray | None = None

    @classmethod
    def unmeasured(cls, n: int, time: float = float("nan")) -> JointState:
        """State of n joints of which nothing is measured (all NaN), e.g. after a failed read."""
        nan = np.full(n, np.nan)
        return cls(nan.copy(), nan.copy(), nan.copy(), nan.copy(), time)


class ServoBus(abc.ABC):
    """A set of position-controlled joints, hardware or simulated.

    A backend implements the abstract hooks (open, close, _probe, set_torque, _send_goals,
    read_state, advance); everything else (the one clamp, verify, torque helpers, context
    manager) is shared. Use as ``with bus: ...``: entering opens the bus, leaving always
    releases torque and closes, whatever happened inside.
    """

    def __init__(self, channels: Sequence[ServoChannel]) -> None:
        if not channels:
            raise ValueError("a servo bus needs at least one channel")
        ids = [c.servo_id for c in channels]
        if len(set(ids)) != len(ids):
            raise ValueError(f"duplicate servo IDs in channels: {ids}")
        self.channels: tuple[ServoChannel, ...] = tuple(channels)
        self.converter = TickConverter(self.channels)
        self._torque_claimed = False

    # --- shared, concrete -------------------------------------------------------------
    @property
    def n_joints(self) -> int:
        """Number of joints (= channels) the bus drives."""
        return len(self.channels)

    @property
    def ids(self) -> tuple[int, ...]:
        """Servo IDs in joint order."""
        return tuple(c.servo_id for c in self.channels)

    def expected_models(self) -> dict[int, str]:
        """ID -> model name the channels say should be on the bus."""
        return {c.servo_id: c.model.name for c in self.channels}

    def clamp(self, angles_rad: np.ndarray) -> np.ndarray:
        """Goal angles clamped to every joint's limits: the clamp write_goals applies.

        Public so a caller can plan inside the limits (the playback ramp's end points);
        goals themselves are clamped by write_goals, never by the caller. Raises
        InvalidGoalError on a non-finite angle (it has no nearest limit).
        """
        return self.converter.clamp(angles_rad)

    def write_goals(self, angles_rad: np.ndarray) -> np.ndarray:
        """Command all joints at once; returns the goals actually sent (rad).

        The one clamp: the goals are clamped to the joint limits here, once, and exactly
        these go to the backend. A non-finite goal raises InvalidGoalError and nothing is
        sent.
        """
        goals = self.clamp(angles_rad)
        self._send_goals(goals)
        return goals

    def verify(self, expected: Mapping[int, str] | None = None) -> VerifyReport:
        """Check every expected ID (default: the channels') is present with the right model.

        Returns the report when all is well; raises BusMismatchError (carrying the report,
        its one-line message listing every missing ID and every wrong model, by ID)
        otherwise. Nothing moves: a backend only probes.
        """
        want = dict(expected) if expected is not None else self.expected_models()
        probed = self._probe(tuple(want))
        found = {i: name for i in want if (name := probed.get(i)) is not None}
        missing = tuple(sorted(i for i in want if i not in found))
        wrong = tuple(ServoMismatch(i, want[i], found[i]) for i in sorted(found) if found[i] != want[i])
        report = VerifyReport(want, found, missing, wrong)
        if not report.ok:
            raise BusMismatchError(f"{self._mismatch_prefix()}: {report.summary()}", report)
        return report

    def _mismatch_prefix(self) -> str:
        """Start of the BusMismatchError message: says which bus did not match."""
        return "servos do not match the robot"

    def enable_torque(self) -> None:
        """Switch torque on on every joint (see set_torque)."""
        self._torque_claimed = True
        self.set_torque(True)

    def release_torque(self) -> None:
        """Switch torque off on every joint (see set_torque)."""
        self.set_torque(False)
        self._torque_claimed = False

    # --- optional hooks, with the defaults of a backend that needs none ----------------------
    def clock(self) -> float | None:
        """Measured robot time (s) since open, or None when the backend has no clock of its
        own (the playback then counts the scheduled time that advance() reports)."""
        return None

    def schedule(self) -> float:
        """Robot time of the bus's current slot: where its next advance(dt) counts from."""
        measured = self.clock()
        return 0.0 if measured is None else measured

    def prepare(self) -> list[str]:
        """Set the servos up before torque comes on; returns what was changed, in words."""
        return []

    def read_joints(self, joints: Sequence[int]) -> JointState:
        """The state of these joints (indices); NaN for the others. A backend whose reads
        cost bus time reads only these; the default reads all and masks the rest."""
        state = self.read_state()
        keep = np.zeros(self.n_joints, dtype=bool)
        keep[list(joints)] = True

        def masked(values: np.ndarray) -> np.ndarray:
            return np.where(keep, values, np.nan)

        sampled = None if state.sampled is None else masked(state.sampled)
        return JointState(
            masked(state.position),
            masked(state.load),
            masked(state.voltage),
            masked(state.temperature),
            state.time,
            sampled,
        )

    def sample_times(self, started: float, ended: float, joints: Sequence[int]) -> np.ndarray:
        """When each of `joints` (read in this order between `started` and `ended`) took its
        sample: the default is at once, at `started` (a simulator, or one instruction that
        every servo answers from the same instant)."""
        return np.full(len(joints), started, dtype=float)

    def goals_reached(self) -> float | None:
        """When the goals of the last `write_goals` had reached the servos, on the bus's clock
        (None: not known, and the playback takes the instant `write_goals` returned). A
        simulation's goals act from its next step; a serial bus's once the packet is on the wire."""
        return None

    def cap_speed(self, rad_s: float | None) -> None:  # noqa: B027 - optional hook, no-op by default
        """Limit every joint's speed in the servo itself (None: the configured limit again)."""

    def limit_torque(self, fraction: float) -> None:  # noqa: B027 - optional hook, no-op by default
        """Lower every joint's torque limit to this fraction of the configured one."""

    def torque_maybe_on(self) -> tuple[int, ...]:
        """IDs that may still hold torque (switched on, release not confirmed)."""
        return self.ids if self._torque_claimed else ()

    def __enter__(self) -> Self:
        self.open()
        return self

    def __exit__(
        self, exc_type: type[BaseException] | None, exc: BaseException | None, tb: TracebackType | None
    ) -> None:
        try:
            self.release_torque()
        except Exception:
            if exc is None:
                self.close()
                raise
            # An error is already propagating: it is the one the user must see.
        self.close()

    # --- backend-specific ---------------------------------------------------------------
    @abc.abstractmethod
    def open(self) -> None:
        """Acquire the bus (port, simulation); idempotent. Raises HardwareError on failure."""

    @abc.abstractmethod
    def close(self) -> None:
        """Release the bus; safe to call twice and after a failed open."""

    @abc.abstractmethod
    def _probe(self, ids: Sequence[int]) -> Mapping[int, str | None]:
        """Model name of the servo answering at each ID, None where none answers.

        Must not move anything; verify() builds the report from this.
        """

    @abc.abstractmethod
    def set_torque(self, enabled: bool) -> None:
        """Switch torque on or off on every joint of the bus."""

    @abc.abstractmethod
    def _send_goals(self, goals_rad: np.ndarray) -> None:
        """Send these goals (rad, channel order), already clamped by write_goals, as they are."""

    @abc.abstractmethod
    def read_state(self) -> JointState:
        """Present joint angles (rad) and whatever load/voltage/temperature is measured."""

    @abc.abstractmethod
    def advance(self, dt: float) -> float:
        """Let dt seconds of robot time pass; returns robot time since open.

        Hardware paces against an absolute monotonic schedule (no drift); a simulator
        steps its physics by dt instead.
        """
