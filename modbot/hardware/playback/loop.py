"""The playback loop every backend shares: verify, set up, ramp, play time-true, release torque.

The loop is ros2_control's: it measures time on the bus's monotonic clock (a simulator's
own time, or the scheduled time for a backend without a clock), computes the setpoints
from the time since the wave started, writes them, waits for the next slot of an absolute
schedule and reads the state (every joint, or a rotating subset of them). Nothing is
computed from a tick count, so a slow bus samples the gait more coarsely but never plays
it slower: a tick late by less than ``max_lag`` (a hiccup) is sent at once, later slots are
dropped (counted in the rate report), and when the last three ticks each took longer than
a period (a bus slower than the plan) a late slot is dropped at once; the wave ends on time.

The same clamped WaveController computes setpoints here as in the fitness evaluation.
Goals go to ``bus.write_goals`` as they are: the bus clamps them, once. Torque is released
on every way out: normal end, Ctrl-C, SIGTERM (a second one cannot cut the release short),
a servo past a temperature/voltage/load threshold (ramped down first), any error. When
the port itself goes away, the error says which servos may still hold torque.
"""

from __future__ import annotations

import math
from collections import deque
from collections.abc import Callable, Mapping
from dataclasses import dataclass
from typing import Protocol

import numpy as np

from modbot.errors import HardwareError
from modbot.hardware.bus import JointState, ServoBus
from modbot.hardware.errors import BusLostError, CommError, LimitExceededError
from modbot.hardware.playback.limits import LimitGuard, SafetyLimits, preflight
from modbot.hardware.playback.rate_guard import RateGuard, RateReport
from modbot.hardware.playback.signals import StopSignals
from modbot.hardware.verify import VerifyReport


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


TickCallback = Callable[[float, np.ndarray, JointState], None]
GapCallback = Callable[[float, np.ndarray], None]
EventCallback = Callable[[str], None]

#: A tick later than this behind its slot drops the slots it missed instead of catching up.
MAX_LAG_S = 0.25
#: The torque fade of a ramp-down: fractions of the torque limit, one per step.
RAMP_DOWN_STEPS = (0.75, 0.5, 0.25, 0.0)
RAMP_DOWN_STEP_S = 0.1


@dataclass(frozen=True)
class PlaybackLog:
    """What happened during the play phase, one row per control tick sent (channel order).

    times: (T,) measured s since the wave started, the time each tick's setpoints were
    computed for; commanded: (T, J) rad, clamped goals sent; measured/load/voltage/
    temperature: (T, J), NaN where not read this tick or the tick failed; failed: (T,) the
    ticks whose read-back failed (gaps). rate: the rate guard's report. sent: (T,) s since the
    wave started at which each tick's goals had been written; sampled: (T, J) when each
    measured angle was sampled (the bus's estimate, `ServoBus.sample_times`), NaN where
    not read. The tracking and the sim-vs-real comparison use these two.
    """

    times: np.ndarray
    commanded: np.ndarray
    measured: np.ndarray
    load: np.ndarray
    voltage: np.ndarray
    temperature: np.ndarray
    report: VerifyReport
    ramp_duration: float
    failed_ticks: int
    completed: bool
    failed: np.ndarray | None = None
    rate: RateReport | None = None
    reads_per_tick: int = 0
    sent: np.ndarray | None = None
    sampled: np.ndarray | None = None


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


class _Schedule:
    """The slot grid of one loop on the bus's timeline, and the bus's measured time.

    Slots lie on the bus's own schedule (``bus.schedule()``, advanced with ``bus.advance``),
    so a pacing backend sleeps to exactly these deadlines. A slot missed by more than
    max_lag is skipped, with every slot after it up to the first one still ahead: no burst
    to catch up, no drift.
    """

    def __init__(self, bus: ServoBus, period: float, max_lag: float) -> None:
        self.bus, self.period, self.max_lag = bus, period, max_lag
        self.at = bus.schedule()
        self.skipped = 0

    def now(self) -> float:
        measured = self.bus.clock()
        return self.at if measured is None else measured

    def rebase(self) -> None:
        """Start the grid now if the schedule is more than half a period behind (a set-up
        or a ramp took longer than planned), so a loop's first slot is its start."""
        late = self.now() - self.at
        if late > self.period / 2:
            self.bus.advance(late)
            self.at += late

    def next(self, catch_up: bool = True) -> int:
        """Wait for the next slot (or the first one still ahead); returns the slots skipped.

        catch_up=False: a loop whose ticks take longer than a period cannot catch up, so
        any late slot is skipped at once rather than after max_lag.
        """
        target = self.at + self.period
        late = self.now() - target
        limit = self.max_lag if catch_up else 0.0
        skipped = int(late // self.period) + 1 if late > limit else 0
        target += skipped * self.period
        self.bus.advance(target - self.at)
        self.at = target
        self.skipped += skipped
        return skipped


def ramp_to(
    bus: ServoBus, goal: np.ndarray, speed: float, period: float, on_warning: EventCallback | None = None
) -> float:
    """Move from the present pose to `goal` at <= speed rad/s; returns the scheduled time it took.

    Time-true like the wave (each pose from the measured time since the ramp began). A joint
    that starts outside its limits is brought in at the ramp speed, never stepped: the servos'
    own speed limit is set to the ramp speed while ramping (where the backend has one), the
    goals run from the present pose along the clamp. Starts from the present pose as read.
    """
    schedule = _Schedule(bus, period, MAX_LAG_S)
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
        return 0.0  # already there, or no ramp asked for: the first tick goes straight to the wave
    total = math.ceil(distance / (speed * period)) * period
    bus.cap_speed(speed)
    began, first = schedule.now(), schedule.at
    while True:
        fraction = min(1.0, (schedule.now() - began + period) / total)
        bus.write_goals(start + fraction * (goal - start))  # clamped there: out-of-range joints wait at the limit
        schedule.next()
        if fraction >= 1.0:
            break
    bus.cap_speed(None)
    return schedule.at - first


def hold_pose(bus: ServoBus, seconds: float) -> None:
    """Let `seconds` pass on the bus (its goals stay), counted from now."""
    if seconds <= 0:
        return
    schedule = _Schedule(bus, seconds, math.inf)
    schedule.rebase()
    schedule.next()


def _ramp_down(bus: ServoBus, hold: np.ndarray) -> None:
    """Stop moving (hold the present pose) and fade the torque out before it is released."""
    try:
        bus.write_goals(hold)
        schedule = _Schedule(bus, RAMP_DOWN_STEP_S, MAX_LAG_S)
        for fraction in RAMP_DOWN_STEPS:
            bus.limit_torque(fraction)
            schedule.next()
    except HardwareError:
        pass  # the release follows whatever happens here


def _bus_lost(bus: ServoBus, exc: BusLostError, where: str) -> BusLostError:
    held = bus.torque_maybe_on()
    who = (
        f"servo{'s' if len(held) > 1 else ''} {', '.join(map(str, held))} may still hold torque: switch their power off"
        if held
        else "no servo had torque on"
    )
    return BusLostError(f"lost the bus {where} ({exc}); {who}")


def play(
    bus: ServoBus,
    controller: Setpoints,
    duration: float,
    *,
    control_rate_hz: float = 50.0,
    ramp_speed: float = 0.5,
    expected: Mapping[int, str] | None = None,
    on_tick: TickCallback | None = None,
    max_failed_ticks: int = 3,
    reads_per_tick: int | None = None,
    limits: SafetyLimits | None = None,
    on_warning: EventCallback | None = None,
    on_info: EventCallback | None = None,
    on_gap: GapCallback | None = None,
    max_lag: float = MAX_LAG_S,
) -> PlaybackLog:
    """Play `controller` on an open `bus` for `duration` s; returns the log.

    Verifies the bus (BusMismatchError, nothing moves, on a mismatch), sets the servos up
    (bus.prepare), refuses a servo already past `limits`, ramps from the present pose to the
    controller's start pose at <= ramp_speed rad/s, then plays time-true (module docstring)
    at control_rate_hz, reading `reads_per_tick` joints per tick in turn (default: all) and
    calling on_tick(t, commanded, state) after each read (on_gap(t, commanded) for a tick
    whose read failed). A failed read is logged as NaN; more than `max_failed_ticks` in a row
    stop with CommError. A servo past `limits` ramps the robot down and raises
    LimitExceededError. on_info gets the set-up's changes, on_warning live warnings (the rate
    falls below 90 %, a joint starts outside its limits), in words.
    """
    if controller.n_joints != bus.n_joints:
        raise ValueError(f"controller has {controller.n_joints} joints, bus has {bus.n_joints}")
    if not (math.isfinite(duration) and duration >= 0 and math.isfinite(control_rate_hz) and control_rate_hz > 0):
        raise ValueError("duration must be >= 0 and control_rate_hz > 0 (both finite)")
    n = bus.n_joints
    k_read = n if reads_per_tick is None else max(1, min(n, int(reads_per_tick)))
    period = 1.0 / control_rate_hz
    n_slots = int(round(duration * control_rate_hz))
    warn = on_warning or (lambda _line: None)
    inform = on_info or (lambda _line: None)

    try:
        report = bus.verify(expected)  # raises before any torque is applied
    except BusLostError as exc:
        raise _bus_lost(bus, exc, "while checking the servos") from None
    times: list[float] = []
    commanded_rows: list[np.ndarray] = []
    state_rows: list[tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]] = []
    failed_rows: list[bool] = []
    sent_rows: list[float] = []
    sampled_rows: list[np.ndarray] = []
    guard = RateGuard(control_rate_hz, on_warning=warn)
    watch = LimitGuard(limits, bus.ids) if limits is not None else None
    failed_in_a_row = failed_total = 0
    ramp_time = 0.0
    completed = False
    where = "during set-up"
    t = 0.0
    last_seen = np.full(n, np.nan)
    with StopSignals():
        try:
            for line in bus.prepare():
                inform(f"set-up: {line}")
            if limits is not None:
                found = preflight(limits, bus.ids, bus.read_state())
                if found:
                    first = found[0]
                    raise LimitExceededError(
                        "refusing to start: " + "; ".join(b.message() for b in found) + "; nothing moved",
                        first.servo_id,
                        first.quantity,
                        first.value,
                    )
            bus.enable_torque()
            where = "during the ramp to the start pose"
            ramp_time = ramp_to(bus, bus.clamp(controller.start_pose()), ramp_speed, period, warn)
            schedule = _Schedule(bus, period, max_lag)
            schedule.rebase()
            t0 = schedule.at
            k = rotation = 0
            work: deque[float] = deque(maxlen=3)  # how long the last ticks' transfers took
            while k < n_slots:
                t = schedule.now() - t0
                if t >= duration + max_lag:
                    guard.skipped += n_slots - k
                    break
                where = f"at t = {t:.2f} s of the wave"
                commanded = bus.write_goals(controller.setpoints(t))  # clamps, once
                written = schedule.now() - t0 - t
                # a loop can catch up a hiccup, not a bus slower than its period
                skipped = schedule.next(catch_up=len(work) < 3 or min(work) < period)
                guard.skipped += skipped
                k += 1 + skipped
                joints = [(rotation + i) % n for i in range(k_read)]
                rotation = (rotation + k_read) % n
                times.append(t)
                sent_rows.append(t + written)
                commanded_rows.append(commanded)
                guard.tick(t)
                read_from = schedule.now()
                try:
                    state = bus.read_state() if k_read == n else bus.read_joints(joints)
                except CommError as exc:
                    work.append(math.inf)
                    failed_in_a_row += 1
                    failed_total += 1
                    nan = np.full(n, np.nan)
                    state_rows.append((nan, nan, nan, nan))
                    sampled_rows.append(nan)
                    failed_rows.append(True)
                    if on_gap is not None:
                        on_gap(t, commanded)
                    if failed_in_a_row > max_failed_ticks:
                        raise CommError(
                            f"playback stopped after {failed_in_a_row} failed ticks in a row at t={t:.2f} s: {exc}"
                        ) from None
                    continue
                failed_in_a_row = 0
                read_to = schedule.now()
                work.append(written + read_to - read_from)
                when = np.full(n, np.nan)
                when[joints] = bus.sample_times(read_from - t0, read_to - t0, joints)
                sampled_rows.append(np.where(np.isfinite(state.position), when, np.nan))
                state_rows.append((state.position, state.load, state.voltage, state.temperature))
                failed_rows.append(False)
                last_seen = np.where(np.isfinite(state.position), state.position, last_seen)
                if watch is not None:
                    breach = watch.check(state, t)
                    if breach is not None:
                        _ramp_down(bus, np.where(np.isfinite(last_seen), last_seen, commanded))
                        raise LimitExceededError(
                            f"stopped at t = {t:.2f} s: {breach.message()}; ramped down, torque released",
                            breach.servo_id,
                            breach.quantity,
                            breach.value,
                        )
                if on_tick is not None:
                    on_tick(t, commanded, state)
            completed = True
        except BusLostError as exc:
            StopSignals.hold()
            release_after_error(bus, exc)
            raise _bus_lost(bus, exc, where) from None
        except BaseException as exc:
            StopSignals.hold()  # from here on nothing may interrupt the release
            release_after_error(bus, exc)
            raise
        StopSignals.hold()
        bus.release_torque()
    rows = len(times)

    def stack(i: int) -> np.ndarray:
        return np.vstack([r[i] for r in state_rows]) if rows else np.empty((0, n))

    return PlaybackLog(
        times=np.asarray(times, dtype=float),
        commanded=np.vstack(commanded_rows) if rows else np.empty((0, n)),
        measured=stack(0),
        load=stack(1),
        voltage=stack(2),
        temperature=stack(3),
        report=report,
        ramp_duration=ramp_time,
        failed_ticks=failed_total,
        completed=completed,
        failed=np.asarray(failed_rows, dtype=bool),
        rate=guard.report(),
        reads_per_tick=k_read,
        sent=np.asarray(sent_rows, dtype=float),
        sampled=np.vstack(sampled_rows) if rows else np.empty((0, n)),
    )


def release_after_error(bus: ServoBus, exc: BaseException) -> None:
    """Release torque while `exc` propagates; a failing release is noted, never hides exc."""
    try:
        bus.release_torque()
    except BaseException as release_exc:  # noqa: BLE001 - the original error must win
        exc.add_note(f"torque release also failed: {release_exc}")
