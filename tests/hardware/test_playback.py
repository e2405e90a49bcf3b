"""The shared playback loop: verify first, bounded ramp, clamped play, torque off on every exit."""

import os
import signal
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from helpers.hardware import CROSS_PROCESS_LATENCY_MS, fake_pacer
from modbot.control.wave import WaveController
from modbot.hardware.emulator import EmulatedBus, PtyEmulator
from modbot.hardware.errors import BusMismatchError, CommError, ServoFaultError
from modbot.hardware.playback.loop import PlayOptions, play, ramp_poses

SCRIPT = Path(__file__).with_name("play_script.py")


def wave(n: int, amplitude: float = 0.5, offset: float = 0.0) -> WaveController:
    return WaveController(np.array([[amplitude, 2.0, 0.0, offset]] * n))


def test_ramp_never_exceeds_the_speed_bound() -> None:
    poses = ramp_poses(np.array([0.0, 1.0]), np.array([1.2, 0.9]), speed=0.5, period=0.02)
    steps = np.diff(np.vstack([[0.0, 1.0], poses]), axis=0)
    assert np.max(np.abs(steps)) <= 0.5 * 0.02 + 1e-12
    assert np.allclose(poses[-1], [1.2, 0.9])
    assert ramp_poses(np.zeros(2), np.zeros(2), 0.5, 0.02).shape == (0, 2)


def test_play_logs_clamped_setpoints_and_releases_torque(fake_bus, fake_clock) -> None:
    emulated = EmulatedBus.with_ids([1, 2], "AX-18A")
    pacer = fake_pacer(fake_clock)
    bus = fake_bus(emulated, [1, 2], pacer=pacer)
    controller = WaveController(np.array([[1.5, 2.0, 0.0, 1.0], [0.3, 2.0, 0.0, 0.0]]))
    seen = []
    with bus:
        opened = fake_clock()
        log = play(
            bus,
            controller,
            PlayOptions(
                duration=0.3,
                control_rate_hz=50,
                ramp_speed=20.0,
                on_tick=lambda t, c, s: seen.append((t, c.copy(), s.position.copy())),
            ),
        )
        played_for = fake_clock() - opened
    assert log.completed and log.commanded.shape == (15, 2) and len(seen) == 15
    assert np.nanmax(log.commanded) <= 1.57 and np.isclose(log.commanded[:, 0].max(), 1.57)
    assert np.allclose(log.commanded, controller.setpoints(log.times))
    assert not np.isnan(log.measured).any() and np.allclose(log.voltage, 12.0)
    assert emulated.torque_states() == {1: False, 2: False}
    # achieved period: the bus paced real time
    assert 0.29 <= log.times[-1] + 0.02 <= 0.31
    assert pacer.overruns == 0 and pacer.elapsed == pytest.approx(log.ramp_duration + 0.3)
    assert played_for == pytest.approx(log.ramp_duration + 0.3, abs=1e-3)  # slept to each deadline


def test_ramp_moves_slowly_to_the_start_pose(fake_bus) -> None:
    emulated = EmulatedBus.with_ids([1], "AX-18A")
    bus = fake_bus(emulated, [1])
    with bus:
        log = play(
            bus, wave(1, amplitude=0.0, offset=0.2), PlayOptions(duration=0.02, control_rate_hz=50, ramp_speed=0.5)
        )
    assert log.ramp_duration == pytest.approx(0.4, abs=0.03)
    goals = [v for name, v in emulated.servo(1).writes if name == "goal_position"]
    step = np.abs(np.diff(goals)).max()
    assert step <= np.ceil(0.5 * 0.02 / emulated.servo(1).model.rad_per_tick) + 1


def test_play_refuses_to_move_on_a_mismatch(fake_bus) -> None:
    emulated = EmulatedBus.with_ids([1, 2], "AX-18A")
    bus = fake_bus(emulated, [1, 2, 3])
    with pytest.raises(BusMismatchError, match="missing ID 3"), bus:
        play(bus, wave(3), PlayOptions(duration=1.0))
    assert all(not s.torque_log or s.torque_log[-1][1] is False for s in emulated.servos)
    assert not any(on for s in emulated.servos for _, on in s.torque_log)  # never enabled


def test_callback_exception_still_releases_torque(fake_bus) -> None:
    emulated = EmulatedBus.with_ids([1, 2], "AX-18A")
    bus = fake_bus(emulated, [1, 2])

    def explode(t, commanded, state):
        raise ValueError("logger broke")

    with bus, pytest.raises(ValueError, match="logger broke"):
        play(bus, wave(2), PlayOptions(duration=1.0, ramp_speed=50.0, on_tick=explode))
    assert emulated.torque_states() == {1: False, 2: False}


def test_comm_faults_stop_safely_after_bounded_ticks(fake_bus) -> None:
    emulated = EmulatedBus.with_ids([1, 2], "AX-18A")
    bus = fake_bus(emulated, [1, 2], retries=2)
    ticks = []

    def go_silent(t, commanded, state):
        ticks.append(t)
        if len(ticks) == 3:
            emulated.servo(2).faults.silent = 2 * 3  # 3 failed ticks x 2 tries, then recover

    with bus:
        log = play(bus, wave(2), PlayOptions(duration=0.3, ramp_speed=50.0, on_tick=go_silent, max_failed_ticks=3))
    assert log.completed and log.failed_ticks == 3
    assert np.isnan(log.measured[3:6]).all() and not np.isnan(log.measured[6:]).any()

    def go_dead(t, commanded, state):
        emulated.servo(2).faults.silent = -1  # for good

    with pytest.raises(CommError, match=r"after 3 failed ticks in a row.*ID 2"), bus:
        play(bus, wave(2), PlayOptions(duration=1.0, ramp_speed=50.0, on_tick=go_dead, max_failed_ticks=2))
    assert emulated.servo(1).torque_enabled is False  # the live servo was released


def test_overload_stops_playback_immediately(fake_bus) -> None:
    emulated = EmulatedBus.with_ids([1, 2], "AX-18A")
    bus = fake_bus(emulated, [1, 2])

    def overload(t, commanded, state):
        emulated.servo(1).faults.error_bits = 0x20

    with pytest.raises(ServoFaultError, match="ID 1 reports overload"), bus:
        play(bus, wave(2), PlayOptions(duration=1.0, ramp_speed=50.0, on_tick=overload))
    assert emulated.torque_states() == {1: False, 2: False}


@pytest.mark.usefixtures("no_gc_pauses")
@pytest.mark.parametrize("sig", [signal.SIGINT, signal.SIGTERM])
def test_signal_to_a_playing_process_releases_torque(sig) -> None:
    emulated = EmulatedBus.with_ids([1, 2, 3], "AX-18A")
    with PtyEmulator(emulated) as emu:
        proc = subprocess.Popen(
            [sys.executable, str(SCRIPT), emu.port, str(CROSS_PROCESS_LATENCY_MS)],
            stdout=subprocess.PIPE,
            stderr=subprocess.PIPE,
            text=True,
        )
        try:
            assert proc.stdout is not None
            line = proc.stdout.readline()  # blocks until ten ticks have been played
            assert line.strip() == "PLAYING", proc.stderr.read() if proc.stderr else ""
            assert all(emulated.torque_states().values())
            os.kill(proc.pid, sig)  # lands somewhere in the playback loop
            try:
                proc.wait(timeout=120)  # a safety net only
            except subprocess.TimeoutExpired:
                os.kill(proc.pid, signal.SIGUSR1)  # the player prints where it is stuck
                try:
                    proc.communicate(timeout=5)
                except subprocess.TimeoutExpired:
                    proc.kill()
                pytest.fail(f"the player did not stop on {sig.name}:\n{proc.communicate()[1]}")
        finally:
            if proc.poll() is None:
                proc.kill()
        err = proc.stderr.read() if proc.stderr else ""
        assert proc.returncode != 0
        expected = "KeyboardInterrupt" if sig == signal.SIGINT else "stopped by SIGTERM"
        assert expected in err
        assert emulated.torque_states() == {1: False, 2: False, 3: False}
        assert all(s.torque_log[-1][1] is False for s in emulated.servos)
