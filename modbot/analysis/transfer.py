"""The reality gap in numbers: measured against simulated distance, and which servo a run used.

Per cell of a run's bench log (`modbot gap add`), the simulated fitness, the measured
distance over every trial (mean ± sample standard deviation) and their ratio (measured /
simulated; 1 is a perfect transfer). `modbot gap` prints it; `modbot report` adds the table
and a scatter plot when any run has a bench log, and says which servo each run simulated.
Plays of one cell whose simulated fitness differs (the run found a better elite in between)
are different robots and stay apart.
"""

from __future__ import annotations

import math
import statistics
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING, Any

from modbot.analysis.tables import Table
from modbot.errors import ModbotError, one_line
from modbot.storage import STORE_NAME, Measurement, RunStore, read_measurements

if TYPE_CHECKING:
    from matplotlib.figure import Figure


@dataclass(frozen=True)
class CellGap:
    """One robot's transfer: its cell, simulated fitness (m), trials, measured mean and sd
    (m; sd None for one trial) and measured / simulated."""

    run: str
    cell: tuple[int, int]
    simulated: float | None
    trials: int
    mean: float
    sd: float | None
    ratio: float | None
    source: str = "tape"  # how the trials were measured: camera, tape, or camera+tape

    def row(self) -> list[object]:
        sd = "" if self.sd is None else f" ± {self.sd:.4f}"
        return [
            self.run,
            f"{self.cell[0]},{self.cell[1]}",
            "-" if self.simulated is None else round(self.simulated, 4),
            self.trials,
            f"{self.mean:.4f}{sd}",
            "-" if self.ratio is None else round(self.ratio, 3),
            self.source,
        ]


HEADER = ["run", "cell", "simulated (m)", "trials", "measured (m, mean ± sd)", "measured / simulated", "source"]


def cell_gaps(measurements: Sequence[Measurement], run: str = "") -> list[CellGap]:
    """Trials pooled per (cell, simulated fitness), in cell order."""
    groups: dict[tuple[tuple[int, int], float | None], list[float]] = {}
    sources: dict[tuple[tuple[int, int], float | None], set[str]] = {}
    for m in measurements:
        groups.setdefault((m.cell, m.simulated), []).extend(m.distances)
        sources.setdefault((m.cell, m.simulated), set()).add(m.source)
    out = []
    for key, distances in sorted(groups.items(), key=lambda kv: (kv[0][0], kv[0][1] or 0.0)):
        cell, simulated = key
        mean = statistics.fmean(distances)
        sd = statistics.stdev(distances) if len(distances) > 1 else None
        ratio = mean / simulated if simulated else None
        out.append(CellGap(run, cell, simulated, len(distances), mean, sd, ratio, "+".join(sorted(sources[key]))))
    return out


def servo_text(profile: dict[str, Any] | None) -> str:
    """Which servo a run simulated, in a few words (from the profile its config keeps)."""
    if not profile:
        return "shipped servo (sim_models/modules.yaml)"
    fit = profile.get("fit") or {}
    before, after = fit.get("rms_before"), fit.get("rms_after")
    numbers = isinstance(before, (int, float)) and isinstance(after, (int, float))
    rms = f" (fit RMS {before:.4f} -> {after:.4f} rad)" if numbers else ""
    source = one_line(str(profile.get("source") or "inline"), 200)  # text from a store: one short line
    return f"calibrated profile {source}{rms}"


def run_servo_text(run_dir: Path) -> str:
    """servo_text of a run folder ('unreadable' when its store cannot say)."""
    try:
        with RunStore.open(run_dir, check=False) as store:
            return servo_text(store.servo_profile())
    except ModbotError:
        return "unreadable"


def run_simulator_text(run_dir: Path) -> str:
    """The MuJoCo a run was started with ('not recorded' for a run from before it was kept)."""
    try:
        with RunStore.open(run_dir, check=False) as store:
            stored = store.meta().get("mujoco_version")
    except ModbotError:
        return "unreadable"
    return "MuJoCo version not recorded" if stored is None else f"MuJoCo {one_line(stored, 40)}"


def run_world_text(run_dir: Path) -> str:
    """Which world a run simulated, in a few words ('unreadable' when its store cannot say)."""
    try:
        with RunStore.open(run_dir, check=False) as store:
            world, worlds = store.world(), store.worlds()
            evaluation = store.config().get("evaluation", {})
            robust, redraw = evaluation.get("robust"), evaluation.get("redraw") is True
            latin = evaluation.get("sampling") == "latin"
    except ModbotError:
        return "unreadable"
    if worlds is not None:
        name = one_line(str(worlds.get("source") or "inline"), 200)
        drawn = (", drawn afresh every generation" if redraw else "") + (", as a Latin hypercube" if latin else "")
        return f"world distribution {name} ({robust} worlds a robot{drawn}; docs/transfer.md)"
    if world is None:
        return "shipped physics (sim_models/)"
    changed = ", ".join(k for k in world if k not in ("format", "source")) or "nothing"
    return f"world {one_line(str(world.get('source') or 'inline'), 200)} (changes: {changed})"


def run_start_text(run_dir: Path) -> str:
    """How a run started each robot, in a few words (simulation/bench_start.py; 'unreadable'
    when its store cannot say)."""
    try:
        with RunStore.open(run_dir, check=False) as store:
            start = store.config().get("evaluation", {}).get("start")
    except ModbotError:
        return "unreadable"
    if not isinstance(start, dict):
        return "the paper's: the robot as built, dropped into its gait"
    slump, speed = start.get("slump_s"), start.get("ramp_speed")
    return f"the bench's: {slump} s slumped on limp servos, ramped to the start pose at {speed} rad/s, then the gait"


def transfer_table(run_dirs: Sequence[Path]) -> Table | None:
    """The bench logs of these runs as one table (None when no run has one)."""
    rows: list[list[object]] = []
    for d in run_dirs:
        rows += [g.row() for g in cell_gaps(read_measurements(d), str(d))]
    if not rows:
        return None
    return Table(
        "transfer",
        "Real plays from the runs' bench logs (modbot gap add): simulated fitness against the distance measured "
        "on the bench, pooled over trials.",
        HEADER,
        rows,
    )


def transfer_figure(gaps: Sequence[CellGap]) -> Figure:
    """Measured against simulated distance, one point per robot (sd as error bars), y = x."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(figsize=(5.5, 5), constrained_layout=True)
    points = [g for g in gaps if g.simulated is not None]
    xs = [g.simulated or 0.0 for g in points]
    ys = [g.mean for g in points]
    errs = [g.sd or 0.0 for g in points]
    ax.errorbar(xs, ys, yerr=errs, fmt="o", color="#0072B2", ecolor="#56B4E9", capsize=3)
    for g in points:
        ax.annotate(f"{g.cell[0]},{g.cell[1]}", (g.simulated or 0.0, g.mean), textcoords="offset points", xytext=(4, 4))
    top = max([*xs, *[y + e for y, e in zip(ys, errs)], 0.01]) * 1.1
    ax.plot([0, top], [0, top], color="#999999", linestyle="--", label="measured = simulated")
    ax.set_xlim(0, top)
    ax.set_ylim(0, top)
    ax.set_xlabel("simulated fitness (m)")
    ax.set_ylabel("measured distance (m)")
    ax.set_title("Reality gap")
    ax.legend(loc="upper left")
    return fig


def all_gaps(run_dirs: Sequence[Path]) -> list[CellGap]:
    return [g for d in run_dirs for g in cell_gaps(read_measurements(d), str(d))]


def mean_ratio(gaps: Sequence[CellGap]) -> float | None:
    """The mean measured / simulated ratio over the robots that have one."""
    ratios = [g.ratio for g in gaps if g.ratio is not None and math.isfinite(g.ratio)]
    return statistics.fmean(ratios) if ratios else None


def run_folder(path: Path) -> Path:
    """The run folder of a run's path as the report holds it (its store file or the folder)."""
    return path.parent if path.name == STORE_NAME and path.is_file() else path


def report_section(runs: Sequence[Path]) -> tuple[list[str], Table | None, list[CellGap]]:
    """What `modbot report` adds: a line on the servo the runs simulated, and the transfer
    table and its points when any run has a bench log (runs: folders or store files)."""
    run_dirs = [run_folder(p) for p in runs]
    servos: dict[str, list[str]] = {}
    for d in run_dirs:
        servos.setdefault(run_servo_text(d), []).append(str(d))
    if len(servos) == 1:
        lines = [f"Servo model of every run: {next(iter(servos))}."]
    else:
        lines = ["Servo models: " + "; ".join(f"{text}: {', '.join(dirs)}" for text, dirs in servos.items()) + "."]
    gaps = all_gaps(run_dirs)
    if gaps:
        ratio = mean_ratio(gaps)
        lines.append(
            f"{len(gaps)} robot(s) were measured on the bench (see the transfer table)"
            + (f"; measured / simulated distance is {ratio:.2f} on average." if ratio is not None else ".")
        )
    return lines, transfer_table(run_dirs), gaps
