"""`modbot calibrate` as a user runs it (issue 12 item 3): against a pty emulator in this
process, it plays the excitation, fits and writes the profile and its data; it refuses a
config without the bench's limits, a servo in wheel mode, a missing ID (on the bus or on
the command line) with one line; Ctrl-C during the excitation exits 130 with torque
released and no profile. The emulator is the witness of what reached the servos."""

from __future__ import annotations

import os
import signal
import subprocess
from collections.abc import Iterator
from pathlib import Path

import pytest
import yaml

from helpers import assert_one_line_error, modbot_process, run_cli, run_main, wait_until
from helpers.hardware import bench_config
from helpers.servo import SLOW_SERVO, profile_file
from modbot.calibration.record import load_records
from modbot.config.servo_profile import load_servo_profile
from modbot.hardware.emulator import EmulatedBus, PtyEmulator
from modbot.simulation.servo import shipped_servo

LIMITS = {"speed_limit": 3.0, "torque_limit": 0.8}


@pytest.fixture
def emulator(no_gc_pauses: None) -> Iterator[PtyEmulator]:
    with PtyEmulator(EmulatedBus.with_ids([1, 2], "AX-18A")) as emu:
        yield emu


def test_what_calibrate_refuses_before_the_port_is_opened(tmp_path: Path) -> None:
    out = tmp_path / "p.yaml"
    port = ("--port", "/dev/ttyNEVEROPENED")
    assert_one_line_error(
        run_main("calibrate", *port, "--id", "1", "--out", out), "needs the bench's limits", "--hardware"
    )
    no_limits = bench_config(tmp_path / "bare.yaml", [1])
    r = run_main("calibrate", *port, "--id", "1", "--hardware", no_limits, "--out", out)
    assert_one_line_error(r, f"{no_limits}: a calibration moves the servo", "set speed_limit and torque_limit")
    limited = bench_config(tmp_path / "limited.yaml", [1], **LIMITS)
    r = run_main("calibrate", *port, "--hardware", limited, "--out", out)
    assert_one_line_error(r, "say which servo to calibrate: --id N")
    for bad, words in (("0.2", "is not KG@M"), ("-1@0.1", "kg"), ("0.2@nan", "m")):
        r = run_main("calibrate", *port, "--id", "1", "--hardware", limited, f"--load={bad}", "--out", out)
        assert_one_line_error(r, "--load", words)
    assert_one_line_error(run_main("calibrate", *port, "--id", "1,1", "--hardware", limited, "--out", out), "twice")
    assert_one_line_error(run_main("calibrate", *port, "--id", "1", "--hardware", limited, "--out", tmp_path),
                          "is a folder")  # fmt: skip
    assert_one_line_error(
        run_main("calibrate", *port, "--combine", out, "--out", out), "--combine merges profiles already written"
    )
    assert not out.exists()


@pytest.mark.usefixtures("no_gc_pauses")
def test_a_servo_in_wheel_mode_or_missing_is_one_line_and_nothing_moves(tmp_path: Path) -> None:
    with PtyEmulator(EmulatedBus.with_ids([1], "AX-18A")) as emu:
        emu.bus.servo(1).set_register("ccw_angle_limit", 0)
        config = bench_config(tmp_path / "b.yaml", [1], **LIMITS)
        r = run_cli("calibrate", "--port", emu.port, "--id", "1", "--hardware", config, "--out", tmp_path / "p.yaml")
        assert r.returncode == 3
        assert_one_line_error(r, "ID 1 is in wheel mode", "modbot servos joint-mode")
        r = run_cli("calibrate", "--port", emu.port, "--id", "2", "--hardware", config, "--out", tmp_path / "p.yaml")
        assert r.returncode == 3
        assert_one_line_error(r, "missing ID 2")
        assert not any(on for _, on in emu.bus.servo(1).torque_log)
    assert not (tmp_path / "p.yaml").exists()


def test_calibrate_plays_the_excitation_fits_and_writes_the_profile(emulator: PtyEmulator, tmp_path: Path) -> None:
    config = bench_config(tmp_path / "b.yaml", [1, 2], **LIMITS)
    out = tmp_path / "profiles" / "servo-profile.yaml"
    r = run_cli(
        "calibrate", "--port", emulator.port, "--id", "2", "--hardware", config, "--out", out,
        "--seconds", "6", "--fit-evaluations", "3", "--ramp-speed", "5",
    )  # fmt: skip
    assert r.returncode == 0, r.stderr
    assert "calibrating ID 2 (AX-18A)" in r.stdout and "torque limit 0.8" in r.stdout
    assert "RMS sim-vs-bench over the excitation:" in r.stdout and f"--servo-profile {out}" in r.stdout
    servo = emulator.bus.servo(2)
    assert [on for _, on in servo.torque_log if on] == [True] and not servo.torque_enabled
    assert emulator.bus.servo(1).torque_log == []  # the other servo was never driven
    profile = load_servo_profile(out)
    assert profile.fit["servos"] == [2] and profile.fit["rms_after"] <= profile.fit["rms_before"]
    assert profile.actuator.stall_torque == pytest.approx(0.8 * shipped_servo().stall_torque)
    (record,) = load_records(out.with_name("servo-profile.data.json"))
    assert record.servo_id == 2 and record.sample_times.size > 200
    assert yaml.safe_load(out.read_text())["fit"]["data"] == "servo-profile.data.json"


def test_ctrl_c_during_the_excitation_exits_130_with_torque_released_and_no_profile(
    emulator: PtyEmulator, tmp_path: Path
) -> None:
    config = bench_config(tmp_path / "b.yaml", [1], **LIMITS)
    out = tmp_path / "p.yaml"
    proc = modbot_process(
        "calibrate", "--port", emulator.port, "--id", "1", "--hardware", config, "--out", out, "--seconds", "60",
        "--ramp-speed", "5",
    )  # fmt: skip
    servo = emulator.bus.servo(1)
    wait_until(
        lambda: proc.poll() is not None or sum(1 for n, _ in servo.writes if n == "goal_position") > 30,
        "the excitation to be under way (goals reaching the servo)",
    )
    assert proc.poll() is None, proc.communicate()[1]
    assert servo.torque_enabled
    os.kill(proc.pid, signal.SIGINT)
    try:
        _, err = proc.communicate(timeout=120)  # a safety net only
    except subprocess.TimeoutExpired:
        proc.kill()
        pytest.fail(f"calibrate did not stop:\n{proc.communicate()[1]}")
    assert proc.returncode == 130, err
    assert_one_line_error(err, "interrupted; torque released; no profile was written")
    assert not servo.torque_enabled and servo.torque_log[-1][1] is False
    assert not out.exists()


def test_combine_writes_the_median_of_profiles(tmp_path: Path) -> None:
    a = profile_file(tmp_path / "a.yaml", SLOW_SERVO, servos=[1])
    b = profile_file(tmp_path / "b.yaml", shipped_servo(), servos=[2])
    c = profile_file(tmp_path / "c.yaml", SLOW_SERVO, servos=[3])
    r = run_main("calibrate", "--combine", a, b, c, "--out", tmp_path / "all.yaml")
    assert r.returncode == 0, r.stderr
    assert "combined 3 profiles (median of every parameter)" in r.stdout
    combined = load_servo_profile(tmp_path / "all.yaml")
    assert combined.actuator == SLOW_SERVO and combined.fit["servos"] == [1, 2, 3]
    assert_one_line_error(run_main("calibrate", "--combine", tmp_path / "nope.yaml", "--out", tmp_path / "x.yaml"),
                          "nope.yaml")  # fmt: skip
