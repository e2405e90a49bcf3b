"""Projected wall time and worker utilisation of a paper campaign on a cluster, runs one
after another vs several in flight, from costs measured here; and the model checked against
a real Dask LocalCluster with 2 workers on a small campaign.

Measured on this machine, side by side in one run:
  * the cost of a robot by size: random robots (realised sizes as the initial populations
    have them) simulated with the paper's 22 s evaluation, one at a time;
  * Dask's per-task overhead on a LocalCluster of 2 workers: the scheduler's time per task
    (no-op tasks: wall / tasks) and a worker's extra time per task (50 ms sleeping tasks);
  * the main process's time per generation of each algorithm (ask, keys, tell, repertoire,
    commit), by replaying a real run whose every result is already in its cache.

The model is a discrete-event simulation of modbot's scheduling: every generation of a run
submits its new robots (the clone shares of a paper run: 55 % EA, 73 % NSGA-II, 62 %
MAP-Elites, issue 13; about 5 % of an initial random batch) in tasks of
`modbot.search.evaluators.chunk_size` robots, largest first, to one first-in-first-out
queue; W workers take tasks as they free up, the scheduler hands out one task per its
overhead, and a run's next generation is submitted when its last task is back plus its
main-process time. Utilisation = simulation seconds / (W x wall).

    python benchmarks/campaign_scale.py [--runs 30] [--evaluations 100000] [--skip-check]
"""

from __future__ import annotations

import argparse
import heapq
import tempfile
import time
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from modbot.config import resolve_config
from modbot.config.schema import RunConfig
from modbot.genome.operators import random_genome
from modbot.search.campaign import Job, experiment_jobs
from modbot.search.concurrent import default_concurrency, run_jobs
from modbot.search.evaluators import DaskEvaluator, Evaluator, SerialEvaluator, chunk_size, dask_task_robots
from modbot.search.runner import EvolutionRun
from modbot.simulation.evaluate import EvalSettings, evaluate
from modbot.storage import RunStore

ALGORITHMS = ("ea", "nsga2", "map-elites")
#: Share of children identical to an evaluated robot over a paper run (issue 13's measurement).
CLONES = {"ea": 0.55, "nsga2": 0.73, "map-elites": 0.62}
#: Share of an initial random batch identical to another robot of it (one-module robots...).
RANDOM_DUPLICATES = 0.05


# ---- measurements ------------------------------------------------------------------------
def robot_costs(settings: EvalSettings, n: int, seed: int) -> np.ndarray:
    """Seconds of one core per robot for n random robots, sorted by realised size."""
    rng = np.random.default_rng(seed)
    out = []
    for _ in range(n):
        g = random_genome(rng)
        t0 = time.perf_counter()
        r = evaluate(g, settings)
        out.append((r.size, time.perf_counter() - t0))
    out.sort()
    return np.array([c for _, c in out])


def dask_overheads() -> tuple[float, float, float]:
    """On a 2-worker LocalCluster: (scheduler seconds per task, worker seconds per task,
    seconds a run waits per batch beyond its tasks: submitting and collecting a batch of
    32 no-op tasks the way DaskEvaluator does, map + as_completed + result)."""
    from dask.distributed import Client, LocalCluster, as_completed

    with (
        LocalCluster(n_workers=2, threads_per_worker=1, processes=True, dashboard_address=None) as cluster,
        Client(cluster) as client,
    ):
        client.gather(client.map(_noop, range(200), pure=False))  # warm up
        n = 2000
        t0 = time.perf_counter()
        client.gather(client.map(_noop, range(n), pure=False))
        sched = (time.perf_counter() - t0) / n
        n, nap = 200, 0.05
        t0 = time.perf_counter()
        client.gather(client.map(_sleep, [nap] * n, pure=False))
        worker = max(0.0, 2 * (time.perf_counter() - t0) / n - nap)
        reps = 20
        t0 = time.perf_counter()
        for _ in range(reps):
            for f in as_completed(client.map(_noop, range(32), pure=False)):
                f.result()
        batch = max(0.0, (time.perf_counter() - t0) / reps - 32 * sched)
    return sched, worker, batch


def _noop(x: object) -> object:
    return x


def _sleep(seconds: float) -> float:
    time.sleep(seconds)
    return seconds


def main_times(stores: Sequence[tuple[Path, RunConfig, int]], tmp: Path) -> dict[str, float]:
    """Main-process seconds per generation of each algorithm: each run replayed with its
    results already in the cache, so no robot is simulated and only the loop's own work is
    timed (ask, keys, tell, repertoire, commit)."""
    out: dict[str, list[float]] = {}
    for k, (path, cfg, seed) in enumerate(stores):
        with RunStore.open(path) as done:
            results, gens = done.results(), len(done.generations())
        with RunStore.create(tmp / f"replay-{k}", algorithm=cfg.algorithm, seed=seed, config=cfg.to_dict()) as s:
            run = EvolutionRun(cfg, seed, s)
            run.cache.load(results)
            t0 = time.perf_counter()
            for _ in range(gens):
                run.step(SerialEvaluator())
            assert run.evaluations == 0, "the replay simulated a robot: it is not the same run"
            out.setdefault(cfg.algorithm, []).append((time.perf_counter() - t0) / gens)
    return {a: float(np.mean(v)) for a, v in out.items()}


# ---- the model -----------------------------------------------------------------------------
@dataclass(frozen=True)
class Plan:
    """One run as the model sees it: its algorithm and robots simulated per generation."""

    algorithm: str
    simulated: tuple[int, ...]


def paper_plan(algorithm: str, evaluations: int, rng: np.random.Generator) -> Plan:
    """A run of the shipped config: full batches until ``evaluations`` robots were simulated."""
    cfg = resolve_config(algorithm)
    sims = [int(rng.binomial(cfg.initial_population, 1 - RANDOM_DUPLICATES))]
    while sum(sims) < evaluations:
        sims.append(int(rng.binomial(cfg.batch_size, 1 - CLONES[algorithm])))
    return Plan(algorithm, tuple(sims))


@dataclass(frozen=True)
class Outcome:
    wall: float
    utilisation: float


def simulate(
    plans: Sequence[Plan],
    workers: int,
    concurrent: int,
    costs: np.ndarray,
    main: dict[str, float],
    sched: float,
    worker_overhead: float,
    smallest_chunk: int,
    main_mode: str = "processes",
    batch_overhead: float = 0.0,
    seed: int = 0,
) -> Outcome:
    """Wall time and utilisation of the campaign under modbot's scheduling (module doc).

    ``main_mode`` says where a run's own work between batches runs: "processes" (each run
    in flight on a core of its own: modbot on a cluster), "threads" (all runs share one
    core, the GIL) or "shared" (on the workers' own cores: one machine, as in the check).
    """
    rng = np.random.default_rng(seed)
    free = [0.0] * workers  # when each worker (core) is next free
    sched_free = gil_free = busy = end = 0.0
    waiting = list(range(len(plans)))[::-1]
    gen = [0] * len(plans)
    events: list[tuple[float, int, int]] = []  # (time, 0 = main step due / 1 = batch submitted, run)
    for _ in range(min(concurrent, len(plans))):
        heapq.heappush(events, (0.0, 0, waiting.pop()))
    while events:
        t, kind, r = heapq.heappop(events)
        if kind == 0:  # the run selects, varies and commits, then submits its next batch
            cost = main[plans[r].algorithm]
            if main_mode == "threads":
                gil_free = max(t, gil_free) + cost
                ready = gil_free
            elif main_mode == "shared":
                ready = max(t, heapq.heappop(free)) + cost
                heapq.heappush(free, ready)
            else:
                ready = t + cost
            heapq.heappush(events, (ready, 1, r))
            continue
        n = plans[r].simulated[gen[r]]
        done = t
        if n:
            robot = np.sort(rng.choice(costs, n))[::-1]  # largest (slowest) first
            size = chunk_size(n, workers, smallest_chunk)
            for i in range(0, n, size):
                work = float(robot[i : i + size].sum())
                sched_free = max(t, sched_free) + sched
                start = max(heapq.heappop(free), sched_free)
                finish = start + work + worker_overhead
                heapq.heappush(free, finish)
                busy += work
                done = max(done, finish)
        done += batch_overhead if n else 0.0
        gen[r] += 1
        if gen[r] < len(plans[r].simulated):
            heapq.heappush(events, (done, 0, r))
        else:
            end = max(end, done)
            if waiting:
                heapq.heappush(events, (done, 0, waiting.pop()))
    return Outcome(end, busy / (workers * end))


class _Size(Evaluator):
    """What default_concurrency reads of a cluster: its workers and robots per task."""

    concurrent = True

    def __init__(self, workers: int) -> None:
        self.workers = workers

    @property
    def task_robots(self) -> int:
        return dask_task_robots(self.workers)

    def evaluate(self, genomes, settings, on_done=None):  # type: ignore[no-untyped-def]
        raise AssertionError("the model does not evaluate")


# ---- the check on a real LocalCluster --------------------------------------------------------
def campaign_jobs(root: Path, evaluations: int, user: dict[str, object]) -> list[Job]:
    """A small experiment: 2 repetitions of each algorithm, as `modbot experiment` lays it out."""
    return experiment_jobs(root, user, list(ALGORITHMS), 2, 3, evaluations)


def real_campaign(root: Path, evaluations: int, user: dict[str, object], k: int, evaluator: Evaluator) -> float:
    jobs = campaign_jobs(root, evaluations, user)
    t0 = time.perf_counter()
    run_jobs(jobs, evaluator, k, lambda event: None)
    return time.perf_counter() - t0


def check(sched: float, worker_overhead: float, batch: float, evaluations: int) -> None:
    user: dict[str, object] = {
        "evaluation": {"warmup": 0.5, "duration": 2.5},
        "map-elites": {"initial_population": 200},
    }
    settings = resolve_config("ea", {"evaluation": {"warmup": 0.5, "duration": 2.5}}).eval_settings
    costs = robot_costs(settings, 120, seed=11)
    print(
        f"\ncheck: 3 algorithms x 2 runs x {evaluations} evaluations (3 s evaluations, MAP-Elites initial 200) "
        f"on a Dask LocalCluster, 2 workers; mean robot {1e3 * costs.mean():.1f} ms"
    )
    with tempfile.TemporaryDirectory() as tmp, DaskEvaluator("local", 2) as evaluator:
        evaluator.evaluate([random_genome(np.random.default_rng(0))], settings)  # warm up
        k_default = default_concurrency(evaluator, campaign_jobs(Path(tmp), evaluations, user))
        measured: dict[int, float] = {}
        effective: list[float] = []
        rng = np.random.default_rng(5)
        calibration = [random_genome(rng) for _ in range(64)]
        for rep in range(2):  # interleaved, best of two: the machine may be shared
            for k in (1, 2, 3):
                t0 = time.perf_counter()  # a robot's cost on these workers, just now
                evaluator.evaluate(calibration, settings)
                effective.append(2 * (time.perf_counter() - t0) / len(calibration))
                wall = real_campaign(Path(tmp) / f"k{k}-{rep}", evaluations, user, k, evaluator)
                measured[k] = min(wall, measured.get(k, wall))
        jobs = campaign_jobs(Path(tmp) / "k1-0", evaluations, user)
        plans = []
        for job in jobs:
            with RunStore.open(job.out) as s:
                plans.append(Plan(job.config.algorithm, tuple(int(x) for x in s.generation_arrays().simulated)))
        main = main_times([(j.out, j.config, j.seed) for j in jobs], Path(tmp))
    print("  main process per generation: " + ", ".join(f"{a} {1e3 * t:.0f} ms" for a, t in main.items()))
    # the cost distribution's shape from single robots, its scale from the cluster's own
    # throughput measured between the campaigns (which includes the per-task overhead)
    costs = costs * (float(np.median(effective)) / costs.mean())
    print(f"  robot cost on the cluster's workers between the campaigns: {1e3 * costs.mean():.1f} ms")
    smallest = dask_task_robots(2)
    for k in (1, 2, 3):
        # one 2-core machine: the runs' own work takes turns with the workers on its cores
        model = simulate(plans, 2, k, costs, main, sched, 0.0, smallest, "shared", batch)
        tag = " (default)" if k == k_default else ""
        print(
            f"  {k} run(s) in flight{tag:<10}: measured {measured[k]:6.1f} s, model {model.wall:6.1f} s "
            f"({100 * (model.wall / measured[k] - 1):+.0f} %), model utilisation {100 * model.utilisation:.0f} %"
        )


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--runs", type=int, default=30, help="repetitions per algorithm (default 30)")
    ap.add_argument("--evaluations", type=int, default=100_000, help="budget of each run (default 100000)")
    ap.add_argument("--robots", type=int, default=80, help="random robots timed for the cost distribution")
    ap.add_argument("--check-evaluations", type=int, default=600, help="budget of each run of the check")
    ap.add_argument("--skip-check", action="store_true", help="model only, no real LocalCluster campaign")
    ap.add_argument("--concurrency", default="", help="more runs-in-flight counts to model, e.g. 4,8,16")
    ap.add_argument("--check-only", action="store_true", help="only the check on a real LocalCluster")
    args = ap.parse_args()

    sched, worker_overhead, batch = dask_overheads()
    print(
        f"Dask LocalCluster (2 workers): scheduler {1e3 * sched:.2f} ms per task "
        f"({1 / sched:.0f} tasks/s), worker overhead {1e3 * worker_overhead:.2f} ms per task, "
        f"{1e3 * batch:.0f} ms per batch to submit and collect"
    )
    if args.check_only:
        check(sched, worker_overhead, batch, args.check_evaluations)
        return
    costs = robot_costs(EvalSettings(), args.robots, seed=7)
    print(
        f"robot cost (22 s evaluation, {args.robots} random robots): mean {1e3 * costs.mean():.0f} ms, "
        f"median {1e3 * np.median(costs):.0f} ms, largest {1e3 * costs.max():.0f} ms"
    )
    # main-process time per generation at the paper's batch sizes (measured on short runs)
    with tempfile.TemporaryDirectory() as tmp:
        short = []
        for a in ALGORITHMS:
            cfg = resolve_config(a, {"evaluations": 1200, "evaluation": {"warmup": 0.1, "duration": 0.2}})
            path = Path(tmp) / a
            with RunStore.create(path, algorithm=a, seed=1, config=cfg.to_dict()) as s:
                EvolutionRun(cfg, 1, s).run(SerialEvaluator())
            short.append((path, cfg, 1))
        main = main_times(short, Path(tmp))
    print("main process per generation (batch 200): " + ", ".join(f"{a} {1e3 * t:.0f} ms" for a, t in main.items()))

    rng = np.random.default_rng(0)
    plans = [paper_plan(a, args.evaluations, rng) for _ in range(args.runs) for a in ALGORITHMS]
    work = sum(sum(p.simulated) for p in plans) * costs.mean()
    print(
        f"\npaper campaign: 3 algorithms x {args.runs} runs x {args.evaluations} evaluations = "
        f"{work / 3600:.0f} core-hours of simulation; "
        + ", ".join(
            f"{a} {np.mean([len(p.simulated) for p in plans if p.algorithm == a]):.0f} generations" for a in ALGORITHMS
        )
    )
    fake_jobs = [Job(Path("."), resolve_config(p.algorithm), 0, "") for p in plans]
    extra = [int(k) for k in args.concurrency.split(",") if k]
    for w in (64, 256):
        smallest = dask_task_robots(w)
        k_default = default_concurrency(_Size(w), fake_jobs)
        print(
            f"  {w} workers (tasks of at least {smallest} robot(s)); "
            f"all simulation spread evenly: {work / w / 3600:.2f} h"
        )
        rows = [("one run at a time", 1, "processes"), (f"{k_default} in flight (default)", k_default, "processes")]
        rows.append((f"{k_default} in flight as threads", k_default, "threads"))
        rows += [(f"{k} in flight", k, "processes") for k in extra]
        rows += [(f"{k} in flight as threads", k, "threads") for k in extra]
        for label, k, mode in rows:
            o = simulate(plans, w, k, costs, main, sched, worker_overhead, smallest, mode, batch)
            print(f"    {label:<28} utilisation {100 * o.utilisation:5.1f} %   wall {o.wall / 3600:6.2f} h")
    if not args.skip_check:
        check(sched, worker_overhead, batch, args.check_evaluations)


if __name__ == "__main__":
    main()
