"""Run discovery: the one module that finds run folders and stores on disk."""

from __future__ import annotations

import os
from pathlib import Path

import pytest

from helpers.store import edit, write_store
from modbot.analysis.loading import load_runs
from modbot.storage import (
    NoRunError,
    Skipped,
    find_stores,
    is_run,
    newest_run,
    open_archive,
    run_created,
    run_name,
    runs_under,
)


def test_find_stores_at_any_depth_each_once(tmp_path: Path) -> None:
    a = write_store(tmp_path / "exp" / "ea" / "rep-01", generations=1)
    b = write_store(tmp_path / "exp" / "deep" / "er" / "still" / "rep-02", generations=1)
    (tmp_path / "empty").mkdir()
    found, skipped = find_stores([tmp_path / "exp", a, a / "run.sqlite", tmp_path / "empty", tmp_path / "nowhere"])
    assert found == [b / "run.sqlite", a / "run.sqlite"]  # sorted under exp/, then duplicates dropped
    assert skipped == [
        Skipped(tmp_path / "empty", "no modbot run here (no run.sqlite in it or below)"),
        Skipped(tmp_path / "nowhere", "no such file or folder"),
    ]


def test_runs_under_stops_at_runs_and_at_its_depth(tmp_path: Path) -> None:
    shallow = write_store(tmp_path / "a" / "rep-01", generations=0)
    write_store(tmp_path / "a" / "rep-01" / "nested", generations=0)  # inside a run: not searched
    write_store(tmp_path / "b" / "c" / "d" / "too-deep", generations=0)
    top = write_store(tmp_path / "top", generations=0)
    assert runs_under(tmp_path) == [top, shallow]
    assert is_run(top) and not is_run(tmp_path / "a")


def test_newest_run_prefers_the_stores_record_then_the_folder_time(tmp_path: Path) -> None:
    root = tmp_path / "runs"
    old = write_store(root / "zzz-old", generations=0, created=1000.0)
    new = write_store(root / "aaa-new", generations=0, created=2000.0)
    os.utime(old, (3000.0, 3000.0))
    assert run_created(old) == 1000.0 and newest_run(root) == new
    with edit(old) as conn:
        conn.execute("DELETE FROM meta WHERE key = 'created'")
    os.utime(old, (3000.0, 3000.0))  # editing touched the folder
    assert run_created(old) == 3000.0 and newest_run(root) == old
    with pytest.raises(NoRunError, match=r"no run found under .*: run `modbot evolve` first or pass --run DIR"):
        newest_run(tmp_path / "none")


def test_run_names(tmp_path: Path) -> None:
    assert run_name(tmp_path / "map-elites" / "rep-03") == "map-elites-rep-03"
    assert run_name(tmp_path / "ea-20240101-seed3") == "ea-20240101-seed3"


def test_open_archive_uses_the_runs_grid(tmp_path: Path) -> None:
    archive = open_archive(write_store(tmp_path / "exp" / "me" / "rep-01"))
    assert archive.name == "me-rep-01" and archive.seed == 7 and archive.algorithm == "map-elites"
    assert archive.max_modules == 5 and archive.n_cells == 15 and sorted(archive.entries) == [(1, 0), (2, 1), (3, 2)]
    with pytest.raises(NoRunError, match="is a folder of 1 run, not one run"):
        open_archive(tmp_path / "exp")


def test_the_report_finds_runs_through_discovery(tmp_path: Path) -> None:
    write_store(tmp_path / "exp" / "map-elites" / "rep-01")
    write_store(tmp_path / "exp" / "map-elites" / "rep-02", generations=0)  # nothing committed yet
    warnings: list[str] = []
    runs, skipped = load_runs([tmp_path / "exp"], warnings.append)
    assert [r.max_modules for r in runs] == [5] and runs[0].n_cells == 15 and runs[0].budget == 6
    assert runs[0].repertoire() == {(1, 0): 0.3, (2, 1): 0.9, (3, 2): 0.1}
    assert runs[0].repertoire(up_to_gen=0) == {(1, 0): 0.3, (2, 1): 0.5}
    assert len(skipped) == 1 and "has not committed any generation yet" in warnings[0]
