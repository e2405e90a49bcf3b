"""Bench commands refuse bad numbers where they enter (one line, exit 2), and a recording is
written where asked or nowhere (issue 11 and the hardening issue's items)."""

from __future__ import annotations

import os
from pathlib import Path

import pytest

from helpers import assert_one_line_error, run_main
from helpers.hardware import robot_file
from modbot.deploy.recording import open_recording_file
from modbot.errors import ModbotError


@pytest.mark.parametrize(
    "args,words",
    [
        (["play", "--sim", "--duration", "nan"], "argument --duration: nan is not a finite number"),
        (["play", "--sim", "--duration", "-5"], "argument --duration: -5 is outside (0, 3600]"),
        (["play", "--sim", "--duration", "1e9"], "argument --duration: 1e9 is outside (0, 3600]"),
        (["play", "--sim", "--rate", "-50"], "argument --rate: -50 is outside (0, 10000]"),
        (["play", "--sim", "--ramp-speed", "-1"], "argument --ramp-speed: -1 is outside (0, 100]"),
        (["play", "--sim", "--ramp-speed", "inf"], "argument --ramp-speed: inf is not a finite number"),
        (
            ["servos", "move", "--port", "/dev/x", "--id", "1", "--angle", "nan"],
            "argument --angle: nan is not a finite",
        ),
        (
            ["servos", "move", "--port", "/dev/x", "--id", "1", "--angle", "inf"],
            "argument --angle: inf is not a finite",
        ),
        (["servos", "move", "--port", "/dev/x", "--id", "1", "--angle", "1", "--speed", "0"], "--speed: 0 is outside"),
        (["servos", "set-id", "--port", "/dev/x", "--", "-5", "2"], "argument OLD: -5 is outside 0..253"),
        (["servos", "info", "--port", "/dev/x", "--id", "999"], "argument --id: 999 is outside 0..253"),
        (["servos", "scan", "--port", "/dev/x", "--baud", "fast"], "'fast' is not a baud rate"),
        (["pose", "--sim", "--hold", "nan"], "argument --hold: nan is not a finite number"),
    ],
)
def test_bad_numbers_are_one_line_errors_exit_2(args: list[str], words: str) -> None:
    result = run_main(*args)
    assert result.returncode == 2
    assert_one_line_error(result, words)


def test_huge_id_ranges_are_refused_before_they_are_expanded(tmp_path: Path) -> None:
    result = run_main("servos", "scan", "--port", str(tmp_path / "ttyUSB9"), "--ids", "0-100000000000")
    assert result.returncode == 2
    assert_one_line_error(result, "bad ID list '0-100000000000'", "0..253")
    wrong = run_main("servos", "move", "--port", str(tmp_path / "x"), "--baud", "all", "--id", "1", "--angle", "0")
    assert_one_line_error(wrong, "--baud all is for `servos scan`")


def test_a_recording_goes_where_asked_through_a_temporary_file_or_nowhere(tmp_path: Path) -> None:
    target = tmp_path / "recs" / "play.rrd"
    partial = open_recording_file(target)
    assert partial.parent == target.parent and partial.name.startswith(".play.rrd.") and not target.exists()
    locked = tmp_path / "locked"
    locked.mkdir()
    locked.chmod(0o500)
    try:
        if os.geteuid() != 0:
            with pytest.raises(ModbotError, match=r"cannot write the recording in .*locked/: Permission denied"):
                open_recording_file(locked / "play.rrd")
    finally:
        locked.chmod(0o700)
    with pytest.raises(ModbotError, match="it is a folder"):
        open_recording_file(tmp_path)


def test_play_never_falls_back_to_the_temp_folder_nor_writes_through_a_planted_symlink(tmp_path: Path) -> None:
    """Today's defect: an unwritable --rerun fell back to $TMPDIR/<name>, following a symlink
    planted there. Now: one line before anything moves, and the planted file is untouched."""
    planted_tmp = tmp_path / "tmp"
    planted_tmp.mkdir()
    victim = tmp_path / "victim.txt"
    victim.write_text("precious")
    (planted_tmp / "play.rrd").symlink_to(victim)
    robot = robot_file(tmp_path / "robot.yaml", 1)
    old = os.environ.get("TMPDIR")
    os.environ["TMPDIR"] = str(planted_tmp)
    try:
        result = run_main(
            "play", "--robot", robot, "--sim", "--duration", "0.05", "--rerun", "/proc/modbot-nowhere/play.rrd"
        )
    finally:
        if old is None:
            del os.environ["TMPDIR"]
        else:
            os.environ["TMPDIR"] = old
    assert_one_line_error(result, "cannot write the recording in /proc/modbot-nowhere/")
    assert victim.read_text() == "precious"
    # a symlink at the target itself is refused before anything plays, never written through
    target = tmp_path / "out.rrd"
    target.symlink_to(victim)
    refused = run_main("play", "--robot", robot, "--sim", "--duration", "0.05", "--rerun", target)
    assert refused.returncode == 2
    assert_one_line_error(refused, "symbolic link")
    assert victim.read_text() == "precious" and target.is_symlink()
