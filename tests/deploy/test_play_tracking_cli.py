"""`modbot play --port P [--with-sim]` as a user runs it (issue 12 items 1 and 2): after the
play, the tracking of every joint is printed and written next to the recording; with
--with-sim the same goals are replayed in MuJoCo, the sim-vs-real RMS per joint printed and
both trees recorded in one file."""

from __future__ import annotations

import json
from pathlib import Path

import pytest
from rerun.chunk import RrdReader

from helpers import run_cli
from helpers.hardware import bench_config, robot_file
from helpers.servo import profile_file
from modbot.hardware.emulator import EmulatedBus, PtyEmulator

IDS = [1, 2, 3]


@pytest.mark.usefixtures("no_gc_pauses")
def test_play_with_sim_prints_and_writes_tracking_and_records_both_trees(tmp_path: Path) -> None:
    robot = robot_file(tmp_path / "robot.yaml", len(IDS))
    profile = profile_file(tmp_path / "slow.yaml")
    rec = tmp_path / "bench.rrd"
    with PtyEmulator(EmulatedBus.with_ids(IDS, "AX-18A")) as emu:
        r = run_cli(
            "play", "--robot", robot, "--port", emu.port, "--hardware", bench_config(tmp_path / "b.yaml", IDS),
            "--duration", "2", "--ramp-speed", "20", "--rerun", rec, "--with-sim", "--servo-profile", profile,
        )  # fmt: skip
        assert r.returncode == 0, r.stderr
        assert emu.bus.torque_states() == dict.fromkeys(IDS, False)
    for i in IDS:
        assert f"tracking ID {i}: RMS " in r.stdout and f"sim vs real ID {i}: RMS " in r.stdout
    tracking = tmp_path / "bench.tracking.json"
    assert f"tracking: {tracking}" in r.stdout
    doc = json.loads(tracking.read_text())
    assert [j["id"] for j in doc["tracking"]] == IDS and all(j["samples"] > 0 for j in doc["tracking"])
    assert doc["sim_vs_real"]["servo"].startswith(f"calibrated profile {profile}")
    paths = {c.entity_path for c in RrdReader(rec).stream().collect().stream()}
    assert {
        "/real/joints/id1/measured",
        "/sim/joints/id1/measured",
        "/real/joints/id1/error",
        "/real/tracking",
    } <= paths
