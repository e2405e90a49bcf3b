"""`modbot show [RUN]`: one run's status, numbers and repertoire in the terminal."""

from __future__ import annotations

import argparse
import os
import sys
from pathlib import Path


def summary_lines(run_dir: Path) -> tuple[list[str], str]:
    from modbot.analysis.loading import display_name, load_run
    from modbot.analysis.terminal import render_heatmap, use_colour
    from modbot.analysis.transfer import run_servo_text, run_simulator_text, run_world_text
    from modbot.errors import one_line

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
        f"simulator  {run_simulator_text(run_dir)}",
    ]
    if run.stop_reason:  # text from the store: one line whatever it holds
        lines.insert(4, f"stopped    {one_line(run.stop_reason)}")
    return lines, render_heatmap(
        rep,
        run.max_modules,
        colour=use_colour(sys.stdout),
        truecolour=os.environ.get("COLORTERM", "") in ("truecolor", "24bit"),
    )


def _show(args: argparse.Namespace) -> int:
    from modbot.storage.discovery import resolve_run

    run = resolve_run(args.run)
    lines, heat = summary_lines(run)
    if args.run is None:  # say which run was picked, as `modbot gap` does
        lines[0] += "  (the newest run under ./runs/; another with: modbot show RUN)"
    print("\n".join(lines))
    print("\nrepertoire (best fitness per cell)")
    print(heat)
    return 0


def register(subparsers: argparse._SubParsersAction[argparse.ArgumentParser]) -> None:
    p = subparsers.add_parser(
        "show",
        help="summary and repertoire heatmap of one run",
        description="Print a run's status, evaluations, best fitness, coverage, "
        "QD-score and its repertoire as a coloured text heatmap.",
    )
    p.add_argument(
        "run",
        type=Path,
        nargs="?",
        default=None,
        metavar="RUN",
        help="a run folder (holding run.sqlite) or the file (default: the newest run under ./runs/)",
    )
    p.set_defaults(func=_show)
