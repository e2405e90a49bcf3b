"""Closing the loop on the bench twin: the four figures of issue 22, measured.

The bench is the twin of each robot (modbot.twin.build) in this process on a virtual clock,
played by `modbot play`'s own session (deploy/session.py play_on_hardware: the bus budget,
the check of the bus, the set-up, the ramp, the time-true gait, the ramp-down, the torque
release) through the real Dynamixel SDK path over FakeSerialFactory, so a 22 s play costs
only its physics and the emulated bus. The control path is the shipped hardware config's
(hardware_configs/emerge_ax18a_u2d2.yaml: 50 Hz asked, 16 ms adapter latency, so the plan
plays at ~44.6 Hz reading one servo a tick) with its speed (6 rad/s) and torque (0.8)
limits written to the servos as on a bench; its servo list is the robot's ID map, and its
limits are the shipped ones (the thermal protection: a servo of some gaits holds its full load
for seconds, which does not heat it to its limit in a 22 s play). The world is the benchmark's own, one the search
never saw (PERTURBED_WORLD: friction x0.6, servo top speed x0.7, 20 ms dead time, masses
x1.15), written as a world file and read back through load_world.

The distance the twin measures is its ground truth (the root's XY, 100 Hz) over the
fitness window, 2 to 22 s after the gait started, as the fitness is measured; "simulated" is
the elite's stored fitness. The truth is also written into each play's recording where a
camera's track goes, which is what `calibrate --robot` reads back.

Figures (issue 22, "How good it must be"), each printed with the commands that made it:
  1 tune           modbot.tuning.twin.tune_on_twin on the perturbed twin, 3 seeds per elite
  2 calibrate      `modbot calibrate --robot` on the plays of 5 elites, the other 5 predicted
                   on the bench's control path with the fitted world against their twin distance
  3 next search    `modbot evolve --world FITTED` on the bench's control path, seeds 1..3, the 5
                   best of each on the twin, against the same searches with the shipped physics
  4 risk           `modbot cells --risk`'s ranking against the twin; searches on the bench's
                   control path against per-step searches, seeds 1..3, the 10 best of each

    python benchmarks/closed_loop.py [--evaluations 300] [--seed 1] [--run RUN] [--workers 2]
        [--tune-elites 2] [--tune-seeds 3] [--trials 30] [--search-seeds 3] [--fit KEYS]
        [--figures 1,2,3,4] [--keep DIR]
"""

from __future__ import annotations

import argparse
import concurrent.futures as cf
import dataclasses
import math
import multiprocessing
import os
import shlex
import statistics
import subprocess
import sys
import tempfile
import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import mujoco
import numpy as np
import yaml

from modbot.deploy.camera import CameraOutcome
from modbot.deploy.plays import BenchPlay
from modbot.deploy.recording import PlayRecorder
from modbot.deploy.session import play_on_hardware
from modbot.events import Events
from modbot.hardware.channels import TickConverter
from modbot.hardware.config import HardwareConfig, parse_hardware_config
from modbot.hardware.emulator import BusTiming, FakeSerialFactory
from modbot.hardware.pacing import VirtualClock
from modbot.robot.channels import robot_channels
from modbot.robot.file import RobotFile
from modbot.robot.source import robot_from_cell
from modbot.simulation.world import World, load_world
from modbot.twin.build import TwinBench, build_twin
from modbot.twin.physics import Twin

ROOT = Path(__file__).resolve().parents[1]
HARDWARE = ROOT / "hardware_configs" / "emerge_ax18a_u2d2.yaml"
SECONDS = 22.0
WINDOW = (2.0, 22.0)
#: The world the search never saw (issue 20's example bench, written by this benchmark).
PERTURBED_WORLD = {
    "format": "modbot-twin-world",
    "floor": {"friction_scale": 0.6},
    "mass": {"scale": 1.15},
    "servo": {"scale": {"no_load_speed": 0.7}, "actuator": {"delay": 0.02}},
}
#: A short MAP-Elites search: a small first generation, so N evaluations are N simulations.
SEARCH = {"initial_population": 100, "batch_size": 50}
#: The dead time of a search on the bench's control path (s): about one tick of the shipped
#: bench's bus (17.9 ms for 8 servos at 44.6 Hz).
BENCH_DELAY_S = 0.02


def bench_path() -> dict[str, Any]:
    """The bench's control path for a search (evaluation.control_*): the shipped config's
    rate, its speed and torque limits as its servos hold them, and BENCH_DELAY_S."""
    config = parse_hardware_config(yaml.safe_load(HARDWARE.read_text()), HARDWARE.name)
    speed, torque = config.register_limits()  # as the servos hold them (in the simulated servo's terms)
    return {
        "control_rate_hz": config.control_rate_hz,
        "control_delay_s": BENCH_DELAY_S,
        "control_speed_limit": speed,
        "control_torque_limit": torque,
    }


#: Truth rows (100 Hz) per camera frame written into a recording: ~14 frames a second.
FRAME_EVERY = 7
ENV = {**os.environ, "PYTHONUNBUFFERED": "1", "RERUN_ANALYTICS": "off"}


# --- the bench ------------------------------------------------------------------------------
def bench_config(robot: RobotFile) -> HardwareConfig:
    """The shipped AX-18A bench's config for this robot: its rate, latency, baud, return delay,
    speed and torque limits, joint limits and safety limits; the robot's ID map as its servos."""
    doc = yaml.safe_load(HARDWARE.read_text())
    doc["port"] = "twin"
    doc["servos"] = [{"id": j.servo_id, "inverted": j.inverted, "offset": j.offset} for j in robot.joints]
    return parse_hardware_config(doc, f"{HARDWARE.name} (the robot's servos)")


def twin_bench(
    robot: RobotFile, world: World, config: HardwareConfig, decorate: Callable[[mujoco.MjSpec], None] | None = None
) -> tuple[TwinBench, VirtualClock]:
    """The robot's twin in `world`, its bus timed like the config's adapter, on a virtual clock
    (`decorate`: the scene's, twin.scene.decorate_scene for its camera)."""
    clock = VirtualClock()
    timing = BusTiming(latency_s=config.latency_ms / 1000.0)
    bench = build_twin(robot, world, clock, timing=timing, decorate=decorate)
    return bench, clock


class GoalLog:
    """Every register write the twin's servos received that bounds a move: the goal position,
    the speed limit and the torque limit (kind -> servo ID -> register values, as on the wire)."""

    def __init__(self, bench: TwinBench) -> None:
        self.values: dict[str, dict[int, list[int]]] = {"goal": {}, "speed": {}, "torque": {}}
        for servo in bench.servos():
            m = servo.model
            named = {"goal": "goal_position", "speed": m.speed_field, "torque": m.torque_field}
            fields = [(kind, *m.field(name)) for kind, name in named.items()]
            original = servo.write

            def write(address: int, data: bytes, sid: int = servo.servo_id, original=original, fields=fields) -> None:  # type: ignore[no-untyped-def]
                for name, at, size in fields:
                    if address <= at and at + size <= address + len(data):
                        raw = data[at - address : at - address + size]
                        self.values[name].setdefault(sid, []).append(int.from_bytes(raw, "little"))
                original(address, data)

            servo.write = write  # type: ignore[method-assign]

    def outside(self, config: HardwareConfig, robot: RobotFile) -> list[str]:
        """The writes that left the config's limits (joint limits in ticks, speed, torque)."""
        bad: list[str] = []
        channels = robot_channels(robot, config)
        ticks = TickConverter(channels)
        lo = ticks.to_ticks(np.array([c.limits[0] for c in channels]))
        hi = ticks.to_ticks(np.array([c.limits[1] for c in channels]))
        for k, c in enumerate(channels):
            a, b = sorted((float(lo[k]), float(hi[k])))
            out = [g for g in self.values["goal"].get(c.servo_id, []) if not a <= g <= b]
            if out:
                bad.append(f"ID {c.servo_id}: {len(out)} goals outside [{a:.0f}, {b:.0f}] ticks")
            spec = c.model
            if config.speed_limit is not None:
                cap = config.speed_limit * 60.0 / (2.0 * math.pi) / spec.speed_unit_rpm
                speeds = self.values["speed"].get(c.servo_id, [])
                if not speeds or any(s == 0 or s > math.ceil(cap) for s in speeds):
                    bad.append(f"ID {c.servo_id}: speed register {speeds[:3]} not within (0, {cap:.0f}]")
            if config.torque_limit is not None:
                cap = config.torque_limit * spec.torque_max
                torques = self.values["torque"].get(c.servo_id, [])
                if any(t > math.ceil(cap) for t in torques):
                    bad.append(f"ID {c.servo_id}: torque register {max(torques)} above {cap:.0f}")
        return bad

    def count(self) -> int:
        return sum(len(v) for v in self.values["goal"].values())


class TruthTrack:
    """The twin's ground truth watching a play, as a camera would: each tick notes when, on
    the truth's clock, its goals reached the first servo, less its play time (the median is
    when the gait started there); at the end the truth goes into the recording where a
    camera's track goes (`real/camera/x|y|heading|detected`, ~14 frames a second)."""

    def __init__(self, twin: Twin) -> None:
        self.twin = twin
        self.starts: list[float] = []
        self.gait_start = math.nan

    def start(self) -> None:
        pass

    def on_tick(self, t: float) -> None:
        if self.twin.goal_times:
            self.starts.append(self.twin.goal_times[-1] - t)

    def finish(self, recorder: PlayRecorder | None = None) -> CameraOutcome:
        self.gait_start = float(np.median(self.starts)) if self.starts else math.nan
        rows = np.array(self.twin.truth).reshape(-1, 5)
        t = rows[:, 0] - self.gait_start
        frames = np.flatnonzero(t >= 0)[::FRAME_EVERY]
        if recorder is not None and frames.size:
            recorder.log_root_track(t[frames], rows[frames, 1], rows[frames, 2], rows[frames, 4], np.ones(frames.size))
        return CameraOutcome("twin truth", None, None, None, None, "twin truth", frames.size, frames.size, None)

    def distance(self) -> float:
        """XY distance of the root from 2 s to 22 s of the gait (or the truth's end)."""
        rows = np.array(self.twin.truth).reshape(-1, 5)
        t = rows[:, 0]
        ends = [self.gait_start + WINDOW[0], min(self.gait_start + WINDOW[1], float(t[-1]))]
        xy = np.array([[np.interp(e, t, rows[:, k]) for k in (1, 2)] for e in ends])
        return float(np.linalg.norm(xy[1] - xy[0]))


@dataclass(frozen=True)
class Play:
    """One play on the twin: the distance its truth measured, the elite's stored fitness."""

    name: str
    fitness: float
    distance: float
    completed: bool
    twin_seconds: float
    wall_seconds: float
    goals: int
    outside: tuple[str, ...]
    recording: Path

    @property
    def ratio(self) -> float:
        return self.distance / self.fitness if self.fitness > 0 else math.nan


def play_twin(robot: RobotFile, world: World, recording: Path, name: str, fitness: float) -> Play:
    """Play `robot` on its twin in `world` through `modbot play`'s session, on a virtual clock."""
    config = bench_config(robot)
    bench, clock = twin_bench(robot, world, config)
    spy = GoalLog(bench)
    truth = TruthTrack(bench.twin)
    factory = FakeSerialFactory(bench.bus, clock=clock)
    t0 = time.perf_counter()
    play = BenchPlay(robot=robot, port="twin", config=config, duration=SECONDS, recording=recording)
    outcome = play_on_hardware(play, serial_factory=factory, clock=clock, camera=truth)
    wall = time.perf_counter() - t0
    completed = outcome.log.completed
    outside = tuple(spy.outside(config, robot))
    return Play(
        name, fitness, truth.distance(), completed, bench.twin.time, wall, spy.count(), outside, outcome.recording
    )


@dataclass(frozen=True)
class Job:
    run: Path
    cell: tuple[int, int]
    world: Path
    folder: Path


def play_job(job: Job) -> Play:
    choice = robot_from_cell(job.cell, job.run)
    name = f"{job.cell[0]},{job.cell[1]}"
    recording = job.folder / f"{job.run.name}-{job.cell[0]}-{job.cell[1]}.rrd"
    return play_twin(choice.robot, load_world(job.world), recording, name, choice.recorded_fitness or 0.0)


def in_processes(function: Any, jobs: Sequence[Any], workers: int) -> list[Any]:
    """function(job) for every job, `workers` processes at a time (a twin is single-threaded)."""
    ctx = multiprocessing.get_context("spawn")
    with cf.ProcessPoolExecutor(max_workers=workers, mp_context=ctx) as pool:
        return list(pool.map(function, jobs))


# --- runs -----------------------------------------------------------------------------------
def modbot(args: Sequence[str]) -> str:
    """Run one modbot command (as a user would); return the command line it was."""
    cmd = [sys.executable, "-m", "modbot", *args]
    subprocess.run(cmd, check=True, env=ENV)
    return "modbot " + shlex.join(args)


def search(out: Path, evaluations: int, seed: int, workers: int, evaluation: dict[str, Any], *extra: str) -> str:
    """A short MAP-Elites run at `out` (the command line it was)."""
    cfg = out.with_suffix(".yaml")
    cfg.write_text(yaml.safe_dump({**SEARCH, **({"evaluation": evaluation} if evaluation else {})}))
    args = ["evolve", "--algorithm", "map-elites", "--config", str(cfg), "--evaluations", str(evaluations)]
    return modbot([*args, "--seed", str(seed), "--out", str(out), "--workers", str(workers), "--quiet", *extra])


def best_cells(run: Path, n: int) -> list[tuple[int, int]]:
    from modbot.storage import open_archive

    return open_archive(run).filled()[:n]  # best fitness first


def run_settings(run: Path) -> Any:
    from modbot.config.schema import resolve_config
    from modbot.storage import RunStore

    with RunStore.open(run) as store:
        return resolve_config(store.algorithm, store.config(), source=str(store.path)).eval_settings


# --- the figures ----------------------------------------------------------------------------
TARGETS = {
    1: "within 30 trials the twin distance improves >= 1.3x over the untuned elite (median of 3 seeds) "
    "for >= 2 elites; no goal leaves its limits",
    2: "fitted from plays of 5 elites, the median |simulated - twin| on the other 5 falls >= 2x",
    3: "a search with the fitted world: its 5 best have a median twin/fitness closer to 1 than the shipped search's",
    4: "the 5 risk-safest of 10 have a median twin/fitness closer to 1 than the other 5; a search with the "
    "bench's control path transfers closer than per-step",
}


@dataclass
class Figure:
    number: int
    claim: str
    result: str
    met: bool | None  # None: not measured
    commands: list[str] = dataclasses.field(default_factory=list)


def median(values: Sequence[float]) -> float:
    return float(statistics.median(values)) if values else math.nan


def play_rows(title: str, plays: Sequence[Play]) -> None:
    print(f"\n{title}")
    print(f"  {'cell':>6} {'fitness m':>10} {'twin m':>8} {'twin/fitness':>13} {'goals':>6}  limits")
    for p in plays:
        limits = "kept" if not p.outside else "; ".join(p.outside)
        done = "" if p.completed else "  (stopped early)"
        print(f"  {p.name:>6} {p.fitness:10.4f} {p.distance:8.4f} {p.ratio:13.3f} {p.goals:>6}  {limits}{done}")


def figure_risk(
    run: Path,
    plays: dict[tuple[int, int], Play],
    workers: int,
    bench_plays: Sequence[Play],
    step_plays: Sequence[Play],
) -> Figure:
    """4: the risk check's ranking of the played elites, and the bench-path searches' transfer
    against the per-step searches' (the 10 best of each seed, pooled)."""
    from modbot.hardware.config import load_hardware_config
    from modbot.search.evaluators import make_evaluator
    from modbot.storage import open_archive
    from modbot.transfer.risk import assess

    archive = open_archive(run)
    with make_evaluator(workers) as evaluator:
        risks = assess([archive.elite(c) for c in plays], run_settings(run), load_hardware_config(HARDWARE), evaluator)
    order = [r.cell for r in risks]
    half = len(order) // 2
    safe = [plays[c].ratio for c in order[:half]]
    rest = [plays[c].ratio for c in order[half:]]
    print(f"\n[4] risk ranking (safest first): {' '.join(f'{m},{j}' for m, j in order)}")
    print(f"  twin/fitness of the {half} safest: {' '.join(f'{r:.3f}' for r in safe)}; median {median(safe):.3f}")
    print(f"  twin/fitness of the other {len(rest)}: {' '.join(f'{r:.3f}' for r in rest)}; median {median(rest):.3f}")
    ranks = abs(median(safe) - 1) < abs(median(rest) - 1)
    b = [abs(p.ratio - 1) for p in bench_plays]
    s = [abs(p.ratio - 1) for p in step_plays]
    path = median(b) < median(s)
    result = (
        f"risk-safest {half}: median twin/fitness {median(safe):.3f}, the other {len(rest)}: {median(rest):.3f} "
        f"({'closer' if ranks else 'not closer'} to 1); the {len(b)} best elites of searches on the bench's path "
        f"(10 of each seed): median abs(twin/fitness - 1) {median(b):.3f}, of the {len(s)} of per-step searches "
        f"{median(s):.3f} "
        f"({'closer' if path else 'not closer'})"
    )
    return Figure(4, "risk ranks transfer", result, ranks and path)


def figure_calibrate(
    run: Path, plays: dict[tuple[int, int], Play], folder: Path, workers: int, fit_keys: str | None = None
) -> tuple[Figure, Path | None]:
    """2: `modbot calibrate --robot` on the plays of the 1st, 3rd, ... best elites; predict the others."""
    cells = list(plays)
    fit, check = cells[0::2], cells[1::2]
    out = folder / "fitted-world.yaml"
    print(f"\n[2] fitted from the plays of {' '.join(f'{m},{j}' for m, j in fit)}:")
    t0 = time.perf_counter()
    command = modbot(
        [
            "calibrate", "--robot", *(f"{m},{j}" for m, j in fit + check), "--run", str(run),
            "--plays", *(str(plays[c].recording) for c in fit),
            "--validate", *(str(plays[c].recording) for c in check),
            "--out", str(out), *(["--fit", fit_keys] if fit_keys else []),
        ]
    )  # fmt: skip
    print(f"  ({time.perf_counter() - t0:.0f} s)\n  " + out.read_text().replace("\n", "\n  "))
    world = load_world(out)
    shipped, fitted, gain = predictions(run, check, plays, world, workers, bench_path=True)
    per_step = predictions(run, check, plays, world, workers, bench_path=False)
    result = (
        f"held-out 5, evaluated as the bench plays (its rate, dead time, speed and torque limits): median "
        f"abs(simulated fitness - twin) {median(shipped):.4f} m with the shipped physics, {median(fitted):.4f} m "
        f"with the fitted world: {gain:.2f}x smaller (with the paper's per-step control: "
        f"{median(per_step[0]):.4f} -> {median(per_step[1]):.4f} m, {per_step[2]:.2f}x)"
    )
    fig = Figure(2, "calibrate --robot", result, gain >= 2.0)
    fig.commands = [
        command,
        *(
            f"modbot evaluate {m},{j} --run {run} --world {out} (on the bench's control path: `cells --risk`'s)"
            for m, j in check
        ),
    ]
    return fig, out


def predictions(
    run: Path,
    cells: Sequence[tuple[int, int]],
    plays: dict[tuple[int, int], Play],
    world: World,
    workers: int,
    *,
    bench_path: bool,
) -> tuple[list[float], list[float], float]:
    """|simulated - twin| of each cell's elite evaluated with the shipped physics and with
    `world`: the run's own evaluation (per-step control), or on the bench's control path (the
    rate the shipped config's bus budget allows for its joints, a tick of bus time late, as
    `cells --risk` plays it); and how many times smaller the median is with `world`."""
    from modbot.hardware.config import load_hardware_config
    from modbot.search.evaluators import make_evaluator
    from modbot.storage import open_archive
    from modbot.transfer.risk import bench_control_path

    archive = open_archive(run)
    base = run_settings(run)
    config = load_hardware_config(HARDWARE)
    errors: dict[bool, list[float]] = {False: [], True: []}
    rows = []
    with make_evaluator(workers) as evaluator:
        for c in cells:
            elite, p = archive.elite(c), plays[c]
            path = bench_control_path(config, c[1], base.resolved_physics().timestep) if bench_path else None
            predicted = []
            for w in (False, True):
                settings = dataclasses.replace(base, control=path, world=world if w else None)
                r = evaluator.evaluate([elite.genome], settings)[0]
                predicted.append(r.fitness if r.fitness is not None else math.nan)
                errors[w].append(abs(predicted[-1] - p.distance))
            rows.append(f"  {p.name:>6} {p.distance:8.4f} {predicted[0]:18.4f} {predicted[1]:23.4f}")
    how = "the bench's control path" if bench_path else "the run's evaluation (per-step control)"
    print(f"  predicted by {how}:")
    print(f"  {'cell':>6} {'twin m':>8} {'shipped physics m':>18} {'fitted world m':>23}")
    print("\n".join(rows))
    gain = median(errors[False]) / median(errors[True]) if median(errors[True]) > 0 else math.inf
    return errors[False], errors[True], gain


def played_search(
    out: Path, seed: int, evaluation: dict[str, Any], n: int, world: Path, args: argparse.Namespace, *extra: str
) -> tuple[str, list[Play]]:
    """A short search at `out` and its n best elites played on the twin."""
    command = search(out, args.evaluations, seed, args.workers, evaluation, *extra)
    cells = best_cells(out, n)
    played = in_processes(play_job, [Job(out, c, world, out.parent) for c in cells], args.workers)
    play_rows(f"the {len(cells)} best elites of {out} (seed {seed}) on the perturbed twin:", played)
    return command, played


def seeds(args: argparse.Namespace) -> list[int]:
    return list(range(args.seed, args.seed + args.search_seeds))


def figure_next_search(
    fitted: Path | None,
    bench_plays: Sequence[Sequence[Play]],
    folder: Path,
    world: Path,
    args: argparse.Namespace,
) -> Figure:
    """3: the search after calibrating, with the fitted world (on the bench's control path, as
    the shipped-physics search it is compared with), for each seed; the 5 best of each on the
    twin, pooled, against the 5 best of each seed's shipped-physics search."""
    if fitted is None:
        return missing(3, "next search transfers better", "no fitted world (figure 2 not measured)")
    commands, new, shipped = [], [], []
    for seed, others in zip(seeds(args), bench_plays):
        out = folder / f"fitted-search-seed{seed}"
        command, played = played_search(out, seed, bench_path(), 5, world, args, "--world", str(fitted))
        commands.append(command)
        new += [p.ratio for p in played]
        shipped += [p.ratio for p in list(others)[:5]]
    closer = abs(median(new) - 1) < abs(median(shipped) - 1)
    result = (
        f"5 best of each of {len(commands)} fitted-world searches ({len(new)} elites): median twin/fitness "
        f"{median(new):.3f}; of the same searches with the shipped physics {median(shipped):.3f} "
        f"({'closer' if closer else 'not closer'} to 1); all on the bench's control path"
    )
    return Figure(3, "next search transfers better", result, closer, commands)


@dataclass(frozen=True)
class TuneJob:
    job: Job  # the elite, the world and the tune's folder
    seed: int
    trials: int


@dataclass(frozen=True)
class Tuned:
    name: str
    seed: int
    baseline: float
    best: float
    trials: int
    outside: tuple[str, ...]
    goals: int
    wall_seconds: float


def tune_job(job: TuneJob) -> Tuned:
    from modbot.tuning.twin import TuneBudget, tune_on_twin

    elite = job.job
    robot = robot_from_cell(elite.cell, elite.run).robot
    config = bench_config(robot)
    bench, clock = twin_bench(robot, load_world(elite.world), config)
    spy = GoalLog(bench)
    t0 = time.perf_counter()
    name = f"{elite.cell[0]},{elite.cell[1]}"

    def say(line: str) -> None:  # progress, on stderr
        print(f"  tune {name} seed {job.seed}: {line}", file=sys.stderr, flush=True)

    budget = TuneBudget(trials=job.trials, seconds=SECONDS, seed=job.seed)
    result = tune_on_twin(bench, clock, elite.folder, budget, config=config, events=Events(info=say))
    wall = time.perf_counter() - t0
    outside = tuple(spy.outside(config, robot))
    return Tuned(
        name, job.seed, result.baseline.distance, result.best.distance, len(result.trials), outside, spy.count(), wall
    )


def figure_tune(run: Path, plays: dict[tuple[int, int], Play], folder: Path, args: argparse.Namespace) -> Figure:
    """1: tune the elites the perturbed twin hurt most, each with 3 seeds."""
    try:
        import modbot.tuning.twin  # noqa: F401
    except ImportError as exc:
        return missing(1, "tune", f"modbot.tuning is not in this tree ({exc})")
    chosen = sorted(plays, key=lambda c: plays[c].ratio)[: args.tune_elites]
    world = folder / "world.yaml"
    jobs = [
        TuneJob(Job(run, c, world, folder / f"tune-{c[0]}-{c[1]}-seed{s}"), s, args.trials)
        for c in chosen
        for s in range(1, args.tune_seeds + 1)
    ]
    t0 = time.perf_counter()
    tuned: list[Tuned] = in_processes(tune_job, jobs, args.workers)
    wall = time.perf_counter() - t0
    print(
        f"\n[1] tuned on the perturbed twin ({len(jobs)} tunes, {sum(t.trials for t in tuned)} trials, {wall:.0f} s):"
    )
    print(f"  {'cell':>6} {'seed':>4} {'untuned m':>10} {'best m':>8} {'gain':>6} {'trials':>6} {'goals':>7}  limits")
    gains: dict[str, list[float]] = {}
    kept = True
    for t in tuned:
        gain = t.best / t.baseline if t.baseline > 0 else math.inf
        gains.setdefault(t.name, []).append(gain)
        kept = kept and not t.outside
        limits = "kept" if not t.outside else "; ".join(t.outside)
        line = f"{t.name:>6} {t.seed:>4} {t.baseline:10.4f} {t.best:8.4f} {gain:6.2f} {t.trials:>6} {t.goals:>7}"
        print(f"  {line}  {limits}")
    medians = {name: median(g) for name, g in gains.items()}
    good = sum(1 for g in medians.values() if g >= 1.3)
    result = (
        f"median gain over {args.tune_seeds} seeds: "
        + ", ".join(f"{n} x{g:.2f}" for n, g in medians.items())
        + f"; {good} of {len(medians)} elites >= 1.3x; goals {'inside' if kept else 'NOT inside'} the limits"
    )
    fig = Figure(1, "tune", result, good >= 2 and kept)
    fig.commands = [
        f"tune_on_twin(twin of {n} in {world.name}, trials={args.trials}, seconds={SECONDS:g}, "
        f"seed=1..{args.tune_seeds}, config={HARDWARE.name}) [modbot.tuning.twin; on a twin's pty: "
        f"modbot tune {n} --run {run} --port PTY --twin-control ADDR --hardware CFG --trials {args.trials}]"
        for n in medians
    ]
    return fig


def missing(number: int, claim: str, what: str) -> Figure:
    return Figure(number, claim, f"not measured: {what}", None)


def speed_line(plays: Sequence[Play]) -> str:
    twin = [p.twin_seconds for p in plays]
    wall = [p.wall_seconds for p in plays]
    factor = median([p.twin_seconds / p.wall_seconds for p in plays])
    return (
        f"one {SECONDS:g} s play (ramp, gait, ramp-down: {min(twin):.1f}..{max(twin):.1f} s on the twin) took "
        f"{min(wall):.1f}..{max(wall):.1f} s of wall time in one process: median {factor:.1f}x faster than real time"
    )


def print_table(figures: Sequence[Figure]) -> None:
    print("\n| figure | target | measured | met |")
    print("| --- | --- | --- | --- |")
    for f in sorted(figures, key=lambda f: f.number):
        met = "not measured" if f.met is None else ("yes" if f.met else "**missed**")
        print(f"| {f.number} {f.claim} | {TARGETS[f.number]} | {f.result} | {met} |")
    print("\ncommands:")
    for f in sorted(figures, key=lambda f: f.number):
        for c in f.commands:
            print(f"  [{f.number}] {c}")


def load_line() -> str:
    one, five, _ = os.getloadavg()
    return f"load average {one:.2f} (1 min), {five:.2f} (5 min) on {os.cpu_count()} cores"


def arguments() -> argparse.Namespace:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--run", type=Path, default=None, help="the shipped-physics run (default: a new short search)")
    ap.add_argument("--evaluations", type=int, default=300, help="budget of each short search (default 300)")
    ap.add_argument("--seed", type=int, default=1, help="seed of every search (default 1)")
    ap.add_argument("--elites", type=int, default=10, help="elites played of each search (default 10)")
    ap.add_argument("--workers", type=int, default=2, help="processes for searches and plays (default 2)")
    ap.add_argument("--tune-elites", type=int, default=2, help="elites tuned (those the twin hurt most; default 2)")
    ap.add_argument("--tune-seeds", type=int, default=3, help="tunes of each elite (seeds 1..N; default 3)")
    ap.add_argument("--trials", type=int, default=30, help="trials of each tune, the untuned elite first (default 30)")
    ap.add_argument(
        "--search-seeds",
        type=int,
        default=3,
        help="searches of figures 3 and 4b: seeds SEED..SEED+N-1, their elites pooled (default 3)",
    )
    ap.add_argument("--fit", default=None, help="figure 2's `calibrate --robot --fit KEYS` (default: its default)")
    ap.add_argument("--figures", default="1,2,3,4", help="which figures (default 1,2,3,4)")
    ap.add_argument("--keep", type=Path, default=None, help="work in this folder and keep it (default: a temp dir)")
    return ap.parse_args()


def main() -> int:
    args = arguments()
    wanted = {int(f) for f in args.figures.split(",")}
    t_start = time.perf_counter()
    print(load_line())
    with tempfile.TemporaryDirectory(prefix="closed-loop-") as tmp:
        folder = args.keep.resolve() if args.keep else Path(tmp)
        folder.mkdir(parents=True, exist_ok=True)
        world = folder / "world.yaml"
        world.write_text(yaml.safe_dump(PERTURBED_WORLD, sort_keys=False))
        load_world(world)  # validated as every world file
        print(f"perturbed world {world}: {PERTURBED_WORLD}")
        commands: list[str] = []
        run = args.run
        if run is None:
            run = folder / "shipped"
            commands.append(search(run, args.evaluations, args.seed, args.workers, {}))
        cells = best_cells(run, args.elites)
        t0 = time.perf_counter()
        plays = dict(zip(cells, in_processes(play_job, [Job(run, c, world, folder) for c in cells], args.workers)))
        t_plays = time.perf_counter() - t0
        play_rows(f"the {len(cells)} best elites of {run} on the perturbed twin:", list(plays.values()))
        print(f"\n{speed_line(list(plays.values()))}; {len(plays)} plays in {t_plays:.0f} s on {args.workers} workers")
        figures: list[Figure] = []
        bench_plays: list[list[Play]] = []  # per seed
        step_plays: list[Play] = list(plays.values())
        if wanted & {3, 4}:
            for seed in seeds(args):
                command, played = played_search(folder / f"bench-path-seed{seed}", seed, bench_path(), 10, world, args)
                commands.append(command)
                bench_plays.append(played)
        if 4 in wanted:
            for seed in seeds(args)[1:]:
                command, played = played_search(folder / f"shipped-seed{seed}", seed, {}, 10, world, args)
                commands.append(command)
                step_plays += played
            pooled = [p for each in bench_plays for p in each]
            fig4 = figure_risk(run, plays, args.workers, pooled, step_plays)
            fig4.commands = [*commands, f"modbot cells --run {run} --risk --hardware {HARDWARE} --top {len(cells)}"]
            figures.append(fig4)
        fitted: Path | None = None
        if wanted & {2, 3}:
            fig2, fitted = figure_calibrate(run, plays, folder, args.workers, args.fit)
            fig2.commands = [*commands[:1], *fig2.commands]
            figures += [fig2] if 2 in wanted else []
        if 3 in wanted:
            figures.append(figure_next_search(fitted, bench_plays, folder, world, args))
        if 1 in wanted:
            figures.append(figure_tune(run, plays, folder, args))
        print_table(figures)
    print(f"\nthe benchmark took {time.perf_counter() - t_start:.0f} s; {load_line()}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
