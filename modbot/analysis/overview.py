"""`modbot show`: one run in the terminal, its status, numbers and repertoire heatmap."""

from __future__ import annotations

import os
from dataclasses import dataclass
from pathlib import Path

from modbot.analysis.loading import display_name, load_run
from modbot.analysis.terminal import render_heatmap
from modbot.analysis.transfer import run_servo_text, run_simulator_text, run_start_text, run_world_text
from modbot.errors import one_line
from modbot.storage import RunStore
from modbot.storage.discovery import resolve_run


@dataclass(frozen=True)
class RunOverview:
    """A run as the terminal shows it: the folder, its summary lines and its heatmap text."""

    run_dir: Path
    lines: list[str]
    heatmap: str


def run_overview(run: str | os.PathLike[str] | None, *, colour: bool = False, truecolour: bool = False) -> RunOverview:
    """The overview of the run in ``run`` (None: the newest run under ./runs/), its heatmap
    in ANSI colours when ``colour`` (24-bit ones with ``truecolour``)."""
    run_dir = resolve_run(run)
    lines, heat = summary_lines(run_dir, colour=colour, truecolour=truecolour)
    return RunOverview(run_dir, lines, heat)


def summary_lines(run_dir: Path, *, colour: bool = False, truecolour: bool = False) -> tuple[list[str], str]:
    """The summary lines of a run and its heatmap text."""
    run = load_run(run_dir)
    rep = run.repertoire()
    best = run.best_so_far[-1]
    lines = [
        f"run        {run.path}",
        f"algorithm  {display_name(run.algorithm)} ({run.algorithm})",
        f"seed       {run.seed}",
        f"status     {run.status_text}",
        f"evaluations {run.evaluations_done} / {run.budget}",
        f"generations {run.last_gen + 1}",
        f"children   {run.children}: {int(run.simulated.sum())} simulated, {int(run.reused.sum())} reused "
        f"({100 * int(run.reused.sum()) / max(run.children, 1):.1f}% identical to a robot already evaluated)",
        f"last gen   {int(run.simulated[-1] + run.reused[-1])} children: {int(run.simulated[-1])} simulated, "
        f"{int(run.reused[-1])} reused",
        f"best fitness {'invalid (no valid robot yet)' if best != best else f'{best:.4f}'} m",
        f"coverage   {100 * run.coverage[-1]:.1f}% ({int(run.filled[-1])} of {run.n_cells} cells)",
        f"QD-score   {run.qd_score[-1]:.4f}",
        f"servo      {run_servo_text(run_dir)}",
        f"world      {run_world_text(run_dir)}",
        f"start      {run_start_text(run_dir)}",
        f"simulator  {run_simulator_text(run_dir)}",
    ]
    if run.stop_reason:  # text from the store: one line whatever it holds
        lines.insert(4, f"stopped    {one_line(run.stop_reason)}")
    with RunStore.open(run_dir) as store:
        recheck = store.recheck()
    if recheck is not None:
        after = next(i for i, x in enumerate(lines) if x.startswith("QD-score"))
        lines.insert(after + 1, f"rechecked  {recheck.summary()}")
    return lines, render_heatmap(rep, run.max_modules, colour=colour, truecolour=truecolour)
