"""Faults and exits of a play (issue 11 item 6): the port vanishing, Ctrl-C (twice), SIGTERM,
a servo that dies mid-play. `modbot play` runs as a user runs it, in a subprocess, against a
pty emulator in this process; the emulator is the witness of what reached the servos."""

from __future__ import annotations

import os
import signal
import subprocess
from collections.abc import Iterator
from pathlib import Path

import numpy as np
import pytest

from helpers import assert_error_after_warnings, modbot_process, wait_until
from helpers.hardware import bench_config, robot_file, timed_bench
from modbot.control.wave import WaveController
from modbot.hardware.emulator import EmulatedBus, PtyEmulator
from modbot.hardware.errors import BusLostError, CommError
from modbot.hardware.playback.loop import PlayOptions, play

IDS = [1, 2, 3]


@pytest.fixture
def bench(tmp_path: Path, no_gc_pauses: None) -> Iterator[tuple[PtyEmulator, Path, Path]]:
    with PtyEmulator(EmulatedBus.with_ids(IDS, "AX-18A")) as emu:
        yield emu, robot_file(tmp_path / "robot.yaml", len(IDS)), bench_config(tmp_path / "bench.yaml", IDS)


def _player(emu: PtyEmulator, robot: Path, config: Path, tmp_path: Path) -> subprocess.Popen[str]:
    proc = modbot_process(
        "play", "--robot", robot, "--port", emu.port, "--hardware", config, "--duration", "60",
        "--ramp-speed", "50", "--rerun", tmp_path / "play.rrd",
    )  # fmt: skip
    wait_until(
        lambda: proc.poll() is not None or all(len(s.writes) > 30 for s in emu.bus.servos),
        "the play to be under way (goals reaching every servo)",
    )
    assert proc.poll() is None, proc.communicate()[1]
    assert all(emu.bus.torque_states().values())
    return proc


def _finish(proc: subprocess.Popen[str]) -> tuple[int, str]:
    try:
        _, err = proc.communicate(timeout=120)  # a safety net only
    except subprocess.TimeoutExpired:
        proc.kill()
        pytest.fail(f"the player did not stop:\n{proc.communicate()[1]}")
    # A busy machine may make the player warn that its control rate dropped: load, not the exit
    # under test, so that one warning is left out of the one-line check.
    kept = [line for line in err.splitlines(keepends=True) if not line.startswith("modbot: warning: control rate")]
    return proc.returncode, "".join(kept)


def test_the_port_vanishing_mid_play_is_one_line_exit_4_naming_who_holds_torque(bench, tmp_path) -> None:  # type: ignore[no-untyped-def]
    emu, robot, config = bench
    proc = _player(emu, robot, config, tmp_path)
    emu.vanish()  # the USB cable is pulled
    code, err = _finish(proc)
    assert code == 4, err
    line = assert_error_after_warnings(
        err, "lost the bus at t = ", "the port went away", "servos 1, 2, 3 may still hold torque"
    )
    assert "switch their power off" in line
    assert emu.bus.torque_states() == dict.fromkeys(IDS, True)  # they do: nothing could reach them
    assert (tmp_path / "play.rrd").stat().st_size > 0  # the recording of what was played is there


def test_ctrl_c_exits_130_with_torque_released_and_a_second_one_cannot_cut_the_release(bench, tmp_path) -> None:  # type: ignore[no-untyped-def]
    emu, robot, config = bench
    proc = _player(emu, robot, config, tmp_path)
    seconds: list[int] = []
    servo = emu.bus.servo(1)
    write = servo.write

    def second_ctrl_c(address: int, data: bytes) -> None:
        if address == 24 and data[:1] == b"\x00" and not seconds:
            os.kill(proc.pid, signal.SIGINT)  # while the first release is waiting for its reply
            seconds.append(1)
        write(address, data)

    servo.write = second_ctrl_c  # type: ignore[method-assign]
    os.kill(proc.pid, signal.SIGINT)
    code, err = _finish(proc)
    assert seconds, "the release never started"
    assert code == 130, err
    assert_error_after_warnings(err, "interrupted; torque released")
    assert emu.bus.torque_states() == dict.fromkeys(IDS, False)
    assert all(s.torque_log[-1][1] is False for s in emu.bus.servos)
    assert (tmp_path / "play.rrd").exists() and not list(tmp_path.glob(".play.rrd.*"))


def test_sigterm_exits_130_with_torque_released(bench, tmp_path) -> None:  # type: ignore[no-untyped-def]
    emu, robot, config = bench
    proc = _player(emu, robot, config, tmp_path)
    proc.terminate()
    code, err = _finish(proc)
    assert code == 130, err
    assert_error_after_warnings(err, "stopped by SIGTERM")
    assert emu.bus.torque_states() == dict.fromkeys(IDS, False)


def test_a_servo_that_falls_silent_under_modbot_play_is_exit_3_naming_it_and_its_torque(bench, tmp_path) -> None:  # type: ignore[no-untyped-def]
    emu, robot, config = bench
    proc = _player(emu, robot, config, tmp_path)
    emu.bus.servo(2).faults.silent = -1  # it still obeys, but never answers again
    code, err = _finish(proc)
    assert code == 3, err
    line = assert_error_after_warnings(err, "playback stopped", "ID 2", "servo 2 may still hold torque")
    assert "switch its power off" in line and "the others ramped down and released" in line
    assert not emu.bus.servo(1).torque_enabled and not emu.bus.servo(3).torque_enabled


def test_a_servo_that_dies_mid_play_stops_it_and_the_others_are_released() -> None:
    emulated, bus, _ = timed_bench(IDS, latency_s=0.001, retries=2)
    emulated.servo(2).faults.stop_after_packets = 40
    with pytest.raises(CommError, match=r"failed ticks in a row .* ID 2 .*no reply") as info, bus:
        play(bus, WaveController(np.array([[0.3, 2.0, 0.0, 0.0]] * 3)), PlayOptions(duration=5.0, ramp_speed=50.0))
    assert "torque release also failed" in "".join(getattr(info.value, "__notes__", []))
    assert not emulated.servo(1).torque_enabled and not emulated.servo(3).torque_enabled
    assert info.value.exit_code == 3


def test_a_vanished_in_process_bus_is_bus_lost_with_the_servos_named() -> None:
    emulated, bus, _ = timed_bench(IDS, latency_s=0.001)
    emulated.vanish_after_packets = 60
    with pytest.raises(BusLostError) as info, bus:
        play(bus, WaveController(np.array([[0.3, 2.0, 0.0, 0.0]] * 3)), PlayOptions(duration=5.0, ramp_speed=50.0))
    assert info.value.exit_code == 4
    assert "servos 1, 2, 3 may still hold torque" in str(info.value) and "bench0" in str(info.value)
    emulated2, bus2, _ = timed_bench(IDS, latency_s=0.001)
    emulated2.vanish_after_packets = 2  # gone before torque ever came on
    with pytest.raises(BusLostError, match="no servo had torque on"):
        bus2.open()
        try:
            play(bus2, WaveController(np.zeros((3, 4))), PlayOptions(duration=1.0))
        finally:
            bus2.close()
