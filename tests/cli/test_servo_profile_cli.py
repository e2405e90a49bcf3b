"""Using a servo profile (issue 12 item 4): `--servo-profile` on evolve, experiment,
evaluate and play --sim; the run store keeps the profile's content, `show` says which servo
a run simulates, a resumed run keeps its stored servo even when the file is gone, and a
cell's robot is evaluated and played with its run's servo."""

from __future__ import annotations

import dataclasses
from pathlib import Path

import numpy as np
import pytest

from helpers import assert_one_line_error, run_main
from helpers.search import best_cell, evolve_ok, experiment_stores, printed_fitness, store_contents, write_config
from helpers.servo import SLOW_SERVO, profile_file
from modbot.deploy.recording import read_root_path
from modbot.storage import RunStore


@pytest.fixture(scope="module")
def runs(tmp_path_factory: pytest.TempPathFactory) -> dict[str, Path]:
    """A run with the slow profile, the same run with the shipped servo, and the profile."""
    root = tmp_path_factory.mktemp("servo-runs")
    profile = profile_file(root / "slow.yaml")
    cfg = write_config(root / "c.yaml")
    common = ("--algorithm", "map-elites", "--config", cfg, "--seed", "3")
    said = evolve_ok(*common, "--servo-profile", profile, "--out", root / "slow")
    assert f"servo: calibrated profile {profile} of servo 1; fit RMS 0.2000 -> 0.0100 rad" in said
    evolve_ok(*common, "--out", root / "shipped")
    return {"slow": root / "slow", "shipped": root / "shipped", "profile": profile, "config": cfg}


def test_the_store_keeps_the_profile_content_and_it_changes_the_run(runs: dict[str, Path]) -> None:
    with RunStore.open(runs["slow"]) as store:
        kept = store.servo_profile()
    assert kept is not None and kept["actuator"] == SLOW_SERVO.to_dict() and kept["source"] == str(runs["profile"])
    assert kept["fit"]["rms_after"] == 0.01
    with RunStore.open(runs["shipped"]) as store:
        assert store.servo_profile() is None
    slow, shipped = store_contents(runs["slow"]), store_contents(runs["shipped"])
    assert slow["evaluations"] != shipped["evaluations"]  # same seed, other servo: other fitnesses


def test_show_says_which_servo_a_run_simulates(runs: dict[str, Path]) -> None:
    slow = run_main("show", runs["slow"])
    assert slow.returncode == 0, slow.stderr
    assert f"servo      calibrated profile {runs['profile']} (fit RMS 0.2000 -> 0.0100 rad)" in slow.stdout
    shipped = run_main("show", runs["shipped"])
    assert "servo      shipped servo (sim_models/modules.yaml)" in shipped.stdout


def test_a_resumed_run_simulates_its_stored_servo_even_when_the_file_is_gone(
    runs: dict[str, Path], tmp_path: Path
) -> None:
    profile = profile_file(tmp_path / "gone.yaml")
    common = ("--algorithm", "ea", "--config", runs["config"], "--seed", "8")
    evolve_ok(*common, "--evaluations", "100", "--servo-profile", profile, "--out", tmp_path / "straight")
    evolve_ok(*common, "--evaluations", "40", "--servo-profile", profile, "--out", tmp_path / "resumed")
    profile.unlink()
    evolve_ok("--resume", "--out", tmp_path / "resumed", "--evaluations", "100")
    assert store_contents(tmp_path / "resumed") == store_contents(tmp_path / "straight")
    other = profile_file(tmp_path / "other.yaml", dataclasses.replace(SLOW_SERVO, no_load_speed=1.0))
    r = run_main("evolve", "--resume", "--out", tmp_path / "resumed", "--evaluations", "120", "--servo-profile", other)
    assert_one_line_error(r, "simulates calibrated profile", "--servo-profile cannot change a run being resumed")
    r = run_main("evolve", "--resume", "--out", runs["shipped"], "--servo-profile", other)
    assert_one_line_error(r, "simulates the shipped servo; --servo-profile cannot change a run being resumed")


def test_a_bad_profile_is_refused_before_anything_runs(runs: dict[str, Path], tmp_path: Path) -> None:
    bad = tmp_path / "bad.yaml"
    bad.write_text("format: modbot-servo-profile\nactuator: {model: AX-18A, stall_torque: -1}\n")
    out = tmp_path / "never"
    r = run_main("evolve", "--algorithm", "ea", "--config", runs["config"], "--servo-profile", bad, "--out", out)
    assert_one_line_error(r, "bad.yaml", "stall_torque")
    assert not out.exists()
    assert_one_line_error(run_main("evaluate", "1,0", "--run", runs["shipped"], "--servo-profile", bad), "bad.yaml")


def test_a_cell_is_evaluated_with_its_runs_servo_and_another_profile_on_demand(runs: dict[str, Path]) -> None:
    cell, stored = best_cell(runs["slow"])
    r = run_main("evaluate", cell, "--run", runs["slow"])
    assert r.returncode == 0, r.stderr
    assert (
        printed_fitness(r.stdout) == pytest.approx(stored, abs=1e-4)
        and "servo: the calibrated profile of its run" in r.stdout
    )
    cell, stored = best_cell(runs["shipped"])
    r = run_main("evaluate", cell, "--run", runs["shipped"], "--servo-profile", runs["profile"])
    assert r.returncode == 0, r.stderr
    assert printed_fitness(r.stdout) != pytest.approx(stored, abs=1e-3)
    assert f"servo: calibrated profile {runs['profile']}" in r.stdout


def test_play_sim_plays_a_cell_with_its_runs_servo(runs: dict[str, Path], tmp_path: Path) -> None:
    cell, fitness = best_cell(runs["slow"])
    rec = tmp_path / "slow.rrd"
    r = run_main("play", cell, "--run", runs["slow"], "--sim", "--rerun", rec)
    assert r.returncode == 0, r.stderr
    times, xyz = read_root_path(rec)
    start = int(np.argmin(np.abs(times - 0.2)))  # TINY: 0.2 s warm-up
    assert float(np.linalg.norm(xyz[-1, :2] - xyz[start, :2])) == pytest.approx(fitness, rel=1e-6, abs=1e-9)
    with_profile = run_main("play", cell, "--run", runs["shipped"], "--sim", "--servo-profile", runs["profile"],
                            "--rerun", tmp_path / "p.rrd")  # fmt: skip
    assert with_profile.returncode == 0, with_profile.stderr


def test_servo_profile_goes_with_a_simulation(runs: dict[str, Path]) -> None:
    cell, _ = best_cell(runs["shipped"])
    r = run_main("play", cell, "--run", runs["shipped"], "--port", "/dev/ttyNONE", "--servo-profile", runs["profile"])
    assert_one_line_error(r, "--servo-profile is the simulated servo: give it with --sim or --with-sim")
    r = run_main("play", cell, "--run", runs["shipped"], "--sim", "--with-sim")
    assert_one_line_error(r, "--with-sim goes with a play on the bench")


def test_an_experiment_stores_the_profile_in_every_run(runs: dict[str, Path], tmp_path: Path) -> None:
    stores, again = experiment_stores(runs["config"], tmp_path / "exp", "--servo-profile", runs["profile"])
    for run in stores:
        with RunStore.open(run) as store:
            kept = store.servo_profile()
        assert kept is not None and kept["actuator"] == SLOW_SERVO.to_dict()
    assert_one_line_error(again, "holds a campaign with other settings")  # not without its servo
