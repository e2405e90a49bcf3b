"""Evolve what the bench can play: issue 31's figures, measured on bench twins the searches never saw.

Test worlds: W twin worlds drawn at random (their own seed, a Latin hypercube) from ranges wider than the search's
distribution on every side (TEST_RANGES against sim_models/worlds/bench-spread.yaml): floor
friction, every mass and one module of each robot x1.3, servo stall torque and no-load speed,
dead time, backlash, dead band and the supply; none is a world a search drew (checked). For each
seed, two short MAP-Elites searches on the shipped bench's control path (its rate, dead time,
speed and torque limits), at the same number of simulations: **nominal** (the shipped physics)
and **robust** (`--worlds sim_models/worlds/bench-spread.yaml --robust K`: every robot in the
same K worlds drawn from the run's seed, its fitness the mean of the worse half of their
distances). The 10 best elites of each are played on the twin of each test world through
`modbot play`'s own session (benchmarks/closed_loop.py's in-process twin on a virtual clock,
the shipped hardware config, its thermal protection included); "twin" is the root's distance
over 2-22 s of the gait (the twin's truth), "fitness" the number the run reports for the elite:
its search fitness, or, for a robust run with `--recheck M` (evaluation.recheck), the fitness its
recheck found in M worlds its search never saw, its 10 best then the recheck's first 10.

Figures (issue 31, "How good it must be"):
  1 the robust run's best keeps >= 80 % (median over worlds) in every seed, on every world in >= 2 of 3
  2 >= 8 of each robust run's 10 best keep >= 70 % (median over worlds)
  3 the robust run's best walks at least as far as the nominal run's best (median over worlds)
  4 `cells --risk` on the 10 best of each nominal run: Spearman >= 0.6 with the twin's ratio;
    its 3 safest of each run keep >= 80 %
  5 every play of those 30 elites runs to its end unless the twin shows a servo at its limit
  6 `calibrate --robot` from 5 plays: each fitted key's true value inside its interval on >= 4
    of 5 worlds; the held-out error on the bench's control path falls >= 2x
  7 the cost: simulations per second and wall time of the robust search and the nominal one

    python benchmarks/transfer.py [--quick] [--worlds 5] [--seeds 3] [--evaluations 1200] [--robust 2]
        [--elites 10] [--workers 2] [--figures 1,2,3,4,5,6,7] [--keep DIR] [--reuse] [--first-seed N]
        [--statistic S] [--redraw] [--sampling latin|independent] [--score-stopped distance|zero]
        [--recheck M] [--no-prune]
        [--test-seed N] [--overload-s S]

`--test-seed N` draws other test worlds (default TEST_SEED, the worlds of docs/transfer.md's tables):
a method that holds only on those five is not a result. `--overload-s S` plays the twins with
servos whose overload alarm waits S s instead of the emulator's 1 s (the searches are the
runs' own): how much figure 5 hangs on that number, which no datasheet gives.
"""

from __future__ import annotations

import argparse
import dataclasses
import json
import math
import statistics
import sys
import tempfile
import time
import zlib
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
import yaml
from closed_loop import (
    GoalLog,
    TruthTrack,
    bench_config,
    bench_path,
    best_cells,
    in_processes,
    load_line,
    run_settings,
    search,
    twin_bench,
)

from modbot.config.world_keys import SAMPLINGS
from modbot.deploy.plays import BenchPlay
from modbot.deploy.session import play_on_hardware
from modbot.errors import HardwareError
from modbot.hardware.emulator import FakeSerialFactory
from modbot.robot.file import RobotFile
from modbot.robot.source import robot_from_cell
from modbot.simulation.protection import SCORES_STOPPED
from modbot.simulation.world import parse_world
from modbot.simulation.world_distribution import load_world_distribution

ROOT = Path(__file__).resolve().parents[1]
HARDWARE = ROOT / "hardware_configs" / "emerge_ax18a_u2d2.yaml"
SEARCH_WORLDS = ROOT / "sim_models" / "worlds" / "bench-spread.yaml"
SECONDS = 22.0
#: The test worlds' ranges, each wider than the search distribution's on both sides (issue 31).
TEST_RANGES: dict[str, tuple[float, float]] = {
    "friction": (0.5, 1.6),
    "mass": (0.85, 1.3),
    "stall_torque": (0.65, 1.05),
    "no_load_speed": (0.7, 1.05),
    "delay": (0.010, 0.045),
    "backlash": (0.0, 0.04),
    "deadband": (0.0, 0.01),
    "voltage": (11.0, 12.3),
    "resistance": (0.1, 0.5),
}
#: One module of each robot on each test world is this much heavier (a battery, a sensor).
HEAVY_MODULE = 1.3
TEST_SEED = 31_031


def test_world_values(n: int, seed: int = TEST_SEED) -> list[dict[str, float]]:
    """The n test worlds' values, drawn at random in TEST_RANGES with their own seed, as a Latin
    hypercube: each range cut into n equal strata, one uniform draw in each, the strata shuffled
    independently per key (so that a few worlds still span every range from low to high)."""
    rng = np.random.default_rng(seed)
    columns = {}
    for k, (lo, hi) in TEST_RANGES.items():
        strata = (rng.permutation(n) + rng.uniform(size=n)) / n
        columns[k] = lo + (hi - lo) * strata
    return [{k: round(float(columns[k][i]), 5) for k in TEST_RANGES} for i in range(n)]


def world_document(v: dict[str, float], heavy: str | None = None) -> dict[str, Any]:
    """A test world as a world file (docs/twin.md); `heavy`: the module path x HEAVY_MODULE."""
    mass: dict[str, Any] = {"scale": v["mass"]}
    if heavy is not None:
        mass["modules"] = {heavy or "root": {"scale": HEAVY_MODULE}}
    return {
        "format": "modbot-twin-world",
        "floor": {"friction_scale": v["friction"]},
        "mass": mass,
        "servo": {
            "scale": {"stall_torque": v["stall_torque"], "no_load_speed": v["no_load_speed"]},
            "actuator": {"delay": v["delay"]},
            "backlash": v["backlash"],
            "deadband": v["deadband"],
        },
        "supply": {"voltage": v["voltage"], "resistance": v["resistance"]},
    }


def heavy_module(robot: RobotFile, world_index: int) -> str:
    """The module of `robot` that is heavier on test world `world_index` (drawn from both)."""
    paths = [m.path for m in robot.phenotype().modules]
    key = zlib.crc32(f"{world_index}:{robot.genome.size()}:{','.join(paths)}".encode())
    return paths[int(np.random.default_rng(key).integers(len(paths)))]


# --- plays ------------------------------------------------------------------------------------
@dataclass(frozen=True)
class PlayJob:
    run: Path
    cell: tuple[int, int]
    fitness: float
    values: dict[str, float]
    world_index: int
    folder: Path
    overload_s: float | None = None  # the twin servos' overload alarm time (None: the emulator's)


def reported(run: Path, n: int) -> list[tuple[tuple[int, int], float]]:
    """The run's n best and their fitness as the run reports them: a run that rechecked its best
    in the recheck's order with the recheck's fitness, any other by its search fitness."""
    from modbot.storage import RunStore, open_archive

    with RunStore.open(run) as store:
        recheck = store.recheck()
    if recheck is not None:
        return [(e.cell, e.rechecked or 0.0) for e in recheck.elites[:n]]
    archive = open_archive(run)
    return [(c, archive.entries[c].fitness) for c in archive.filled()[:n]]


def reported_cells(run: Path, n: int) -> list[tuple[int, int]]:
    return [c for c, _ in reported(run, n)]


@dataclass(frozen=True)
class Played:
    """One play on one test world: the distance its truth measured, the run's fitness, how it
    ended (None: to its end; else the stop's line) and the hottest servo the twin showed."""

    run: str
    cell: tuple[int, int]
    world: int
    fitness: float
    distance: float
    stopped: str | None
    hottest_c: float
    recording: Path
    wall_seconds: float
    goals_outside: tuple[str, ...]

    @property
    def ratio(self) -> float:
        return self.distance / self.fitness if self.fitness > 0 else math.nan

    @property
    def name(self) -> str:
        return f"{self.cell[0]},{self.cell[1]}"


def walked_in_window(distance: float, stopped: str | None) -> float:
    """The truth's distance over the window; a play the bench stopped before the window began
    walked 0 m in it (its truth has no window: NaN)."""
    return 0.0 if stopped is not None and math.isnan(distance) else distance


def play_job(job: PlayJob) -> Played:
    """Play the cell's elite on the twin of test world `job.world_index` (closed_loop's bench)."""
    choice = robot_from_cell(job.cell, job.run)
    robot = choice.robot
    world = parse_world(world_document(job.values, heavy_module(robot, job.world_index)), f"test-{job.world_index}")
    config = bench_config(robot)
    bench, clock = twin_bench(robot, world, config)
    if job.overload_s is not None:  # what the plays would be if the servos' firmware waited that long
        for servo in bench.servos():
            servo.dynamics = dataclasses.replace(servo.dynamics, overload_s=job.overload_s)
    spy = GoalLog(bench)
    truth = TruthTrack(bench.twin)
    hottest = [float(bench.twin.temperature.max())]
    original = bench.twin._thermal

    def watch(dt: float) -> None:
        original(dt)
        hottest[0] = max(hottest[0], float(bench.twin.temperature.max()))

    bench.twin._thermal = watch  # type: ignore[method-assign]
    recording = job.folder / f"{job.run.name}-{job.cell[0]}-{job.cell[1]}-w{job.world_index}.rrd"
    t0 = time.perf_counter()
    stopped: str | None = None
    try:
        play = BenchPlay(robot=robot, port="twin", config=config, duration=SECONDS, recording=recording)
        play_on_hardware(play, serial_factory=FakeSerialFactory(bench.bus, clock=clock), clock=clock, camera=truth)
    except HardwareError as exc:  # a limit, a fault: the play stopped (torque released)
        stopped = str(exc)
    wall = time.perf_counter() - t0
    outside = tuple(spy.outside(config, robot))
    fitness = job.fitness
    return Played(
        job.run.name,
        job.cell,
        job.world_index,
        fitness,
        walked_in_window(truth.distance(), stopped),
        stopped,
        hottest[0],
        recording,
        wall,
        outside,
    )


def play_all(
    runs: Sequence[Path],
    n: int,
    worlds: list[dict[str, float]],
    folder: Path,
    workers: int,
    reuse: bool,
    test_seed: int = TEST_SEED,
    overload_s: float | None = None,
) -> list[Played]:
    """Every run's n best on every test world (kept in plays.json, plays-testN.json for the
    worlds of another test seed, and -overloadS before .json for twin servos whose overload
    alarm waits S s; with --reuse a play already there, of the same run, cell, world and
    reported fitness, is read back instead of played)."""
    tag = "" if test_seed == TEST_SEED else f"-test{test_seed}"
    tag += "" if overload_s is None else f"-overload{overload_s:g}"
    cache = folder / f"plays{tag}.json"
    kept: dict[tuple[str, tuple[int, int], int, float], Played] = {}
    if reuse and cache.exists():
        for d in json.loads(cache.read_text()):
            p = Played(
                **{
                    **d,
                    "distance": walked_in_window(d["distance"], d["stopped"]),
                    "cell": tuple(d["cell"]),
                    "recording": Path(d["recording"]),
                    "goals_outside": tuple(d["goals_outside"]),
                }
            )
            kept[(p.run, p.cell, p.world, p.fitness)] = p
    recordings = folder / tag.removeprefix("-") if tag else folder  # other worlds or servos: other files
    recordings.mkdir(exist_ok=True)
    jobs = [
        PlayJob(r, c, f, v, w, recordings, overload_s)
        for r in runs
        for c, f in reported(r, n)
        for w, v in enumerate(worlds)
    ]
    todo = [j for j in jobs if (j.run.name, j.cell, j.world_index, j.fitness) not in kept]
    if kept:
        print(f"reusing {len(jobs) - len(todo)} plays of {cache}")
    for p in in_processes(play_job, todo, workers):
        kept[(p.run, p.cell, p.world, p.fitness)] = p
    plays = [kept[(j.run.name, j.cell, j.world_index, j.fitness)] for j in jobs]
    cache.write_text(json.dumps([{**dataclasses.asdict(p), "recording": str(p.recording)} for p in plays]))
    return plays


def per_elite(plays: Sequence[Played]) -> dict[tuple[str, tuple[int, int]], list[Played]]:
    out: dict[tuple[str, tuple[int, int]], list[Played]] = {}
    for p in plays:
        out.setdefault((p.run, p.cell), []).append(p)
    return out


def median(values: Sequence[float]) -> float:
    return float(statistics.median(values)) if values else math.nan


# --- the figures ------------------------------------------------------------------------------
@dataclass
class Figure:
    number: int
    claim: str
    result: str
    met: bool | None


def elite_rows(title: str, plays: Sequence[Played], order: Sequence[tuple[str, tuple[int, int]]]) -> None:
    by = per_elite(plays)
    print(f"\n{title}")
    worlds = sorted({p.world for p in plays})
    head = " ".join(f"{'w' + str(w):>6}" for w in worlds)
    print(f"  {'run':>14} {'cell':>6} {'fitness':>8} {head}  median twin/fitness  median twin m")
    for key in order:
        ps = sorted(by[key], key=lambda p: p.world)
        ratios = " ".join(f"{p.ratio:6.2f}" for p in ps)
        stops = " (stopped)" if any(p.stopped for p in ps) else ""
        print(
            f"  {key[0]:>14} {ps[0].name:>6} {ps[0].fitness:8.4f} {ratios}  {median([p.ratio for p in ps]):19.3f}"
            f"  {median([p.distance for p in ps]):13.4f}{stops}"
        )


def ranked(run: Path, plays: Sequence[Played], n: int) -> list[tuple[str, tuple[int, int]]]:
    return [(run.name, c) for c in reported_cells(run, n)]


def figure_robust(robust: list[Path], nominal: list[Path], plays: list[Played], n: int) -> list[Figure]:
    """Figures 1, 2, 3 from the plays of every seed's two runs."""
    by = per_elite(plays)
    best_median, best_all, kept, farther, lines = [], [], [], [], []
    for r, s in zip(robust, nominal, strict=True):
        rb, sb = reported_cells(r, 1)[0], reported_cells(s, 1)[0]
        ratios = [p.ratio for p in by[(r.name, rb)]]
        best_median.append(median(ratios) >= 0.8)
        best_all.append(min(ratios) >= 0.8)
        tens = [median([p.ratio for p in by[(r.name, c)]]) for c in reported_cells(r, n)]
        kept.append(sum(1 for t in tens if t >= 0.7))
        walks_r = median([p.distance for p in by[(r.name, rb)]])
        walks_s = median([p.distance for p in by[(s.name, sb)]])
        farther.append(walks_r >= walks_s)
        lines.append(
            f"{r.name}: best {rb[0]},{rb[1]} keeps median x{median(ratios):.2f} (worst world x{min(ratios):.2f}), "
            f"{kept[-1]} of {len(tens)} best keep >= 0.7, walks {walks_r:.3f} m vs the nominal best's {walks_s:.3f} m"
        )
    print("\n" + "\n".join(lines))
    two_of_three = sum(best_all) >= min(2, len(best_all))
    return [
        Figure(1, "robust best keeps >= 80 %", "; ".join(lines), all(best_median) and two_of_three),
        Figure(2, ">= 8 of 10 keep >= 70 %", f"kept per seed: {kept}", all(k >= min(8, n - 2) for k in kept)),
        Figure(
            3,
            "robust best walks as far",
            f"robust best farther in {sum(farther)} of {len(farther)} seeds",
            all(farther),
        ),
    ]


def recheck_check(robust: list[Path], plays: list[Played], n: int) -> None:
    """How close the number a robust run reports for each of its n best is to the twin: the
    recheck's fitness against the search's for the same elites (runs with a recheck only)."""
    from modbot.storage import open_archive

    by = per_elite(plays)
    errors: dict[str, list[float]] = {"rechecked": [], "search": []}
    for run in robust:
        archive = open_archive(run)
        for cell, rechecked in reported(run, n):
            twin = median([p.distance for p in by[(run.name, cell)]])
            for name, value in (("rechecked", rechecked), ("search", archive.elite(cell).fitness)):
                errors[name].append(abs(math.log(twin / value)) if value > 0 and twin > 0 else math.inf)
    print("\nthe robust runs' reported best against the twin (median |log twin/fitness|), the same elites:")
    for name, e in errors.items():
        close = sum(1 for v in e if v < math.log(1.25))
        print(f"  {name:>10}: {median(e):.3f} (the twin within x1.25 of it for {close} of {len(e)})")


def figure_risk(nominal: list[Path], plays: list[Played], n: int, workers: int) -> tuple[Figure, Figure]:
    """4: `cells --risk` on the 10 best of each nominal run against the twin; 5: the plays' ends."""
    from scipy.stats import spearmanr

    from modbot.hardware.config import load_hardware_config
    from modbot.search.evaluators import make_evaluator
    from modbot.storage import open_archive
    from modbot.transfer.risk import assess

    by = per_elite(plays)
    predicted, twin, safest, lines = [], [], [], []
    t0 = time.perf_counter()
    with make_evaluator(workers) as evaluator:
        for run in nominal:
            archive = open_archive(run)
            elites = [archive.elite(c) for c in best_cells(run, n)]
            risks = assess(elites, run_settings(run), load_hardware_config(HARDWARE), evaluator)
            for rank, r in enumerate(risks):
                ratio = median([p.ratio for p in by[(run.name, r.cell)]])
                predicted.append(r.predicted)
                twin.append(ratio)
                low, high = r.interval
                lines.append(f"  {run.name} #{rank + 1} {r.cell[0]},{r.cell[1]}: predicted x{r.predicted:.2f} "
                             f"({low:.2f}..{high:.2f}), twin x{ratio:.2f}")  # fmt: skip
                if rank < 3:
                    safest.append(ratio)
    print(f"\n[4] the risk check ({time.perf_counter() - t0:.0f} s):\n" + "\n".join(lines))
    rho = float(spearmanr(predicted, twin).statistic) if len(predicted) > 2 else math.nan
    result = f"Spearman {rho:.2f} over {len(twin)} elites; the 3 safest of each run keep " + ", ".join(
        f"x{s:.2f}" for s in safest
    )
    fig4 = Figure(4, "risk check predicts", result, rho >= 0.6 and all(s >= 0.8 for s in safest))
    mine = [p for p in plays if p.run in {r.name for r in nominal}]
    stopped = [p for p in mine if p.stopped]
    hot = [p for p in stopped if p.hottest_c >= 75.0]
    for p in stopped:
        print(f"  stopped: {p.run} {p.name} world {p.world}: {p.stopped[:200]}")
    result5 = (
        f"{len(mine) - len(stopped)} of {len(mine)} plays ran to their end; {len(stopped)} stopped, {len(hot)} of them "
        f"with a servo at its Temperature Limit; hottest servo {max(p.hottest_c for p in mine):.1f} °C"
    )
    return fig4, Figure(5, "plays run to their end", result5, len(stopped) == len(hot))


def statistic_check(robust: list[Path], plays: list[Played], n: int, workers: int) -> None:
    """Which statistic of a robot's K search worlds says best what the twin measures: each
    robust run's n best in each of their run's K worlds, every statistic of the K distances
    against the median twin distance (the run reports the lower half's mean)."""
    from modbot.search.evaluators import make_evaluator
    from modbot.simulation.robust import STATISTICS, combine
    from modbot.storage import open_archive

    by = per_elite(plays)
    errors: dict[str, list[float]] = {name: [] for name in STATISTICS}
    with make_evaluator(workers) as evaluator:
        for run in robust:
            (evaluation, _), archive = run_evaluation(run), open_archive(run)
            by_draw: dict[int, list[tuple[int, int]]] = {}  # the elites scored in the same K worlds
            for c in reported_cells(run, n):
                by_draw.setdefault(archive.elite(c).generation if evaluation.redraw else 0, []).append(c)
            for gen, cells in sorted(by_draw.items()):
                settings = evaluation.settings(gen)
                genomes = [archive.elite(c).genome for c in cells]
                one = dataclasses.replace(settings, worlds=())
                per_world = [evaluator.evaluate(genomes, dataclasses.replace(one, world=w)) for w in settings.worlds]
                for i, c in enumerate(cells):
                    distances = [r[i].fitness or 0.0 for r in per_world]
                    twin = median([p.distance for p in by[(run.name, c)]])
                    for name in STATISTICS:
                        value = combine(distances, name)
                        errors[name].append(abs(math.log(twin / value)) if value > 0 and twin > 0 else math.inf)
    print("\nthe K search worlds' statistics of the robust runs' best against the twin (median |log twin/statistic|):")
    for name, e in errors.items():
        close = sum(1 for v in e if v < math.log(1.25))
        print(f"  {name:>10}: {median(e):.3f} (the twin within x1.25 of it for {close} of {len(e)})")


def figure_cost(costs: dict[str, list[tuple[float, int]]]) -> Figure:
    """7: wall time and simulations per second of each kind of search (summed over seeds)."""
    parts = []
    for kind, rows in costs.items():
        if not rows:
            parts.append(f"{kind}: reused (not measured)")
            continue
        wall = sum(w for w, _ in rows)
        sims = sum(s for _, s in rows)
        each = ", ".join(f"{w:.0f} s" for w, _ in rows)
        parts.append(f"{kind}: {sims} simulations in {wall:.0f} s ({each}), {sims / wall:.2f} simulations/s")
    return Figure(7, "the cost", "; ".join(parts), None)


def simulations(run: Path) -> int:
    from modbot.storage import RunStore

    with RunStore.open(run) as store:
        recheck = store.recheck()
        return int(store.generations()[-1]["evaluations"]) + (0 if recheck is None else recheck.simulations)


def searches(args: argparse.Namespace, folder: Path) -> tuple[list[Path], list[Path], dict[str, list[Any]], list[str]]:
    """The nominal and robust search of every seed (bench path both); their cost and commands."""
    nominal, robust, commands = [], [], []
    costs: dict[str, list[Any]] = {"nominal": [], "robust": []}
    for seed in range(args.first_seed, args.first_seed + args.seeds):
        for kind, out, extra in (
            ("nominal", folder / f"nominal-seed{seed}", ()),
            ("robust", folder / f"robust-seed{seed}", ("--worlds", str(SEARCH_WORLDS), "--robust", str(args.robust))),
        ):
            (robust if kind == "robust" else nominal).append(out)
            if args.reuse and (out / "run.sqlite").exists():
                print(f"reusing {out}")
                continue
            t0 = time.perf_counter()
            scored = {"statistic": args.statistic} if kind == "robust" and args.statistic else {}
            if kind == "robust" and args.redraw:
                scored["redraw"] = True
            if kind == "robust" and args.sampling:
                scored["sampling"] = args.sampling
            if kind == "robust" and args.score_stopped:
                scored["score_stopped"] = args.score_stopped
            if kind == "robust" and args.recheck:
                scored["recheck"] = args.recheck
            if kind == "robust" and args.no_prune:
                scored["prune"] = False
            commands.append(search(out, args.evaluations, seed, args.workers, {**bench_path(), **scored}, *extra))
            costs[kind].append((time.perf_counter() - t0, simulations(out)))
    return nominal, robust, costs, commands


def run_evaluation(run: Path) -> tuple[Any, int]:
    """The stored run's evaluation config (its `settings(generation)` are a generation's) and
    how many generations it ran."""
    from modbot.config.schema import resolve_config
    from modbot.storage import RunStore

    with RunStore.open(run) as store:
        config = resolve_config(store.algorithm, store.config(), source=str(store.path))
        return config.evaluation, len(store.generations())


def never_sampled(robust: list[Path], worlds: list[dict[str, float]]) -> int:
    """How many test worlds a robust search drew, in any generation (0: none, as it must be)."""
    drawn = set()
    for run in robust:
        evaluation, generations = run_evaluation(run)
        for gen in range(generations if evaluation.redraw else 1):
            for w in evaluation.settings(gen).worlds:
                drawn.add(yaml.safe_dump(w.content(), sort_keys=True))
    mine = {yaml.safe_dump(parse_world(world_document(v), "t").content(), sort_keys=True) for v in worlds}
    return len(drawn & mine)


def print_table(figures: Sequence[Figure]) -> None:
    print("\n| figure | measured | met |")
    print("| --- | --- | --- |")
    for f in sorted(figures, key=lambda f: f.number):
        met = "-" if f.met is None else ("yes" if f.met else "**missed**")
        print(f"| {f.number} {f.claim} | {f.result} | {met} |")


def arguments() -> argparse.Namespace:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--quick", action="store_true", help="2 worlds, 1 seed, 300 simulations, 5 elites")
    ap.add_argument("--worlds", type=int, default=5, help="test worlds (default 5)")
    ap.add_argument("--seeds", type=int, default=3, help="search seeds 1..N (default 3)")
    ap.add_argument("--first-seed", type=int, default=1, help="the first seed (default 1): other seeds, other runs")
    ap.add_argument("--evaluations", type=int, default=1200, help="simulations of every search (default 1200)")
    ap.add_argument("--robust", type=int, default=2, help="worlds a robot of the robust search (default 2)")
    ap.add_argument("--elites", type=int, default=10, help="elites played of each run (default 10)")
    ap.add_argument("--statistic", default=None, help="the robust search's statistic of its K (default: the config's)")
    ap.add_argument(
        "--redraw",
        action="store_true",
        help="the robust search draws its K worlds afresh every generation (redraw: true), not once for the run",
    )
    ap.add_argument(
        "--sampling",
        choices=SAMPLINGS,
        default=None,
        help="how the robust search draws its K worlds (evaluation.sampling; default: the config's, independent)",
    )
    ap.add_argument(
        "--score-stopped",
        choices=SCORES_STOPPED,
        default=None,
        help="what a gait the protection stops scores in the robust search (default: the config's)",
    )
    ap.add_argument(
        "--recheck",
        type=int,
        default=None,
        metavar="M",
        help="the robust search rechecks its 20 best in M unseen worlds out of its budget (evaluation.recheck)",
    )
    ap.add_argument(
        "--no-prune",
        action="store_true",
        help="the robust search simulates every robot in all its K worlds (evaluation.prune: false; the "
        "releases before pruning)",
    )
    ap.add_argument(
        "--test-seed", type=int, default=TEST_SEED, help=f"the test worlds' seed (default {TEST_SEED}): other worlds"
    )
    ap.add_argument(
        "--overload-s",
        type=float,
        default=None,
        metavar="S",
        help="the twin servos' overload alarm waits S s in the plays (default: the emulator's 1 s; the searches "
        "keep their own): how much figure 5 hangs on that number",
    )
    ap.add_argument("--workers", type=int, default=2, help="processes (default 2)")
    ap.add_argument("--figures", default="1,2,3,4,5,6,7", help="which figures (default all)")
    ap.add_argument("--keep", type=Path, default=None, help="work in this folder and keep it (default: a temp dir)")
    ap.add_argument(
        "--reuse", action="store_true", help="with --keep: reuse the searches and plays already there (development)"
    )
    args = ap.parse_args()
    if args.overload_s is not None and not (math.isfinite(args.overload_s) and 0.0 < args.overload_s <= 3600.0):
        ap.error(f"--overload-s must be a number of seconds in (0, 3600], got {args.overload_s:g}")
    if args.quick:
        args.worlds, args.seeds, args.evaluations, args.elites = 2, 1, 300, 5
    return args


def main() -> int:
    args = arguments()
    wanted = {int(f) for f in args.figures.split(",")}
    started = time.perf_counter()
    print(load_line())
    worlds = test_world_values(args.worlds, args.test_seed)
    print(f"test worlds drawn with seed {args.test_seed}" + (" (the default)" if args.test_seed == TEST_SEED else ""))
    if args.overload_s is not None:
        print(f"the twin servos' overload alarm waits {args.overload_s:g} s (the searches keep their own)")
    print(f"search distribution {SEARCH_WORLDS.name}: {load_world_distribution(SEARCH_WORLDS).describe()}")
    for i, v in enumerate(worlds):
        print(f"test world {i}: {v} (one module of each robot x{HEAVY_MODULE})")
    with tempfile.TemporaryDirectory(prefix="transfer-") as tmp:
        folder = args.keep.resolve() if args.keep else Path(tmp)
        folder.mkdir(parents=True, exist_ok=True)
        nominal, robust, costs, commands = searches(args, folder)
        print(f"\ntest worlds a robust search drew: {never_sampled(robust, worlds)} (must be 0)")
        t0 = time.perf_counter()
        runs = [*nominal, *robust]
        plays = play_all(runs, args.elites, worlds, folder, args.workers, args.reuse, args.test_seed, args.overload_s)
        print(f"\n{len(plays)} plays in {time.perf_counter() - t0:.0f} s on {args.workers} workers")
        for run in runs:
            elite_rows(f"{run.name} on the test twins:", plays, ranked(run, plays, args.elites))
        figures = figure_robust(robust, nominal, plays, args.elites) if wanted & {1, 2, 3} else []
        if wanted & {1, 2, 3}:
            statistic_check(robust, plays, args.elites, args.workers)
            if args.recheck:
                recheck_check(robust, plays, args.elites)
        if wanted & {4, 5}:
            figures += list(figure_risk(nominal, plays, args.elites, args.workers))
        if 6 in wanted:
            from transfer_calibration import figure_calibration

            figures.append(figure_calibration(nominal[0], plays, worlds, args.elites, args.workers))
        figures.append(figure_cost(costs))
        figures = [f for f in figures if f.number in wanted]
        print_table(figures)
        print("\ncommands:\n  " + "\n  ".join(commands))
    print(f"\nthe benchmark took {time.perf_counter() - started:.0f} s; {load_line()}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
