"""The playback loop every backend shares: verify, ramp, play the wave, always release torque.

The same clamped WaveController computes setpoints here as in the fitness evaluation; the
bus decides what "a period passes" means (real-time pacing on hardware, physics steps in
simulation). Torque is released on every way out: normal end, Ctrl-C, SIGTERM, any error.
Goals are handed to ``bus.write_goals`` as they are: the bus clamps them to its joints'
limits, once (see :mod:`modbot.hardware.bus`), and returns what it sent, which is logged.
"""

from __future__ import annotations

import math
import signal
import threading
from collections.abc import Callable, Mapping
from dataclasses import dataclass
from types import FrameType
from typing import Self

import numpy as np

from modbot.control.wave import WaveController
from modbot.hardware.bus import JointState, ServoBus, VerifyReport
from modbot.hardware.errors import CommError, PlaybackStopped

TickCallback = Callable[[float, np.ndarray, JointState], None]


@dataclass(frozen=True)
class PlaybackLog:
    """What happened during the play phase, one row per control tick (channel order).

    times: (T,) s since the wave started; commanded: (T, J) rad, clamped goals sent;
    measured/load/voltage/temperature: (T, J), NaN where not measured or a tick failed.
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


class _SigtermAsException:
    """While active, SIGTERM raises PlaybackStopped in the main thread; restores on exit."""

    def __init__(self) -> None:
        self._old: object = None
        self._active = False
        self.fired = False

    def __enter__(self) -> Self:
        if threading.current_thread() is threading.main_thread():
            self._old = signal.signal(signal.SIGTERM, self._raise)
            self._active = True
        return self

    def _raise(self, signum: int, frame: FrameType | None) -> None:
        if self.fired:  # a second SIGTERM must not interrupt the torque release
            return
        self.fired = True
        raise PlaybackStopped("playback stopped by SIGTERM; torque released")

    def __exit__(self, *exc: object) -> None:
        if self._active:
            signal.signal(signal.SIGTERM, self._old)  # type: ignore[arg-type]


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


def play(
    bus: ServoBus,
    controller: WaveController,
    duration: float,
    *,
    control_rate_hz: float = 50.0,
    ramp_speed: float = 0.5,
    expected: Mapping[int, str] | None = None,
    on_tick: TickCallback | None = None,
    max_failed_ticks: int = 3,
) -> PlaybackLog:
    """Play `controller` on an open `bus` for `duration` s; returns the log.

    Verifies the bus first (BusMismatchError, nothing moves, on a mismatch); ramps from the
    present pose to the controller's start pose at <= ramp_speed rad/s; then at each tick
    writes the clamped setpoints, lets one period pass, reads the state and calls
    on_tick(t, commanded, state). A tick whose transfer fails (after the bus's own retries)
    is logged as NaN; more than `max_failed_ticks` in a row stops with CommError. Torque
    is released on every exit path.
    """
    if controller.n_joints != bus.n_joints:
        raise ValueError(f"controller has {controller.n_joints} joints, bus has {bus.n_joints}")
    if duration < 0 or control_rate_hz <= 0:
        raise ValueError("duration must be >= 0 and control_rate_hz > 0")
    period = 1.0 / control_rate_hz
    n_ticks = int(round(duration * control_rate_hz))
    j = bus.n_joints
    times = np.arange(n_ticks) * period
    commanded = np.full((n_ticks, j), np.nan)
    measured, load, volt, temp = (np.full((n_ticks, j), np.nan) for _ in range(4))

    report = bus.verify(expected)  # raises before any torque is applied
    failed_in_a_row = failed_total = 0
    ramp_time = 0.0
    completed = False
    with _SigtermAsException() as sigterm:
        try:
            bus.enable_torque()
            # The ramp is planned between poses inside the joint limits (bus.clamp is the
            # clamp write_goals applies), so its length is what the joints really travel.
            present = bus.clamp(bus.read_state().position)
            start_pose = bus.clamp(controller.start_pose())
            for pose in ramp_poses(present, start_pose, ramp_speed, period):
                bus.write_goals(pose)
                bus.advance(period)
                ramp_time += period
            for k in range(n_ticks):
                t = float(times[k])
                try:
                    commanded[k] = bus.write_goals(controller.setpoints(t))  # clamps, once
                    bus.advance(period)
                    state = bus.read_state()
                except CommError as exc:
                    failed_in_a_row += 1
                    failed_total += 1
                    if failed_in_a_row > max_failed_ticks:
                        raise CommError(
                            f"playback stopped after {failed_in_a_row} failed ticks in a row at t={t:.2f} s: {exc}"
                        ) from None
                    continue
                failed_in_a_row = 0
                measured[k], load[k] = state.position, state.load
                volt[k], temp[k] = state.voltage, state.temperature
                if on_tick is not None:
                    on_tick(t, commanded[k], state)
            completed = True
        except BaseException as exc:
            sigterm.fired = True  # from here on nothing may interrupt the release
            _release_after_error(bus, exc)
            raise
        sigterm.fired = True
        bus.release_torque()
    return PlaybackLog(times, commanded, measured, load, volt, temp, report, ramp_time, failed_total, completed)


def _release_after_error(bus: ServoBus, exc: BaseException) -> None:
    """Release torque while `exc` propagates; a failing release is noted, never hides exc."""
    try:
        bus.release_torque()
    except BaseException as release_exc:  # noqa: BLE001 - the original error must win
        exc.add_note(f"torque release also failed: {release_exc}")
