"""Schema 2 (results table, simulated / reused counts) and schema 1 stores written before
results were reused: the old ones are read everywhere and refused, in one line, for writing."""

from __future__ import annotations

import sqlite3
from pathlib import Path

import pytest

from helpers import assert_one_line_error, run_main
from helpers.store import RECORDS, write_store, write_v1_store
from modbot.errors import StoreError
from modbot.search.campaign import Job, job_status
from modbot.storage import FINISHED, SCHEMA_VERSION, ResultRow, RunStore, open_archive


def test_new_stores_are_schema_2_with_results_and_counts(tmp_path: Path) -> None:
    from dataclasses import replace

    with RunStore.create(tmp_path / "r", algorithm="ea", seed=1, config={"evaluations": 6}) as store:
        row = ResultRow(b"k" * 16, 0, 0.5, 2, 1, 3, "")
        invalid = ResultRow(b"i" * 16, 0, None, 1, 0, 1, "unstable")
        store.commit_generation(replace(RECORDS[0], simulated=2, reused=1, results=[row, invalid]))
        store.commit_generation(RECORDS[1])  # a record without counts: every child simulated
    with RunStore.open(tmp_path / "r") as store:
        assert SCHEMA_VERSION == 2 and store.schema_version == 2 and store.info().schema_version == 2
        g = store.generation_arrays()
        assert g.simulated.tolist() == [2, 2] and g.reused.tolist() == [1, 0] and g.batch.tolist() == [3, 2]
        assert store.results() == [invalid, row]  # ordered by (gen, key)
        assert store.results(up_to_gen=0) == [invalid, row]


def test_a_damaged_result_row_is_a_store_error(tmp_path: Path) -> None:
    from dataclasses import replace

    with RunStore.create(tmp_path / "r", algorithm="ea", seed=1, config={"evaluations": 6}) as store:
        store.commit_generation(replace(RECORDS[0], results=[ResultRow(b"k" * 16, 0, 0.5, 2, 1, 3, "")]))
    c = sqlite3.connect(tmp_path / "r" / "run.sqlite")
    with c:
        c.execute("UPDATE results SET m = 'two'")
    c.close()
    with RunStore.open(tmp_path / "r") as store, pytest.raises(StoreError, match=r"results row \(gen=0\): m is 'two'"):
        store.results()


def test_a_schema_1_store_reads_as_every_child_simulated(tmp_path: Path) -> None:
    old = write_v1_store(tmp_path / "old")
    new = write_store(tmp_path / "new")
    with RunStore.open(old) as a, RunStore.open(new) as b:
        assert a.schema_version == 1 and a.info().schema_version == 1
        ga, gb = a.generation_arrays(), b.generation_arrays()
        assert ga.simulated.tolist() == ga.batch.tolist() == [3, 2, 1] and ga.reused.tolist() == [0, 0, 0]
        for col in ("gen", "evaluations", "batch", "filled", "qd_score"):
            assert getattr(ga, col).tolist() == getattr(gb, col).tolist()
        assert a.generations() == b.generations()
        assert a.evaluations() == b.evaluations() and a.population() == b.population()
        assert a.results() == [] and a.elite_arrays().fitness.tolist() == b.elite_arrays().fitness.tolist()
        assert a.checkpoint() == b.checkpoint()
    assert sorted(open_archive(old).repertoire.cells) == [(1, 0), (2, 1), (3, 2)]


def test_show_cells_and_report_read_a_schema_1_store(tmp_path: Path) -> None:
    old = write_v1_store(tmp_path / "exp" / "map-elites" / "rep-01", status=FINISHED)
    r = run_main("show", old)
    assert r.returncode == 0, r.stderr
    assert "evaluations 6 / 6" in r.stdout and "6 simulated, 0 reused" in r.stdout
    r = run_main("cells", "--run", old)
    assert r.returncode == 0, r.stderr
    assert "3 of 15 cells filled" in r.stdout and "0.9000           1  * best" in r.stdout
    r = run_main("report", tmp_path / "exp", "--out", tmp_path / "report", "--quiet")
    assert r.returncode == 0 and r.stderr == "", r.stderr
    assert "| 6 / 6 | 6 | 0 |" in (tmp_path / "report" / "tables" / "runs.md").read_text()


def test_continuing_a_schema_1_run_is_one_line_and_changes_nothing(tmp_path: Path) -> None:
    old = write_v1_store(tmp_path / "old")
    before = (old / "run.sqlite").read_bytes()
    r = run_main("evolve", "--resume", "--out", old)
    assert_one_line_error(r, "modbot 0.9.0 (store schema 1)", "cannot continue it", "start a new run")
    with pytest.raises(StoreError, match="cannot continue it"):
        RunStore.open(old, readonly=False)
    assert (old / "run.sqlite").read_bytes() == before


def test_a_finished_schema_1_run_of_a_campaign_is_read_only_to_skip(tmp_path: Path) -> None:
    from modbot.config import resolve_config

    cfg = resolve_config("map-elites", {"evaluations": 6, "limits": {"max_modules": 5}})
    old = write_v1_store(tmp_path / "map-elites" / "rep-00", status=FINISHED, config=cfg.to_dict())
    before = (old / "run.sqlite").read_bytes()
    assert job_status(Job(old, cfg, 7, "map-elites rep 0")) == FINISHED  # so the campaign skips it
    assert (old / "run.sqlite").read_bytes() == before


def test_a_store_killed_while_being_created_is_created_again(tmp_path: Path) -> None:
    """Creation is one transaction, so a kill leaves at worst a database without tables; a
    new run (or a restarted campaign) creates its store in that file, garbage is refused."""
    from modbot.storage import is_blank

    blank = tmp_path / "blank"
    blank.mkdir()
    c = sqlite3.connect(blank / "run.sqlite")
    c.execute("PRAGMA journal_mode=WAL")  # what a run has written when the transaction starts
    c.close()
    assert is_blank(blank / "run.sqlite") and not is_blank(write_store(tmp_path / "full") / "run.sqlite")
    with RunStore.create(blank, algorithm="ea", seed=1, config={"evaluations": 6}) as store:
        store.commit_generation(RECORDS[0])
    with RunStore.open(blank) as store:
        assert store.algorithm == "ea" and store.last_generation() == 0
    garbage = tmp_path / "garbage"
    garbage.mkdir()
    (garbage / "run.sqlite").write_bytes(b"\x01" * 4096)
    assert not is_blank(garbage / "run.sqlite")
    with pytest.raises(StoreError, match="already holds a run"):
        RunStore.create(garbage, algorithm="ea", seed=1, config={})


def test_one_writer_at_a_time(tmp_path: Path) -> None:
    """Two processes never continue the same run: the second writer is refused in one line
    (the kernel releases the lock when the first dies, even by kill -9)."""
    run = write_store(tmp_path / "run")
    with RunStore.open(run, readonly=False):
        with pytest.raises(StoreError, match="being written by another modbot process"):
            RunStore.open(run, readonly=False)
        with RunStore.open(run) as reader:  # readers are never locked out
            assert reader.last_generation() == 2
        r = run_main("evolve", "--resume", "--out", run)
        assert_one_line_error(r, "being written by another modbot process")
    with RunStore.open(run, readonly=False) as store:  # released on close
        assert store.last_generation() == 2
