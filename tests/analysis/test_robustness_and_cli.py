"""Missing, in-progress and corrupted runs; `modbot show`; one-line CLI errors (subprocesses)."""

from __future__ import annotations

import csv
import hashlib
import os
import shutil
import sqlite3
from pathlib import Path

import pytest

from helpers import assert_one_line_error, run_cli, run_main
from modbot.analysis.terminal import render_heatmap
from modbot.storage import RunStore


def _digest(root: Path) -> dict[str, str]:
    return {
        str(p.relative_to(root)): hashlib.sha256(p.read_bytes()).hexdigest()
        for p in sorted(root.rglob("*"))
        if p.is_file()
    }


@pytest.fixture(scope="module")
def messy(experiment: Path, tmp_path_factory: pytest.TempPathFactory, run_maker) -> Path:
    """Two good EA runs, a copy marked running, a run stopped early, and three bad folders."""
    root = tmp_path_factory.mktemp("messy")
    for rep in ("rep-01", "rep-02"):
        shutil.copytree(experiment / "ea" / rep, root / "ea" / rep)
    shutil.copytree(experiment / "nsga2" / "rep-01", root / "marked" / "rep-01")
    with sqlite3.connect(root / "marked" / "rep-01" / "run.sqlite") as c:
        c.execute("UPDATE meta SET value = 'running' WHERE key = 'status'")
        c.execute("DELETE FROM generations WHERE gen > 0")
    c.close()
    run_maker(root / "early" / "rep-01", "nsga2", seed=5, generations=1)
    (root / "empty").mkdir()
    (root / "random" / "rep-01").mkdir(parents=True)
    (root / "random" / "rep-01" / "run.sqlite").write_bytes(os.urandom(8192))
    good = (experiment / "map-elites" / "rep-01" / "run.sqlite").read_bytes()
    (root / "truncated" / "rep-01").mkdir(parents=True)
    (root / "truncated" / "rep-01" / "run.sqlite").write_bytes(good[: len(good) // 3])
    return root


def test_report_skips_bad_runs_with_warnings_and_marks_running(messy: Path, tmp_path: Path) -> None:
    before = _digest(messy)
    dirs = [messy / d for d in ("ea", "marked", "early", "empty", "random", "truncated")] + [messy / "nowhere"]
    r = run_main("report", *dirs, "--out", tmp_path / "rep")  # in-process: no re-import
    assert r.returncode == 0, r.stderr
    err = r.stderr
    progress = ("reading runs: ", "rendering GIFs: ")  # plain progress lines (stderr is no terminal here)
    warnings = [line for line in err.splitlines() if line and not line.startswith(progress)]
    assert all(line.startswith("modbot: warning: skipped") for line in warnings), err
    for bad in ("empty", "random", "truncated", "nowhere"):
        assert sum(bad in line for line in warnings) == 1, err
    runs = list(csv.DictReader((tmp_path / "rep" / "tables" / "runs.csv").open()))
    status = {Path(r["path"]).parent.parent.name: r["status"] for r in runs}
    assert status == {
        "ea": "finished",
        "marked": "running (up to generation 0)",
        "early": "running (up to generation 0)",
    }
    md = (tmp_path / "rep" / "report.md").read_text()
    assert "running (up to generation 0)" in md and "truncated" in md and "still in progress" in md
    # final values at the count every run reached: the first generation of the cut runs
    # (20 children, of which identical random robots reuse one result)
    first = []
    for d in ("marked", "early"):
        with RunStore.open(messy / d / "rep-01") as s:
            first.append(s.generations()[0]["evaluations"])
    assert f"at {min(first)} evaluations" in md
    assert _digest(messy) == before  # run folders are only read


def test_only_unusable_folders_is_a_one_line_error(messy: Path, tmp_path: Path) -> None:
    res = run_cli("report", messy / "empty", messy / "random", "--out", tmp_path / "rep")
    assert res.returncode != 0
    errors = [line for line in res.stderr.splitlines() if line.startswith("modbot: error")]
    assert len(errors) == 1 and "no readable modbot run" in errors[0]
    assert "Traceback" not in res.stderr and not (tmp_path / "rep" / "report.md").exists()


def test_report_refuses_to_write_into_a_run_folder(messy: Path) -> None:
    res = run_cli("report", messy / "ea", "--out", messy / "ea" / "rep-01" / "report")
    assert res.stderr.count("\n") == 1
    assert_one_line_error(res, "inside the run folder")
    assert not (messy / "ea" / "rep-01" / "report").exists()


def test_show_prints_the_numbers_of_the_store(experiment: Path) -> None:
    run = experiment / "map-elites" / "rep-02"
    with RunStore.open(run) as s:
        g = s.generations()[-1]
        best = max(e.fitness for e in s.elites().values())
        seed, n_cells = s.seed, len(s.elites())
    res = run_cli("show", run)
    assert res.returncode == 0, res.stderr
    out = res.stdout
    assert "MAP-Elites" in out and f"seed       {seed}" in out and "finished" in out
    assert f"evaluations {g['evaluations']} / 40" in out and f"generations {g['gen'] + 1}" in out
    assert f"best fitness {best:.4f} m" in out
    assert f"coverage   {100 * g['coverage']:.1f}% ({n_cells} of 210 cells)" in out
    assert f"QD-score   {g['qd_score']:.4f}" in out
    assert "\x1b[" not in out  # not a TTY: plain characters
    grid = [line for line in out.splitlines() if line.startswith("j=")]
    assert len(grid) == 20 and sum(line.count("·") for line in grid) == 210 - n_cells


def test_show_of_a_corrupted_run_is_one_line(messy: Path) -> None:
    res = run_cli("show", messy / "random" / "rep-01")
    assert res.stderr.count("\n") == 1
    assert_one_line_error(res, "random")


def test_text_heatmap_colour_and_plain() -> None:
    cells = {(1, 0): 0.0, (2, 3): 1.0, (3, 17): 0.5}
    plain = render_heatmap(cells, 20, colour=False)
    rows = {line.split()[0]: line for line in plain.splitlines() if line.startswith("j=")}
    assert rows["j=0"][5:7] == "11" and rows["j=3"][7:9] == "##" and rows["j=17"][9:11] == "66"
    coloured = render_heatmap(cells, 20, colour=True)
    assert coloured.count("\x1b[48;5;") == 3 + 10  # three cells and the ten-step legend
    assert "\x1b[48;2;" in render_heatmap(cells, 20, colour=True, truecolour=True)
    assert "fitness (m)" in plain and "max 1" in plain
