"""The report of a tiny real experiment: every figure and table, and values from the stores."""

from __future__ import annotations

import csv
import re
from pathlib import Path

import numpy as np
import pytest

from modbot.analysis.metrics import evaluation_grid, step_values
from modbot.storage import RunStore

FIGURES = [
    "max_fitness",
    "max_fitness_final",
    "repertoire_heatmaps",
    "qd_score",
    "coverage",
    "modules_total",
    "modules_split",
]
TABLES = ["runs", "stats_summary", "stats_pairwise", "stats_fligner"]


def test_every_figure_and_table_is_written_and_referenced(report) -> None:
    out: Path = report.out_dir
    for name in FIGURES:
        png, svg = out / "figures" / f"{name}.png", out / "figures" / f"{name}.svg"
        assert png.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
        assert "<svg" in svg.read_text()[:2000]
    for name in TABLES:
        assert (out / "tables" / f"{name}.csv").stat().st_size > 0
        assert (out / "tables" / f"{name}.md").read_text().startswith("| ")
    md, page = (out / "report.md").read_text(), (out / "report.html").read_text()
    for name in FIGURES:
        assert f"figures/{name}.png" in md and f'id="{name}"' in page
    assert page.count('src="data:image/png;base64,') == len(FIGURES)
    assert not re.search(r'src="(?!data:)', page) and "<link" not in page  # self-contained
    for name in TABLES:
        assert f"tables/{name}.csv" in md and f'id="{name}"' in page
    assert md.count("*Figure ") == len(FIGURES) and md.count("*Table ") == len(TABLES)


def test_statistics_tables_compare_every_pair(report) -> None:
    rows = list(csv.DictReader((report.out_dir / "tables" / "stats_pairwise.csv").open()))
    assert len(rows) == 9  # 3 pairs x 3 metrics
    assert all(0 <= float(r["p (Holm)"]) <= 1 and float(r["p (Holm)"]) >= float(r["p"]) for r in rows)
    assert len(list(csv.DictReader((report.out_dir / "tables" / "stats_fligner.csv").open()))) <= 3
    runs = list(csv.DictReader((report.out_dir / "tables" / "runs.csv").open()))
    assert len(runs) == 6 and {r["status"] for r in runs} == {"finished"}
    # the budget counts simulations; the last generation may overshoot by less than a batch
    done = [r["evaluations (done / budget)"].split(" / ") for r in runs]
    assert all(b == "40" and 40 <= int(d) < 60 for d, b in done), done


def _independent_repertoires(experiment: Path, alg: str) -> list[dict[tuple[int, int], float]]:
    reps = []
    for p in sorted((experiment / alg).glob("rep-*")):
        with RunStore.open(p) as s:
            reps.append({k: e.fitness for k, e in s.elites().items()})
    return reps


def test_heatmap_values_match_the_stores(report, experiment: Path) -> None:
    assert [h.algorithm for h in report.heatmaps] == ["ea", "nsga2", "map-elites"]
    for h in report.heatmaps:
        reps = _independent_repertoires(experiment, h.algorithm)
        counts = np.zeros((20, 20), int)
        sums = np.zeros((20, 20))
        for rep in reps:
            for (m, j), f in rep.items():
                counts[m - 1, j] += 1
                sums[m - 1, j] += f
        np.testing.assert_array_equal(h.runs_filled, counts)
        filled = counts > 0
        np.testing.assert_allclose(h.mean_best[filled], sums[filled] / counts[filled])
        assert np.isnan(h.mean_best[~filled]).all()
        assert not (counts[~h.feasible]).any() and h.feasible.sum() == 210
        # representative: the run whose best is closest to the median best
        bests = [max(rep.values()) for rep in reps]
        med = np.median(bests)
        want = min(range(len(reps)), key=lambda i: (abs(bests[i] - med), i))
        got = h.representative_fitness
        exp_grid = np.full((20, 20), np.nan)
        for (m, j), f in reps[want].items():
            exp_grid[m - 1, j] = f
        np.testing.assert_array_equal(np.isnan(got), np.isnan(exp_grid))
        np.testing.assert_allclose(got[~np.isnan(got)], exp_grid[~np.isnan(exp_grid)])


def test_final_summary_is_the_best_of_each_store(report, experiment: Path) -> None:
    for s in report.statistics.summaries:
        if s.metric != "best_so_far":
            continue
        bests = [max(rep.values()) for rep in _independent_repertoires(experiment, s.algorithm)]
        assert s.median == pytest.approx(np.median(bests)) and s.n == 2
        assert s.q3 - s.q1 == pytest.approx(np.subtract(*np.percentile(bests, [75, 25])))


def test_step_resampling_on_a_common_axis(report) -> None:
    # Generation boundaries are counts of robots simulated (a batch of 20 may reuse some
    # results), so the grid is built from the run's own boundaries.
    run = report.runs[0]
    e0, e1 = float(run.evaluations[0]), float(run.evaluations[1])
    grid = np.array([0.0, e0 - 1, e0, e1 - 1, e1, run.axis_end + 1])
    got = step_values(run, run.best_so_far, grid)
    assert np.isnan(got[[0, 1, 5]]).all()
    assert got[2] == got[3] == run.best_so_far[0] and got[4] == run.best_so_far[1]
    every = np.unique(np.concatenate([r.evaluations for r in report.runs]))
    assert list(evaluation_grid(report.runs)) == every.tolist() and every[-1] == 40.0
