"""Runs with different budgets: a run with no data at the compared count is named, never
dropped; no library warning leaks; reuse counts and stalled runs are reported."""

from __future__ import annotations

import csv
import re
import warnings
from pathlib import Path

import pytest

from analysis.conftest import TINY
from helpers import run_cli
from modbot.config import resolve_config
from modbot.search.evaluators import SerialEvaluator
from modbot.search.runner import EvolutionRun
from modbot.storage import RunStore


def _run(run_dir: Path, algorithm: str, seed: int, generations: int | None = None, **over: object) -> Path:
    cfg = resolve_config(algorithm, {**TINY, **over})
    with RunStore.create(run_dir, algorithm=algorithm, seed=seed, config=cfg.to_dict()) as store:
        run = EvolutionRun(cfg, seed, store)
        if generations is None:
            run.run(SerialEvaluator())
        else:
            for _ in range(generations):
                run.step(SerialEvaluator())
    return run_dir


@pytest.fixture(scope="module")
def budgets(tmp_path_factory: pytest.TempPathFactory) -> Path:
    """EA runs of 40 evaluations (one stopped after its first batch of 20), MAP-Elites runs
    whose initial batch is 60: at the common count MAP-Elites has not finished a generation.
    Plus an NSGA-II run that stalled (no variation)."""
    root = tmp_path_factory.mktemp("budgets")
    _run(root / "ea" / "rep-01", "ea", 1)
    _run(root / "ea" / "rep-02", "ea", 2)
    _run(root / "ea" / "rep-03", "ea", 3, generations=1)
    for rep in (1, 2):
        _run(root / "map-elites" / f"rep-{rep:02d}", "map-elites", rep, initial_population=60, evaluations=100)
    zero = {"crossover": 0, "morphological_mutation": 0, "controller_mutation": 0}
    _run(root / "nsga2" / "rep-01", "nsga2", 4, initial_population=40, batch_size=40, **zero)
    return root


def test_a_run_without_data_at_the_common_count_is_named_not_dropped(budgets: Path, tmp_path: Path) -> None:
    from modbot.analysis.report import build_report

    calls: list[tuple[int, int]] = []
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        rep = build_report([budgets], tmp_path / "report", progress=lambda done, total: calls.append((done, total)))
    assert [str(w.message) for w in caught] == []  # e.g. numpy's "All-NaN slice encountered"
    assert calls == [(k, 6) for k in range(7)]

    # The common count is where the shortest run ends (the EA run cut after its first batch,
    # or the stalled run); a run whose first generation ends later has no data there.
    first, end = {}, {}
    for p in sorted(budgets.rglob("run.sqlite")):
        with RunStore.open(p) as s:
            g = s.generation_arrays()
            name = f"{p.parent.parent.name}{p.parent.name[-2:]}"
            first[name], end[name] = int(g.evaluations[0]), min(int(g.evaluations[-1]), s.info().budget or 0)
    at = min(end.values())
    assert rep.at_evaluations == at <= 20
    absent = sorted(n for n, f in first.items() if f > at)
    assert "map-elites01" in absent and "map-elites02" in absent and "ea03" not in absent
    missing = sorted(f"{r.path.parent.parent.name}{r.path.parent.name[-2:]}" for rs in rep.missing.values() for r in rs)
    assert missing == absent
    text = f"no data at {at} evaluations"

    runs = list(csv.DictReader((tmp_path / "report" / "tables" / "runs.csv").open()))
    assert len(runs) == 6
    column = {Path(r["path"]).parent.parent.name + Path(r["path"]).parent.name[-2:]: r for r in runs}
    for name, row in column.items():
        assert row[f"data at {at} evaluations"] == (text if name in absent else "yes"), name
        assert int(row["simulated"]) == int(row["evaluations (done / budget)"].split(" / ")[0])
    assert column["nsga201"]["status"] == "stalled (no new robot)" and int(column["nsga201"]["reused"]) > 0

    summary = list(csv.DictReader((tmp_path / "report" / "tables" / "stats_summary.csv").open()))
    me = [r for r in summary if r["algorithm"] == "MAP-Elites"]
    assert len(me) == 3 and all(r["n"] == "0" and r["note"] == f"2 run(s): {text}" for r in me)
    assert {r["algorithm"] for r in summary} == {"EA", "NSGA-II", "MAP-Elites"}

    md, page = (tmp_path / "report" / "report.md").read_text(), (tmp_path / "report" / "report.html").read_text()
    for doc in (md, page):
        assert f"{len(absent)} run(s) have {text}" in doc and "MAP-Elites seed 1" in doc and "MAP-Elites seed 2" in doc
        assert "Children reused: EA" in doc
    assert "1 run(s) still in progress" in md  # the cut EA run; the stalled run has ended


def test_the_report_command_leaks_no_warning(budgets: Path, tmp_path: Path) -> None:
    r = run_cli("report", budgets, "--out", tmp_path / "report")
    assert r.returncode == 0, r.stderr
    # no library warning and no bar redraws: stderr is a log here, so only plain progress lines
    lines = r.stderr.splitlines()
    pattern = r"(reading runs: \d+/6 runs|rendering GIFs: \d+/\d+ frames) after \d+ s"
    assert all(re.fullmatch(pattern, line) for line in lines), r.stderr
    # reading runs: lines from 30 s on (a refused report stays one line); the GIFs: a first line at once,
    # so a log always shows progress
    assert lines and lines[0].startswith(("rendering GIFs: ", "reading runs: ")), r.stderr
    assert re.search(r"report of 6 runs \(0 skipped, \d with no data at \d+ evaluations\)", r.stdout), r.stdout


def test_show_prints_reuse_counts_and_why_a_run_stopped(budgets: Path) -> None:
    from helpers import run_main

    run = budgets / "nsga2" / "rep-01"
    with RunStore.open(run) as s:
        g = s.generation_arrays()
        reason = s.stop_reason
    r = run_main("show", run)
    assert r.returncode == 0, r.stderr
    simulated, reused = int(g.simulated.sum()), int(g.reused.sum())
    assert "status     stalled (no new robot)" in r.stdout and f"stopped    {reason}" in r.stdout
    assert f"children   {simulated + reused}: {simulated} simulated, {reused} reused" in r.stdout
    assert "last gen   40 children: 0 simulated, 40 reused" in r.stdout
    assert f"evaluations {simulated} / 40" in r.stdout
