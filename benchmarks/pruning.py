"""What pruning saves a robust MAP-Elites search (search/pruning.py), on the shipped evaluation.

The same robust search (K worlds of `bench-spread.yaml`, the lower-half statistic, the shipped
MAP-Elites config but for a first batch of 100) runs twice from the same seed for the same
generations, side by side in one process (one generation of each in turn, so a busy machine
slows both alike): "all K" simulates every new robot in all its worlds (`prune: false`),
"pruned" stops once a robot cannot beat its cell's elite. Both are the same run (the same
robots and map every generation: checked), so the difference is only what is simulated.

Printed per K: robots simulated, simulations, simulations a robot (also after the first
batch, whose cells are empty and so never pruned) and wall time, each run; then the pruned
run's simulations and wall time against the other's for the same robots.

    python benchmarks/pruning.py [--generations 12] [--robust 2,3] [--workers 2] [--seed 1] [--dask]

`--dask`: the workers are a Dask LocalCluster's (the `--cluster` backend), where a pruned
generation's K batches are K round trips through the scheduler.
"""

from __future__ import annotations

import argparse
import tempfile
import time
from contextlib import ExitStack
from dataclasses import dataclass, field
from pathlib import Path

from modbot.config import resolve_config
from modbot.search.evaluators import make_evaluator
from modbot.search.runner import EvolutionRun
from modbot.storage import RunStore

WORLDS = Path(__file__).resolve().parents[1] / "sim_models" / "worlds" / "bench-spread.yaml"


@dataclass
class Measured:
    """One run's counts after each generation, its wall time and its map after each generation."""

    wall: float = 0.0
    spent: list[int] = field(default_factory=list)
    robots: list[int] = field(default_factory=list)
    maps: list[list[tuple[tuple[int, int], float]]] = field(default_factory=list)

    def line(self, name: str) -> str:
        robots, spent = self.robots[-1], self.spent[-1]
        later = (spent - self.spent[0]) / max(1, robots - self.robots[0])
        return (
            f"  {name:<7} {robots:>5} robots, {spent:>6} simulations ({spent / robots:.2f} a robot; "
            f"{later:.2f} after the first batch), {self.wall:6.0f} s"
        )


def measure(k: int, generations: int, workers: int, seed: int, root: Path, cluster: str | None) -> dict[str, Measured]:
    """Both runs, one generation each in turn."""
    out = {"all K": Measured(), "pruned": Measured()}
    with make_evaluator(workers, cluster) as evaluator, ExitStack() as stack:
        runs = {}
        for name, prune in (("all K", False), ("pruned", True)):
            user = {"initial_population": 100, "evaluation": {"worlds": str(WORLDS), "robust": k, "prune": prune}}
            cfg = resolve_config("map-elites", user, {"evaluations": 10**6}, new_run=True)
            path = root / f"k{k}-{'pruned' if prune else 'all'}"
            store = stack.enter_context(RunStore.create(path, algorithm="map-elites", seed=seed, config=cfg.to_dict()))
            runs[name] = EvolutionRun(cfg, seed, store)
        evaluator.evaluate([], runs["all K"].config.eval_settings)  # the workers up before the clock starts
        for _ in range(generations):
            for name, run in runs.items():
                t0 = time.perf_counter()
                run.step(evaluator)
                m = out[name]
                m.wall += time.perf_counter() - t0
                m.spent.append(run.evaluations)
                m.robots.append(len(run.cache))
                m.maps.append(sorted((c, e.fitness) for c, e in run.repertoire.cells.items()))
    return out


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--generations", type=int, default=12, help="generations per run (default 12)")
    ap.add_argument("--robust", default="2,3", help="the K worlds a robot, comma-separated (default 2,3)")
    ap.add_argument("--workers", type=int, default=2, help="local workers (default 2)")
    ap.add_argument("--seed", type=int, default=1)
    ap.add_argument("--dask", action="store_true", help="the workers of a Dask LocalCluster (needs the dask extra)")
    args = ap.parse_args()
    print(
        f"map-elites, {args.generations} generations per run (a first batch of 100), K worlds of "
        f"{WORLDS.name}, lower-half, the shipped evaluation, {args.workers} "
        + ("workers of a Dask LocalCluster" if args.dask else "local workers")
    )
    with tempfile.TemporaryDirectory() as tmp, ExitStack() as stack:
        cluster = None
        if args.dask:
            from dask.distributed import LocalCluster

            local = LocalCluster(n_workers=args.workers, threads_per_worker=1, processes=True, dashboard_address=None)
            cluster = stack.enter_context(local).scheduler_address
        for k in (int(x) for x in args.robust.split(",")):
            r = measure(k, args.generations, args.workers, args.seed, Path(tmp), cluster)
            a, p = r["all K"], r["pruned"]
            print(f"K = {k}: the same run every generation: {'yes' if a.maps == p.maps else 'NO'}")
            print(a.line("all K"))
            print(p.line("pruned"))
            print(
                f"  pruned/all K for the same robots: simulations {p.spent[-1] / a.spent[-1]:.2f}x, "
                f"wall time {p.wall / a.wall:.2f}x"
            )


if __name__ == "__main__":
    main()
