"""The report's animations: a short, small GIF of the best elite of each algorithm.

Passed to `build_report` by `modbot report`; a machine without off-screen OpenGL gets one
warning and a report without them.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from pathlib import Path

from modbot.analysis.loading import RunData, by_algorithm, display_name
from modbot.analysis.page import MediaEntry
from modbot.config.schema import resolve_config
from modbot.errors import ModbotError
from modbot.repertoire import Elite
from modbot.simulation.evaluate import EvalSettings
from modbot.storage import RunStore
from modbot.viewing.video import VideoSpec, make_video

#: Each GIF shows the first seconds of the robot's evaluation (the warm-up and a few
#: seconds of walking), small enough to embed in the HTML page.
GIF_SECONDS = 8.0
GIF_FPS = 10
GIF_SIZE = (320, 240)


def _best_elite(runs: Sequence[RunData]) -> tuple[Elite, RunData, EvalSettings] | None:
    best: tuple[Elite, RunData, EvalSettings] | None = None
    for run in runs:
        with RunStore.open(run.path) as store:
            elites = store.elites()
            if not elites:
                continue
            elite = max(elites.values(), key=lambda e: e.fitness)
            if best is None or elite.fitness > best[0].fitness:
                best = (elite, run, resolve_config(store.algorithm, store.config()).eval_settings)
    return best


def best_elite_gifs(runs: Sequence[RunData], fig_dir: Path, warn: Callable[[str], None]) -> list[MediaEntry]:
    """figures/gait_<algorithm>.gif per algorithm; [] and a warning when it cannot render."""
    entries: list[MediaEntry] = []
    for algorithm, group in by_algorithm(runs).items():
        try:
            found = _best_elite(group)
        except ModbotError as exc:
            warn(f"no gait animation for {algorithm}: {exc}")
            continue
        if found is None:
            continue
        elite, run, settings = found
        name = display_name(algorithm)
        seconds = min(settings.total, GIF_SECONDS)
        file = f"gait_{algorithm}.gif"
        where = f"{run.path.parent.parent.name}/{run.path.parent.name}"
        title = f"{name}: best elite, cell {elite.cell[0]},{elite.cell[1]}, fitness {elite.fitness:.3f} m"
        outcome = make_video(
            elite.genome,
            settings,
            VideoSpec(seconds=seconds, fps=GIF_FPS, width=GIF_SIZE[0], height=GIF_SIZE[1]),
            [fig_dir / file],
            title,
        )
        if not outcome.ok:
            warn(f"no gait animations in the report (no off-screen OpenGL: {outcome.reason})")
            return entries
        entries.append(
            MediaEntry(
                file,
                f"{name}: the best robot",
                f"{name}'s best elite over all its runs (cell {elite.cell[0]},{elite.cell[1]} of {where}, "
                f"fitness {elite.fitness:.4f} m): its first {seconds:g} s in simulation, the root's path "
                "grey in the warm-up and orange in the fitness window.",
            )
        )
    return entries
