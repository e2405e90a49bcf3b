"""A small MAP-Elites run from Python, then its best robot: the README's quick start with
the API instead of the commands.

    python examples/evolve_and_pick.py --evaluations 2000 --out runs/example

It evolves into --out (a new folder), prints the run's progress per generation, its filled
cells and the best elite's fitness, re-simulates that elite (the same number, to the digit),
writes the run's tables (--out/tables/*.csv) and the best robot's build folder.
"""

from __future__ import annotations

import argparse
from pathlib import Path

import modbot


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--evaluations", type=int, default=2000, help="budget of simulations (default 2000)")
    parser.add_argument("--seed", type=int, default=1)
    parser.add_argument("--out", type=Path, default=Path("runs/example"), help="a new run folder")
    parser.add_argument("--workers", type=int, default=None, help="processes (default: one per core)")
    parser.add_argument(
        "--seconds", type=float, default=None, help="simulated seconds per robot (default: the paper's 20)"
    )
    parser.add_argument(
        "--population",
        type=int,
        default=None,
        help="random robots first and children per generation (default: the paper's 1000 and 200)",
    )
    args = parser.parse_args()

    config: dict[str, object] = {}
    if args.seconds is not None:
        config["evaluation"] = {"warmup": 0.2, "duration": args.seconds}
    if args.population is not None:
        config["initial_population"] = config["batch_size"] = args.population
    run = modbot.evolve(
        "map-elites",
        evaluations=args.evaluations,
        seed=args.seed,
        out=args.out,
        workers=args.workers,
        config=config,
        on_generation=lambda p: print(f"generation {p.gen}: {p.evaluations} simulations, QD-score {p.qd_score:.3f}"),
    )
    print(f"{run.path}: {run.status}, {len(run.cells())} cells filled")
    best = run.best()
    if best is None:
        print("no valid robot yet: give it a larger budget")
        return
    robot = run.robot(best)
    again = robot.evaluate()
    print(f"best cell {best}: fitness {robot.recorded_fitness:.4f} m in the run, {again.fitness:.4f} m again")
    tables = run.export(run.path / "tables")
    print("tables:", ", ".join(str(p) for p in tables))
    built = robot.assemble(run.path / "best", steps=False)
    print(f"build folder: {built.guide_file} and {built.robot_file}")


if __name__ == "__main__":
    main()
