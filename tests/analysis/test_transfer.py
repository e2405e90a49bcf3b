"""The transfer table (issue 12 item 5): trials pooled per robot (mean ± sd, measured /
simulated), the servo each run simulated, and the report's table and scatter plot when a
bench log exists (none without)."""

from __future__ import annotations

import statistics
from pathlib import Path

import pytest

from modbot.analysis.report import build_report
from modbot.analysis.transfer import cell_gaps, mean_ratio, servo_text
from modbot.storage import BenchLog, Measurement, RunStore


def m(cell: tuple[int, int], simulated: float | None, *distances: float) -> Measurement:
    return Measurement(cell, simulated, distances, 0.0, {})


def test_trials_pool_per_robot_and_the_ratio_is_measured_over_simulated() -> None:
    gaps = cell_gaps(
        [m((3, 2), 1.0, 0.4, 0.5), m((1, 1), 0.5, 0.2), m((3, 2), 1.0, 0.6), m((3, 2), 2.0, 1.0), m((2, 0), None, 0.1)]
    )
    assert [(g.cell, g.simulated, g.trials) for g in gaps] == [
        ((1, 1), 0.5, 1), ((2, 0), None, 1), ((3, 2), 1.0, 3), ((3, 2), 2.0, 1),
    ]  # fmt: skip
    one, unknown, pooled, better = gaps
    assert pooled.mean == pytest.approx(0.5) and pooled.sd == pytest.approx(statistics.stdev([0.4, 0.5, 0.6]))
    assert pooled.ratio == pytest.approx(0.5) and one.sd is None and one.ratio == pytest.approx(0.4)
    assert unknown.ratio is None and better.ratio == pytest.approx(0.5)  # a later elite of the cell: its own row
    assert mean_ratio(gaps) == pytest.approx((0.4 + 0.5 + 0.5) / 3)
    assert pooled.row()[1:] == ["3,2", 1.0, 3, f"0.5000 ± {pooled.sd:.4f}", 0.5, "tape"]
    assert servo_text(None) == "shipped servo (sim_models/modules.yaml)"
    assert servo_text({"source": "p.yaml", "fit": {"rms_before": 0.2, "rms_after": 0.01}}) == (
        "calibrated profile p.yaml (fit RMS 0.2000 -> 0.0100 rad)"
    )


def test_the_report_has_the_transfer_table_and_scatter_when_a_bench_log_exists(run_maker, tmp_path: Path) -> None:  # type: ignore[no-untyped-def]
    run = run_maker(tmp_path / "runs" / "map-elites" / "rep-01", "map-elites", seed=4)
    with RunStore.open(run) as store:
        elites = sorted(store.elites().items(), key=lambda kv: -kv[1].fitness)[:2]
    with BenchLog.open(run, create=True) as log:
        for (cell, elite), distances in zip(elites, ([0.3, 0.35], [0.1])):
            log.add(cell, elite.fitness, distances, {})
    report = build_report([tmp_path / "runs"], tmp_path / "report")
    (transfer,) = [t for t in report.tables if t.name == "transfer"]
    assert len(transfer.rows) == 2 and transfer.header[-2:] == ["measured / simulated", "source"]
    assert (tmp_path / "report" / "tables" / "transfer.csv").is_file()
    (figure,) = [f for f in report.figures if f.name == "transfer"]
    assert figure.title == "Reality gap" and list((tmp_path / "report").rglob("transfer.png"))
    page = (tmp_path / "report" / "report.md").read_text()
    assert "Servo model of every run: shipped servo (sim_models/modules.yaml)." in page
    assert "2 robot(s) were measured on the bench" in page and "Reality gap" in page


def test_a_report_without_bench_logs_has_no_transfer_section(report) -> None:  # type: ignore[no-untyped-def]
    assert not [t for t in report.tables if t.name == "transfer"]
    assert not [f for f in report.figures if f.name == "transfer"]
    assert "Servo model of every run: shipped servo" in (report.out_dir / "report.md").read_text()
