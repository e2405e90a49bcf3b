"""Closing the loop on the bench twin: the four figures of issue 22, measured.

The bench is the twin of each robot (modbot.twin.build) in this process on a virtual clock,
played by `modbot play`'s own session (deploy/session.py play_on_hardware: the bus budget,
the check of the bus, the set-up, the ramp, the time-true gait, the ramp-down, the torque
release) through the real Dynamixel SDK path over FakeSerialFactory, so a 22 s play costs
only its physics and the emulated bus. The control path is the shipped hardware config's
(hardware_configs/emerge_ax18a_u2d2.yaml: 50 Hz asked, 16 ms adapter latency, so the plan
plays at ~44.6 Hz reading one servo a tick) with its speed (6 rad/s) and torque (0.8)
limits written to the servos as on a bench; its servo list is the robot's ID map, and its
load limit is held for an hour instead of 2 s (a servo of some gaits holds its full load for
seconds: the figures need whole plays). The world is the benchmark's own, one the search
never saw (PERTURBED_WORLD: friction x0.6, servo top speed x0.7, 20 ms dead time, masses
x1.15), written as a world file and read back through load_world.

The distance the twin measures is its ground truth (the root's XY, 100 Hz) over the
fitness window, 2 to 22 s after the gait started, as the fitness is measured; "simulated" is
the elite's stored fitness.

Figures (issue 22, "How good it must be"):
  1 tune           modbot.tuning.twin.tune_on_twin on the perturbed twin   (needs i22-tune)
  2 calibrate      modbot calibrate --robot on plays of 5 elites          (needs i22-calib)
  3 next search    modbot evolve --world FITTED vs the shipped physics    (needs i22-world)
  4 risk           modbot cells --risk's ranking vs the twin; a search with the bench's control path

    python benchmarks/closed_loop.py [--evaluations 300] [--seed 1] [--run RUN] [--workers 2]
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
import threading
import time
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import yaml
from numpy.lib.stride_tricks import sliding_window_view

from modbot.assembly.robot_file import RobotFile
from modbot.deploy.channels import robot_channels
from modbot.deploy.robot_source import robot_from_cell
from modbot.deploy.session import play_on_hardware
from modbot.hardware.channels import TickConverter
from modbot.hardware.dynamixel.config import HardwareConfig, parse_hardware_config
from modbot.hardware.emulator import BusTiming, FakeSerialFactory
from modbot.twin.build import TwinBench, build_twin
from modbot.twin.world import World, load_world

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
#: The bench's control path for a search (evaluation.control_rate_hz / control_delay_s).
BENCH_PATH = {"control_rate_hz": 50.0, "control_delay_s": 0.02}
ENV = {**os.environ, "PYTHONUNBUFFERED": "1", "RERUN_ANALYTICS": "off"}


class VirtualClock:
    """Time that passes only when someone sleeps, plus `tick` per reading (the code's own
    running time, so the pacer's busy-wait ends): a play costs no real time waiting."""

    def __init__(self, start: float = 1000.0, tick: float = 1e-5) -> None:
        self._now, self.tick = start, tick
        self._lock = threading.Lock()

    def __call__(self) -> float:
        with self._lock:
            self._now += self.tick
            return self._now

    def sleep(self, seconds: float) -> None:
        with self._lock:
            self._now += max(0.0, seconds)


# --- the bench ------------------------------------------------------------------------------
def bench_config(robot: RobotFile, *, latency_ms: float | None = None) -> HardwareConfig:
    """The shipped AX-18A bench's config for this robot: its rate, latency, baud, return delay,
    speed and torque limits and joint limits; the robot's ID map as its servos; the load limit
    held an hour (see the module docstring)."""
    doc = yaml.safe_load(HARDWARE.read_text())
    doc["port"] = "twin"
    doc["servos"] = [{"id": j.servo_id, "inverted": j.inverted, "offset": j.offset} for j in robot.joints]
    doc["limits"] = {**doc["limits"], "max_load_s": 3600.0}
    if latency_ms is not None:
        doc["latency_ms"] = latency_ms
    return parse_hardware_config(doc, f"{HARDWARE.name} (the robot's servos, load limit 1 h)")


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
            goals = self.values["goal"].get(c.servo_id, [])
            out = [g for g in goals if not a <= g <= b]
            if out:
                bad.append(f"ID {c.servo_id}: {len(out)} goals outside [{a:.0f}, {b:.0f}] ticks")
            spec = c.model
            if config.speed_limit is not None:
                cap = config.speed_limit * 60.0 / (2.0 * math.pi) / spec.speed_unit_rpm
                speeds = self.values["speed"].get(c.servo_id, [])
                if not speeds or any(s == 0 or s > math.ceil(cap) for s in speeds):
                    bad.append(f"ID {c.servo_id}: moving speed {speeds[:3]} not within (0, {cap:.0f}]")
            if config.torque_limit is not None:
                cap = config.torque_limit * spec.torque_max
                torques = self.values["torque"].get(c.servo_id, [])
                if any(t > math.ceil(cap) for t in torques):
                    bad.append(f"ID {c.servo_id}: torque limit {max(torques)} above {cap:.0f}")
        return bad

    def count(self) -> int:
        return sum(len(v) for v in self.values["goal"].values())


def gait_start(arrivals: Sequence[float], sent: np.ndarray) -> float:
    """The truth time at which the gait started: the twin notes when each goal reached its
    first servo (ramp, gait, ramp-down); the gait's run of them is the one whose offsets from
    the log's send times are the steadiest, and its median offset is the start."""
    a = np.asarray(arrivals, dtype=float)
    offsets = sliding_window_view(a, sent.size) - sent
    best = int(np.argmin(offsets.std(axis=1)))
    return float(np.median(offsets[best]))


def truth_distance(truth: np.ndarray, start: float) -> float:
    """XY distance of the root between `start` + 2 s and `start` + 22 s (or the truth's end)."""
    t = truth[:, 0]
    ends = [start + WINDOW[0], min(start + WINDOW[1], float(t[-1]))]
    xy = np.array([[np.interp(e, t, truth[:, k]) for k in (1, 2)] for e in ends])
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

    @property
    def ratio(self) -> float:
        return self.distance / self.fitness if self.fitness > 0 else math.nan


def play_twin(robot: RobotFile, world: World, recording: Path, name: str, fitness: float) -> Play:
    """Play `robot` on its twin in `world` through `modbot play`'s session, on a virtual clock."""
    clock = VirtualClock()
    config = bench_config(robot)
    bench = build_twin(robot, world, clock, timing=BusTiming(latency_s=config.latency_ms / 1000.0))
    spy = GoalLog(bench)
    factory = FakeSerialFactory(bench.bus, clock=clock)
    t0 = time.perf_counter()
    outcome = play_on_hardware(robot, "twin", config, SECONDS, recording, serial_factory=factory, clock=clock)
    wall = time.perf_counter() - t0
    twin = bench.twin
    log = outcome.log
    sent = log.sent if log.sent is not None else log.times
    truth = np.array(twin.truth)
    distance = truth_distance(truth, gait_start(list(twin.goal_times), sent))
    return Play(name, fitness, distance, log.completed, twin.time, wall, spy.count(), tuple(spy.outside(config, robot)))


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


def play_all(jobs: Sequence[Job], workers: int) -> list[Play]:
    """The plays, `workers` at a time (each in its own process: a twin is single-threaded)."""
    ctx = multiprocessing.get_context("spawn")
    with cf.ProcessPoolExecutor(max_workers=workers, mp_context=ctx) as pool:
        return list(pool.map(play_job, jobs))


# --- runs -----------------------------------------------------------------------------------
def modbot(args: Sequence[str]) -> str:
    """Run one modbot command (as a user would); return the command line it was."""
    cmd = [sys.executable, "-m", "modbot", *args]
    subprocess.run(cmd, check=True, env=ENV)
    return "modbot " + shlex.join(args)


def search(out: Path, evaluations: int, seed: int, workers: int, evaluation: dict[str, object] | None) -> str:
    """A short MAP-Elites run at `out` (the command line it was)."""
    cfg = out.with_suffix(".yaml")
    cfg.write_text(yaml.safe_dump({**SEARCH, **({"evaluation": evaluation} if evaluation else {})}))
    args = ["evolve", "--algorithm", "map-elites", "--config", str(cfg), "--evaluations", str(evaluations)]
    return modbot([*args, "--seed", str(seed), "--out", str(out), "--workers", str(workers), "--quiet"])


def best_cells(run: Path, n: int) -> list[tuple[int, int]]:
    from modbot.storage import open_archive

    return open_archive(run).filled()[:n]  # best fitness first


def risk_order(run: Path, cells: Sequence[tuple[int, int]], workers: int) -> list[tuple[int, int]]:
    """`cells` safest first, as `modbot cells --run RUN --risk --hardware HARDWARE` ranks them."""
    from modbot.config.schema import resolve_config
    from modbot.hardware.dynamixel.config import load_hardware_config
    from modbot.search.evaluators import make_evaluator
    from modbot.storage import RunStore, open_archive
    from modbot.transfer.risk import assess

    archive = open_archive(run)
    with RunStore.open(run) as store:
        settings = resolve_config(store.algorithm, store.config(), source=str(store.path)).eval_settings
    with make_evaluator(workers) as evaluator:
        risks = assess([archive.elite(c) for c in cells], settings, load_hardware_config(HARDWARE), evaluator)
    return [r.cell for r in risks]


# --- the figures ----------------------------------------------------------------------------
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
    run: Path, plays: dict[tuple[int, int], Play], workers: int, bench_plays: Sequence[Play], per_step: Sequence[Play]
) -> Figure:
    cells = list(plays)
    order = risk_order(run, cells, workers)
    half = len(order) // 2
    safe = [plays[c].ratio for c in order[:half]]
    rest = [plays[c].ratio for c in order[half:]]
    print(f"\nrisk ranking (safest first): {' '.join(f'{m},{j}' for m, j in order)}")
    print(f"  ratios of the {half} safest: {' '.join(f'{r:.3f}' for r in safe)}; median {median(safe):.3f}")
    print(f"  ratios of the other {len(rest)}: {' '.join(f'{r:.3f}' for r in rest)}; median {median(rest):.3f}")
    ranks = abs(median(safe) - 1) < abs(median(rest) - 1)
    b = [abs(p.ratio - 1) for p in bench_plays]
    s = [abs(p.ratio - 1) for p in per_step]
    path = median(b) < median(s)
    result = (
        f"risk-safest {half}: median twin/fitness {median(safe):.3f} vs the other {len(rest)}: {median(rest):.3f} "
        f"({'closer' if ranks else 'not closer'} to 1); search with 50 Hz + 20 ms: median |twin/fitness - 1| "
        f"{median(b):.3f} vs per-step {median(s):.3f} over {len(b)} best ({'closer' if path else 'not closer'})"
    )
    return Figure(4, "risk ranks transfer", result, ranks and path)


def missing(number: int, claim: str, what: str) -> Figure:
    return Figure(number, claim, f"not measured: {what}", None)


def speed_line(plays: Sequence[Play]) -> str:
    p = min(plays, key=lambda p: p.wall_seconds)
    q = max(plays, key=lambda p: p.wall_seconds)
    factor = median([p.twin_seconds / p.wall_seconds for p in plays])
    return (
        f"one {SECONDS:g} s play (ramp, gait, ramp-down: {p.twin_seconds:.1f}..{q.twin_seconds:.1f} s on the twin) "
        f"took {p.wall_seconds:.1f}..{q.wall_seconds:.1f} s in one process: median {factor:.1f}x faster than real time"
    )


def print_table(figures: Sequence[Figure]) -> None:
    print("\n| figure | target | measured | met |")
    print("| --- | --- | --- | --- |")
    for f in figures:
        met = "not measured" if f.met is None else ("yes" if f.met else "**missed**")
        print(f"| {f.number} {f.claim} | {TARGETS[f.number]} | {f.result} | {met} |")
    print("\ncommands:")
    for f in figures:
        for c in f.commands:
            print(f"  [{f.number}] {c}")


TARGETS = {
    1: "within 30 trials the twin distance improves >= 1.3x over the untuned elite (median of 3 seeds) "
    "for >= 2 elites; no goal leaves its limits",
    2: "fitted from plays of 5 elites, the median |simulated - twin| on the other 5 falls >= 2x",
    3: "a search with the fitted world: its 5 best have a median twin/fitness closer to 1 than the shipped search's",
    4: "the 5 risk-safest of 10 have a median twin/fitness closer to 1 than the other 5; a search with the "
    "bench's control path transfers closer than per-step",
}


def load_line() -> str:
    one, five, _ = os.getloadavg()
    return f"load average {one:.2f} (1 min), {five:.2f} (5 min) on {os.cpu_count()} cores"


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--run", type=Path, default=None, help="the shipped-physics run (default: a new short search)")
    ap.add_argument("--evaluations", type=int, default=300, help="budget of each short search (default 300)")
    ap.add_argument("--seed", type=int, default=1)
    ap.add_argument("--elites", type=int, default=10)
    ap.add_argument("--workers", type=int, default=2)
    ap.add_argument("--keep", type=Path, default=None, help="work in this folder and keep it (default: a temp dir)")
    args = ap.parse_args()
    t_start = time.perf_counter()
    print(load_line())
    with tempfile.TemporaryDirectory(prefix="closed-loop-") as tmp:
        folder = args.keep.resolve() if args.keep else Path(tmp)
        folder.mkdir(parents=True, exist_ok=True)
        world = folder / "world.yaml"
        world.write_text(yaml.safe_dump(PERTURBED_WORLD, sort_keys=False))
        load_world(world)  # validated as every world file
        print(f"world {world}: {PERTURBED_WORLD}")
        commands: list[str] = []
        run = args.run
        if run is None:
            run = folder / "shipped"
            commands.append(search(run, args.evaluations, args.seed, args.workers, None))
        bench_run = folder / "bench-path"
        commands.append(search(bench_run, args.evaluations, args.seed, args.workers, BENCH_PATH))
        cells = best_cells(run, args.elites)
        t0 = time.perf_counter()
        plays = dict(zip(cells, play_all([Job(run, c, world, folder) for c in cells], args.workers), strict=True))
        bench_cells = best_cells(bench_run, args.elites)
        bench_plays = play_all([Job(bench_run, c, world, folder) for c in bench_cells], args.workers)
        t_plays = time.perf_counter() - t0
        play_rows(f"the {len(cells)} best elites of {run} on the perturbed twin:", list(plays.values()))
        play_rows(f"the {len(bench_cells)} best elites of {bench_run} (50 Hz + 20 ms) on it:", bench_plays)
        everything = [*plays.values(), *bench_plays]
        print(f"\n{speed_line(everything)}; {len(everything)} plays in {t_plays:.0f} s on {args.workers} workers")
        fig4 = figure_risk(run, plays, args.workers, bench_plays, list(plays.values()))
        fig4.commands = [*commands, f"modbot cells --run {run} --risk --hardware {HARDWARE} --top {len(cells)}"]
        figures = [
            missing(1, "tune", "modbot.tuning (branch i22-tune) is not in this tree"),
            missing(2, "calibrate --robot", "modbot calibrate --robot (branch i22-calib) is not in this tree"),
            missing(3, "next search transfers better", "--world on evolve (branch i22-world) is not in this tree"),
            fig4,
        ]
        print_table(figures)
    print(f"\nthe benchmark took {time.perf_counter() - t_start:.0f} s; {load_line()}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
