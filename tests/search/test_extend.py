"""`modbot evolve --resume --evaluations N` with a larger N continues a finished run to
exactly the run started with N; what cannot be extended is one line."""

from __future__ import annotations

from pathlib import Path

import pytest

from helpers import assert_one_line_error, run_main
from helpers.search import store_contents, write_config
from modbot.storage import RunStore


def _evolve(*args: str | Path) -> None:
    r = run_main("evolve", *args, "--workers", "1", "--quiet")
    assert r.returncode == 0, r.stderr


@pytest.mark.parametrize("algorithm", ["ea", "map-elites"])
def test_an_extended_run_equals_the_run_started_with_the_larger_budget(tmp_path: Path, algorithm: str) -> None:
    cfg = write_config(tmp_path / "c.yaml", initial_population=40 if algorithm == "map-elites" else 20)
    small, large = tmp_path / "small", tmp_path / "large"
    _evolve("--algorithm", algorithm, "--config", cfg, "--evaluations", "60", "--seed", "5", "--out", small)
    with RunStore.open(small) as store:
        first = store.generation_arrays()
        assert store.status == "finished" and first.evaluations[-1] >= 60
    _evolve("--resume", "--out", small, "--evaluations", "150")
    _evolve("--algorithm", algorithm, "--config", cfg, "--evaluations", "150", "--seed", "5", "--out", large)
    extended, reference = store_contents(small), store_contents(large)
    assert extended == reference  # every table, the checkpoint and the metadata (budget 150, finished)
    assert len(extended["generations"]) > len(first)
    with RunStore.open(small) as store:
        assert store.config()["evaluations"] == 150 and store.status == "finished"
    r = run_main("evolve", "--resume", "--out", small, "--evaluations", "150")
    assert r.returncode == 0 and "already finished" in r.stdout


def test_extending_to_a_budget_already_spent_only_records_it(tmp_path: Path) -> None:
    cfg = write_config(tmp_path / "c.yaml")
    out = tmp_path / "run"
    _evolve("--algorithm", "ea", "--config", cfg, "--evaluations", "60", "--seed", "2", "--out", out)
    with RunStore.open(out) as store:
        spent = int(store.generation_arrays().evaluations[-1])
        before = store_contents(out)
    assert spent > 60  # this seed's last batch overshoots the budget
    _evolve("--resume", "--out", out, "--evaluations", str(spent))
    after = store_contents(out)
    assert after["generations"] == before["generations"] and after["checkpoint"] == before["checkpoint"]
    with RunStore.open(out) as store:
        assert store.config()["evaluations"] == spent and store.status == "finished"


def test_what_cannot_be_extended_is_one_line(tmp_path: Path) -> None:
    cfg = write_config(tmp_path / "c.yaml", max_generations=2)
    out = tmp_path / "run"
    _evolve("--algorithm", "nsga2", "--config", cfg, "--seed", "1", "--out", out)
    with RunStore.open(out) as store:
        assert store.status == "finished" and "reached max_generations (2)" in str(store.stop_reason)
        before = store_contents(out)
    r = run_main("evolve", "--resume", "--out", out, "--evaluations", "1000", "--workers", "1")
    assert_one_line_error(r, f"{out} cannot be extended", "reached max_generations (2)")
    r = run_main("evolve", "--resume", "--out", out, "--evaluations", "10", "--workers", "1")
    assert_one_line_error(r, "has a budget of 60 evaluations", "not cut to 10")
    assert store_contents(out) == before
