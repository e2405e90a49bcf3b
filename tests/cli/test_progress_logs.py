"""Progress of evolve and experiment: bars on a terminal, readable throttled lines in a log."""

from __future__ import annotations

from pathlib import Path

import pytest

from helpers import FakeClock
from modbot.cli.evolve import _ProgressBar
from modbot.cli.log_lines import LogLines
from modbot.search.runner import Progress


def _generation(gen: int, evaluations: int) -> Progress:
    return Progress(gen, evaluations, 400, 0.25, 0.5, 3.0, simulated=60, reused=40)


def test_a_log_gets_one_plain_line_per_generation_at_most_every_30_s(capsys: pytest.CaptureFixture[str]) -> None:
    clock = FakeClock(tick=0.0)
    bar = _ProgressBar(400, 0, True, LogLines(True, terminal=False, clock=clock))
    for gen in range(7):
        bar(_generation(gen, 100 * (gen + 1)))
        clock.sleep(10.0)
    bar.close()
    lines = capsys.readouterr().err.splitlines()
    # generations at 0, 10, ..., 60 s: lines at 0, 30 and 60 s, nothing else (no bar redraws)
    assert lines == [
        "100/400 simulations after 0 s: gen 0 best 0.250 m cov 50.0% QD 3.00 reused 40%",
        "400/400 simulations after 30 s: gen 3 best 0.250 m cov 50.0% QD 3.00 reused 40%",
        "700/400 simulations after 60 s: gen 6 best 0.250 m cov 50.0% QD 3.00 reused 40%",
    ]


def test_a_terminal_gets_the_bar_and_no_log_lines(capsys: pytest.CaptureFixture[str]) -> None:
    bar = _ProgressBar(400, 0, True, LogLines(True, terminal=True, clock=FakeClock(tick=0.0)))
    bar(_generation(0, 450))  # the last generation overshoots the budget: the bar grows with it
    assert bar.bar.total == 450 and bar.bar.n == 450
    bar.close()
    err = capsys.readouterr().err
    assert "simulations after" not in err and "450/450" in err


def test_quiet_prints_nothing(capsys: pytest.CaptureFixture[str]) -> None:
    bar = _ProgressBar(400, 0, False, LogLines(False, terminal=False, clock=FakeClock(tick=0.0)))
    bar(_generation(0, 100))
    bar.close()
    assert capsys.readouterr().err == ""


def test_a_campaign_log_gets_a_plain_campaign_line_at_most_every_30_s(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    from modbot.cli.campaign import CampaignDisplay
    from modbot.config import resolve_config
    from modbot.search.campaign import Job
    from modbot.search.concurrent import JobEvaluated, JobStarted
    from modbot.search.runner import EvaluationProgress

    config = resolve_config("ea", {}, {"evaluations": 400})
    jobs = [Job(tmp_path / f"r{i}", config, i, f"ea rep {i}") for i in range(2)]
    clock = FakeClock(tick=0.0)
    display = CampaignDisplay(jobs, True, 2, LogLines(True, terminal=False, clock=clock))
    for i, job in enumerate(jobs):
        display(JobStarted(i, job, 0, None))
    for k in range(1, 8):  # every 10 s a chunk of 50 simulations of run 0
        clock.sleep(10.0)
        display(JobEvaluated(0, jobs[0], EvaluationProgress(0, 50 * k, 400, 50 * k, 400)))
    display.close()
    err = capsys.readouterr().err
    assert [line for line in err.splitlines() if line.startswith("campaign:")] == [
        "campaign: 0/800 simulations after 0 s, 1 running, 0/2 done",
        "campaign: 150/800 simulations after 30 s, 2 running, 0/2 done",
        "campaign: 300/800 simulations after 60 s, 2 running, 0/2 done",
    ]
    assert "ea rep 0: starting" in err and "ea rep 1: starting" in err and "%|" not in err
