"""What reusing results saves, per algorithm on the shipped configs (full 22 s evaluations).

Each algorithm runs the same generations twice from the same seed, side by side in one
process (one generation of each in turn): "before" simulates every child (what modbot did before issue 13, when every
child counted as an evaluation) and "after" reuses the result of a child identical to a
robot already evaluated. Both runs are the same run (the same children, elites and
statistics: checked), so the difference is only what is simulated and how long it takes.

Printed per algorithm: children made, robots simulated, new (distinct) robots; simulations
and new robots per 1,000 counted evaluations (before, an evaluation is a child; after, it is
a simulation, i.e. a new robot); wall time per 1,000 new robots before and after.

    python benchmarks/search_throughput.py [--generations 10] [--workers 2]
"""

from __future__ import annotations

import argparse
import sqlite3
import tempfile
import time
from contextlib import ExitStack
from pathlib import Path

from modbot.config import resolve_config
from modbot.search.evaluators import make_evaluator
from modbot.search.runner import EvolutionRun
from modbot.storage import RunStore


def children_tables(path: Path) -> list[list[tuple[object, ...]]]:
    """The tables that must not depend on reuse (per-child results, population, elites)."""
    c = sqlite3.connect(path / "run.sqlite")
    try:
        return [
            c.execute("SELECT * FROM evaluations ORDER BY gen, idx").fetchall(),
            c.execute("SELECT * FROM population ORDER BY gen, m, j").fetchall(),
            c.execute("SELECT * FROM elites ORDER BY m, j, gen").fetchall(),
        ]
    finally:
        c.close()


def measure(algorithm: str, generations: int, workers: int, seed: int, root: Path) -> dict[str, object]:
    """Both runs advance one generation at a time, alternately, so a busy machine slows both alike."""
    cfg = resolve_config(algorithm)
    names = (("before", False), ("after", True))
    walls = {name: 0.0 for name, _ in names}
    with make_evaluator(workers) as evaluator, ExitStack() as stack:
        evaluator.evaluate([], cfg.eval_settings)
        runs = {}
        for name, reuse in names:
            path = root / f"{algorithm}-{name}"
            store = stack.enter_context(RunStore.create(path, algorithm=algorithm, seed=seed, config=cfg.to_dict()))
            runs[name] = EvolutionRun(cfg, seed, store, reuse=reuse)
        for _ in range(generations):
            for name, run in runs.items():
                t0 = time.perf_counter()
                run.step(evaluator)
                walls[name] += time.perf_counter() - t0
    out: dict[str, object] = {
        name: {"children": run.children, "simulated": run.evaluations, "new": len(run.cache), "wall": walls[name]}
        for name, run in runs.items()
    }
    out["identical"] = children_tables(root / f"{algorithm}-before") == children_tables(root / f"{algorithm}-after")
    return out


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--generations", type=int, default=10, help="generations per run (default 10)")
    ap.add_argument("--workers", type=int, default=2, help="local workers (default 2)")
    ap.add_argument("--seed", type=int, default=1)
    args = ap.parse_args()
    print(f"{args.generations} generations per run, shipped configs (22 s evaluations), {args.workers} workers")
    with tempfile.TemporaryDirectory() as tmp:
        for algorithm in ("ea", "nsga2", "map-elites"):
            r = measure(algorithm, args.generations, args.workers, args.seed, Path(tmp))
            b, a = r["before"], r["after"]
            assert isinstance(b, dict) and isinstance(a, dict)
            per_new = (1000 * b["wall"] / b["new"], 1000 * a["wall"] / a["new"])
            print(
                f"{algorithm:<11} {a['children']} children, {a['new']} new robots "
                f"({100 * (1 - a['new'] / a['children']):.1f}% clones); same run before/after: "
                f"{'yes' if r['identical'] else 'NO'}\n"
                f"{'':<11} simulations per 1,000 children:        before {1000:>5}   after "
                f"{1000 * a['simulated'] / a['children']:>5.0f}\n"
                f"{'':<11} new robots per 1,000 counted evals:    before {1000 * b['new'] / b['children']:>5.0f}   "
                f"after {1000 * a['new'] / a['simulated']:>5.0f}\n"
                f"{'':<11} wall time per 1,000 new robots:        before {per_new[0]:>5.1f} s "
                f"after {per_new[1]:>5.1f} s"
                f"  ({per_new[0] / per_new[1]:.2f}x; wall {b['wall']:.0f} s vs {a['wall']:.0f} s)"
            )


if __name__ == "__main__":
    main()
