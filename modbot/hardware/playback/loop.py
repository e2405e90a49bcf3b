"""The control loop every backend shares: verify, set up, ramp, play time-true, ramp down, release.

The loop is ros2_control's: one object (`ControlLoop`) with `start()`, `update(now, period)`
per tick and `stop()`, configured by one frozen record (`PlayOptions`). Its phases are the
ramp to the start pose, the wave, and the ramp-down that `stop()` always runs before the
release; the error handling is written once, in `play`, around all of them.

Time is measured on the bus's monotonic clock (a simulator's own time, or the scheduled time
for a backend without a clock); the setpoints come from the time since the wave started,
are written, the loop waits for the next slot of an absolute schedule and reads the state
(every joint, or a rotating subset of them). Nothing is computed from a tick count, so a
slow bus samples the gait more coarsely but never plays it slower: a tick late by less than
``max_lag`` (a hiccup) is sent at once, later slots are dropped (counted in the rate
report), and when the last three ticks each took longer than a period (a bus slower than
the plan) a late slot is dropped at once; the wave ends on time.

The same clamped WaveController computes setpoints here as in the fitness evaluation.
Goals go to ``bus.write_goals`` as they are: the bus clamps them, once. Torque is ramped
down and released on every way out: normal end, Ctrl-C, SIGTERM (a second one cannot cut
the release short), a servo past a temperature (thermal) or voltage threshold, a servo that fails
more than ``max_failed_ticks`` reads in a row (counted per servo, so one dead servo among
answering ones ends the play), any error. An ending whose torque-off was not acknowledged
says which servos may still hold torque; so does a lost port.
"""

from __future__ import annotations

import dataclasses
import math
from collections import deque
from collections.abc import Callable, Mapping
from dataclasses import dataclass
from typing import Protocol

import numpy as np

from modbot.errors import ModbotError
from modbot.hardware.bus import JointState, ServoBus
from modbot.hardware.errors import BusLostError, CommError, LimitExceededError, PlaybackInterrupted
from modbot.hardware.playback.failures import MAX_FAILED_READS, ServoFailures, torque_words, with_torque_words
from modbot.hardware.playback.fault_advice import IN_THE_RAMP, WAVE_AT, fault_advice
from modbot.hardware.playback.limits import LimitGuard, SafetyLimits, preflight
from modbot.hardware.playback.log import LogRows, PlaybackLog
from modbot.hardware.playback.ramps import (
    Ramp,
    fade_torque,
    hold_pose,
    plan_ramp,
    ramp_poses,
    ramp_to,
    restore_torque_limit,
)
from modbot.hardware.playback.rate_guard import RateGuard
from modbot.hardware.playback.schedule import MAX_LAG_S, Schedule
from modbot.hardware.playback.signals import StopSignals
from modbot.hardware.verify import VerifyReport

__all__ = [
    "MAX_FAILED_READS",
    "MAX_LAG_S",
    "ControlLoop",
    "PlayOptions",
    "PlaybackLog",
    "Setpoints",
    "hold_pose",
    "play",
    "ramp_poses",
    "ramp_to",
    "release_after_error",
    "release_or_say",
    "torque_ending",
]


class Setpoints(Protocol):
    """What `play` plays: setpoints from time (WaveController; a calibration's excitation)."""

    @property
    def n_joints(self) -> int: ...

    def setpoints(self, t: float) -> np.ndarray:
        """Joint angles (rad) at t s since the start (the bus clamps them)."""
        ...

    def start_pose(self) -> np.ndarray:
        """The setpoints at t = 0: the pose the ramp goes to."""
        ...


#: on_tick(t, commanded, state): state.sampled is then in the wave's time (s since it started).
TickCallback = Callable[[float, np.ndarray, JointState], None]
GapCallback = Callable[[float, np.ndarray], None]
EventCallback = Callable[[str], None]


def _quiet(_line: str) -> None:
    pass


@dataclass(frozen=True, kw_only=True)
class PlayOptions:
    """How a play runs: its length and rate, the ramp, the checks, and who hears about it.

    reads_per_tick: joints read back per tick, in turn (None: all). max_failed_ticks: failed
    reads in a row one servo may have, and failed ticks in a row the bus may have; one more
    ends the play. on_tick(t, commanded, state) after each read, on_gap(t, commanded) for a
    tick whose read failed, on_info the set-up's changes, on_warning live warnings (the rate
    falls below 90 %, a joint starts outside its limits), in words.
    """

    duration: float
    control_rate_hz: float = 50.0
    ramp_speed: float = 0.5
    expected: Mapping[int, str] | None = None
    max_failed_ticks: int = MAX_FAILED_READS
    reads_per_tick: int | None = None
    limits: SafetyLimits | None = None
    max_lag: float = MAX_LAG_S
    on_tick: TickCallback | None = None
    on_gap: GapCallback | None = None
    on_warning: EventCallback | None = None
    on_info: EventCallback | None = None

    def __post_init__(self) -> None:
        rate, duration = self.control_rate_hz, self.duration
        if not (math.isfinite(duration) and duration >= 0 and math.isfinite(rate) and rate > 0):
            raise ValueError("duration must be >= 0 and control_rate_hz > 0 (both finite)")

    @property
    def period(self) -> float:
        return 1.0 / self.control_rate_hz


class ControlLoop:
    """One play of `controller` on an open `bus`; see the module docstring.

    ``start()`` verifies the bus (BusMismatchError, nothing moves, on a mismatch), sets the
    servos up, refuses a servo already past the limits, switches torque on and plans the
    ramp; ``update(now, period)`` runs one tick of the current phase and says whether the
    loop goes on; ``stop()`` ramps down (when torque came on) and releases torque.
    """

    def __init__(self, bus: ServoBus, controller: Setpoints, options: PlayOptions) -> None:
        if controller.n_joints != bus.n_joints:
            raise ValueError(f"controller has {controller.n_joints} joints, bus has {bus.n_joints}")
        self.bus, self.controller, self.options = bus, controller, options
        n = bus.n_joints
        self.period = options.period
        self.reads_per_tick = n if options.reads_per_tick is None else max(1, min(n, int(options.reads_per_tick)))
        self._slots = int(round(options.duration * options.control_rate_hz))
        self.phase = "idle"
        self.where = "while checking the servos"
        self.report: VerifyReport | None = None
        self.ramp_duration = 0.0
        self.completed = False
        self.torque_switched_on = False
        self._rows = LogRows(n)
        self._warn, self._inform = options.on_warning or _quiet, options.on_info or _quiet
        self._guard = RateGuard(options.control_rate_hz, on_warning=self._warn)
        self._watch = LimitGuard(options.limits, bus.ids) if options.limits is not None else None
        self._failures = ServoFailures(bus.ids)
        self._failed_in_a_row = 0
        self._schedule: Schedule | None = None
        self._ramp: Ramp | None = None
        self._ramp_began = self._ramp_first = self._t0 = 0.0
        self._k = self._rotation = 0
        self._work: deque[float] = deque(maxlen=3)  # how long the last ticks' transfers took
        self._last_goal: np.ndarray | None = None
        self._last_seen = np.full(n, np.nan)

    # --- the three calls ---------------------------------------------------------------------
    def start(self) -> None:
        """Verify, set up, pre-flight, torque on; the ramp (or, with none, the wave) is next."""
        bus, options = self.bus, self.options
        self.report = bus.verify(options.expected)  # raises before any torque is applied
        self.phase, self.where = "set-up", "during set-up"
        for line in bus.prepare():
            self._inform(f"set-up: {line}")
        if options.limits is not None:
            found = preflight(options.limits, bus.ids, bus.read_state())
            if found:
                first = found[0]
                raise LimitExceededError(
                    "refusing to start: " + "; ".join(b.message() for b in found) + "; nothing moved",
                    first.servo_id,
                    first.quantity,
                    first.value,
                )
        self.torque_switched_on = True
        bus.cap_speed(options.ramp_speed)  # kept: a joint past its limit at torque-on comes in at it
        bus.enable_torque()
        self.where = IN_THE_RAMP
        self._schedule = Schedule(bus, self.period)
        goal = bus.clamp(self.controller.start_pose())
        self._ramp = plan_ramp(bus, goal, options.ramp_speed, self.period, self._warn)
        if self._ramp is None:
            bus.cap_speed(None)
            self._begin_wave()
            return
        self.phase = "ramp"
        self._schedule.rebase()  # the ramp starts now: the set-up's time is not part of it
        self.bus.cap_speed(options.ramp_speed)  # now written to every servo
        self._ramp_began, self._ramp_first = self._schedule.now(), self._schedule.at

    def now(self) -> float:
        """The bus's measured time (s since it was opened), what `update` is given."""
        if self._schedule is None:
            raise RuntimeError("start() the loop first")
        return self._schedule.now()

    def update(self, now: float, period: float) -> bool:
        """One tick of the current phase at bus time `now`: its goals, the wait for the next
        slot (the bus paces it), and in the wave the read-back. False once the wave is over.
        A stop signal whose KeyboardInterrupt a library swallowed stops it here."""
        if StopSignals.requested():
            raise KeyboardInterrupt
        if self.phase == "ramp":
            self._ramp_tick(now, period)
            return True
        if self.phase == "wave":
            return self._wave_tick(now - self._t0, period)
        return False

    def stop(self, error: BaseException | None = None) -> None:
        """Ramp down and release torque, whatever happened before.

        The ramp-down holds the last pose read and fades the torque out in steps
        (RAMP_DOWN_STEPS) when the loop ends on `error` with torque on; at the wave's normal
        end the last goal is already a hold, and torque is released at once. With `error`, a
        failing release is noted on the error and never hides it; without, it raises, saying
        which servos may still hold torque.
        """
        if self.phase in ("idle", "stopped"):
            return
        self.phase = "stopped"
        bus = self.bus
        faded = error is not None and self.torque_switched_on
        if faded:
            hold = None  # nothing sent yet: the servos hold the pose they were in
            if self._last_goal is not None:
                hold = np.where(np.isfinite(self._last_seen), self._last_seen, self._last_goal)
            fade_torque(bus, hold)
        if error is not None:
            release_after_error(bus, error)
        else:
            release_or_say(bus)
        # a servo keeps a faded torque limit until powered off: give it back once torque is
        # confirmed off, except after a limit breach (that servo stays limp until looked at)
        if faded and not bus.torque_maybe_on() and not isinstance(error, LimitExceededError):
            restore_torque_limit(bus)

    @property
    def rows(self) -> LogRows:
        """The wave's rows so far (what an error's advice reads)."""
        return self._rows

    def log(self) -> PlaybackLog:
        """Everything the wave sent and read, so far."""
        if self.report is None:
            raise RuntimeError("the loop never verified its bus")
        return self._rows.log(
            self.report, self.ramp_duration, self.completed, self._guard.report(), self.reads_per_tick
        )

    # --- phases ------------------------------------------------------------------------------
    def _ramp_tick(self, now: float, period: float) -> None:
        assert self._schedule is not None and self._ramp is not None
        pose, last = self._ramp.pose(now - self._ramp_began, period)
        self._last_goal = self.bus.write_goals(pose)  # clamped there: out-of-range joints wait at the limit
        self._schedule.next()
        if last:
            self.bus.cap_speed(None)
            self.ramp_duration = self._schedule.at - self._ramp_first
            self._begin_wave()

    def _begin_wave(self) -> None:
        assert self._schedule is not None
        self._rows.start_angles = self._start_angles()
        self.phase = "wave"
        self._schedule.max_lag = self.options.max_lag
        self._schedule.rebase()
        self._t0 = self._schedule.at

    def _start_angles(self) -> np.ndarray:
        """The joint angles the wave starts from (the robot holds the ramp's end): read once,
        before the wave's clock starts (NaN if that read fails: the wave goes on)."""
        try:
            return np.asarray(self.bus.read_state().position, dtype=float)
        except CommError:
            return np.full(self.bus.n_joints, np.nan)

    def _wave_tick(self, t: float, period: float) -> bool:
        assert self._schedule is not None
        bus, options, schedule, n = self.bus, self.options, self._schedule, self.bus.n_joints
        if self._k >= self._slots:
            return self._finish()
        if t >= options.duration + options.max_lag:
            self._guard.skipped += self._slots - self._k
            return self._finish()
        self.where = WAVE_AT.format(t)
        commanded = bus.write_goals(self.controller.setpoints(t))  # clamps, once
        self._last_goal = commanded
        written = schedule.now() - self._t0 - t
        reached = bus.goals_reached()
        # a loop can catch up a hiccup, not a bus slower than its period
        skipped = schedule.next(catch_up=len(self._work) < 3 or min(self._work) < period)
        self._guard.skipped += skipped
        self._k += 1 + skipped
        joints = [(self._rotation + i) % n for i in range(self.reads_per_tick)]
        self._rotation = (self._rotation + self.reads_per_tick) % n
        self._rows.tick(t, t + written, commanded, None if reached is None else reached - self._t0)
        self._guard.tick(t)
        read_from = schedule.now()
        try:
            state = bus.read_state() if len(joints) == n else bus.read_joints(joints)
        except CommError as exc:
            self._read_failed(t, commanded, exc)
            return True
        read_to = schedule.now()
        self._failed_in_a_row = 0
        self._failures.answered(bus.ids[j] for j in joints)
        self._work.append(written + read_to - read_from)
        when = np.full(n, np.nan)
        if state.sampled is not None:
            when[joints] = state.sampled[joints] - self._t0
        else:
            when[joints] = bus.sample_times(read_from - self._t0, read_to - self._t0, joints)
        self._rows.read(state, when)
        self._last_seen = np.where(np.isfinite(state.position), state.position, self._last_seen)
        self._check_limits(state, t)
        if options.on_tick is not None:
            options.on_tick(t, commanded, dataclasses.replace(state, sampled=self._rows.sampled[-1]))
        return True

    def _finish(self) -> bool:
        self.completed = True
        self.phase = "done"
        return False

    def _read_failed(self, t: float, commanded: np.ndarray, exc: CommError) -> None:
        """A tick whose read-back failed: a gap; too many in a row, bus-wide or of one servo, end."""
        self._work.append(math.inf)
        self._failed_in_a_row += 1
        self._rows.gap()
        if self.options.on_gap is not None:
            self.options.on_gap(t, commanded)
        limit = self.options.max_failed_ticks
        if self._failed_in_a_row > limit:
            raise CommError(
                f"playback stopped after {self._failed_in_a_row} failed ticks in a row at t={t:.2f} s: {exc}",
                exc.servo_id,
            ) from None
        if exc.servo_id is not None and self._failures.failed(exc.servo_id) > limit:
            raise CommError(
                f"playback stopped at t={t:.2f} s: ID {exc.servo_id} failed {limit + 1} reads in a row ({exc})",
                exc.servo_id,
            ) from None

    def _check_limits(self, state: JointState, t: float) -> None:
        if self._watch is None:
            return
        breach = self._watch.check(state, t)
        if breach is not None:
            raise LimitExceededError(
                f"stopped at t = {t:.2f} s: {breach.message()}; ramped down, torque released",
                breach.servo_id,
                breach.quantity,
                breach.value,
            )


def play(bus: ServoBus, controller: Setpoints, options: PlayOptions) -> PlaybackLog:
    """Play `controller` on an open `bus` as `options` say; returns the log (ControlLoop)."""
    loop = ControlLoop(bus, controller, options)
    with StopSignals():
        try:
            loop.start()
            while loop.update(loop.now(), loop.period):
                pass
        except BaseException as exc:  # noqa: BLE001 - every way out ramps down and releases, then re-raises
            StopSignals.hold()  # from here on nothing may interrupt the ramp-down and release
            loop.stop(exc)
            raise torque_ending(bus, fault_advice(exc, loop.where, loop.rows, bus.ids), loop.where) from None
        StopSignals.hold()
        loop.stop()
    return loop.log()


def torque_ending(bus: ServoBus, exc: BaseException, where: str) -> BaseException:
    """The error a move ends with (torque released after it), saying which servos may still
    hold torque if any may: a lost port as BusLostError, a hardware error with the servos
    added to its line, Ctrl-C as PlaybackInterrupted naming them."""
    if isinstance(exc, BusLostError):
        return _bus_lost(bus, exc, where)
    exc = StopSignals.as_error(exc)
    held = bus.torque_maybe_on()
    if not held:
        return exc
    if isinstance(exc, KeyboardInterrupt):
        return PlaybackInterrupted(f"interrupted; {torque_words(held)}")
    if isinstance(exc, ModbotError):
        said = str(exc).removesuffix("; torque released").removesuffix(", torque released")
        others = "; the others ramped down and released" if len(held) < bus.n_joints else ""
        exc.args = (with_torque_words(f"{said}{others}", held),)
    return exc


def release_or_say(bus: ServoBus) -> None:
    """Release torque at a normal end; if that fails, the error says who may still hold it."""
    try:
        bus.release_torque()
    except BusLostError as exc:
        raise _bus_lost(bus, exc, "while releasing torque") from None
    except ModbotError as exc:
        raise CommError(with_torque_words(str(exc), bus.torque_maybe_on())) from None


def _bus_lost(bus: ServoBus, exc: BusLostError, where: str) -> BusLostError:
    return BusLostError(with_torque_words(f"lost the bus {where} ({exc})", bus.torque_maybe_on()))


def release_after_error(bus: ServoBus, exc: BaseException) -> None:
    """Release torque while `exc` propagates; a failing release is noted, never hides exc."""
    try:
        bus.release_torque()
    except BaseException as release_exc:  # noqa: BLE001 - the original error must win
        exc.add_note(f"torque release also failed: {release_exc}")
