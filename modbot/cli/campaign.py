"""`modbot experiment` (repetitions of several algorithms) and `modbot sweep` (Table I)."""

from __future__ import annotations

import argparse
import csv
import sys
from pathlib import Path
from typing import TYPE_CHECKING, Any

from modbot.cli.evolve import add_backend_arguments, run_with_signals
from modbot.cli.servo_args import add_servo_profile_argument

if TYPE_CHECKING:  # the search stack loads when a campaign starts, not for --help
    from modbot.search.campaign import Job
    from modbot.search.evaluators import Evaluator


def run_jobs(jobs: list[Job], evaluator: Evaluator, progress: bool) -> None:
    """Run every job in order, skipping finished ones and resuming unfinished ones."""
    from modbot.search.campaign import open_job
    from modbot.search.runner import EvolutionRun
    from modbot.storage import FINISHED

    for k, job in enumerate(jobs, 1):
        with open_job(job) as store:
            if store.status == FINISHED:
                print(f"[{k}/{len(jobs)}] {job.label}: finished, skipped", file=sys.stderr)
                continue
            run = EvolutionRun(job.config, job.seed, store)
            state = f"resuming after generation {run.resumed_from}" if run.resumed_from is not None else "starting"
            print(f"[{k}/{len(jobs)}] {job.label}: {state} (seed {job.seed}) -> {job.out}", file=sys.stderr)
            summary = run_with_signals(run, evaluator, progress)
        best = "-" if summary.best is None else f"{summary.best:.4f}"
        print(
            f"[{k}/{len(jobs)}] {job.label}: best {best} m, coverage {100 * summary.coverage:.1f}%, "
            f"QD-score {summary.qd_score:.3f}"
        )


def user_config(args: argparse.Namespace) -> dict[str, Any]:
    """--config's mapping, with --servo-profile as its evaluation.servo_profile."""
    from modbot.config.schema import read_config_file

    user = read_config_file(args.config) if args.config else {}
    evaluation = user.get("evaluation", {})
    if args.servo_profile is not None and isinstance(evaluation, dict):
        user = {**user, "evaluation": {**evaluation, "servo_profile": str(args.servo_profile)}}
    return user


def _experiment(args: argparse.Namespace) -> int:
    from modbot.search.campaign import check_manifest, experiment_jobs, parse_algorithms
    from modbot.search.evaluators import make_evaluator

    user = user_config(args)
    algorithms = parse_algorithms(args.algorithms)
    jobs = experiment_jobs(args.out, user, algorithms, args.repetitions, args.seed, args.evaluations)
    check_manifest(
        args.out,
        {
            "kind": "experiment",
            "algorithms": algorithms,
            "repetitions": args.repetitions,
            "seed": args.seed,
            "configs": {j.config.algorithm: j.config.to_dict() for j in jobs},
        },
    )
    with make_evaluator(args.workers, args.cluster) as evaluator:
        run_jobs(jobs, evaluator, not args.quiet)
    print(f"experiment complete: {len(jobs)} runs in {args.out}  (analyse with: modbot report {args.out} --out report)")
    return 0


def _sweep(args: argparse.Namespace) -> int:
    from modbot.search.campaign import SWEEP_GRID, check_manifest, parse_algorithms, rank_sweep, sweep_jobs
    from modbot.search.evaluators import make_evaluator

    user = user_config(args)
    algorithms = parse_algorithms(args.algorithms)
    jobs = sweep_jobs(args.out, user, algorithms, args.seed, args.evaluations)
    check_manifest(
        args.out,
        {
            "kind": "sweep",
            "algorithms": algorithms,
            "seed": args.seed,
            "configs": {j.label: j.config.to_dict() for j in jobs},
        },
    )
    with make_evaluator(args.workers, args.cluster) as evaluator:
        run_jobs(jobs, evaluator, not args.quiet)
    rows = rank_sweep(jobs)
    csv_path = args.out / "sweep.csv"
    fields = ["algorithm", "rank", *SWEEP_GRID, "max_fitness", "qd_score", "coverage", "run"]
    with csv_path.open("w", newline="") as fh:
        writer = csv.DictWriter(fh, fieldnames=fields)
        writer.writeheader()
        writer.writerows(rows)
    print(f"{'algorithm':<11} {'rank':>4} {'morph':>6} {'cross':>6} {'ctrl':>6} {'sigma':>6} {'max fit':>9} {'QD':>8}")
    for r in rows:
        fit = "-" if r["max_fitness"] is None else f"{r['max_fitness']:.4f}"
        qd = "-" if r["qd_score"] is None else f"{r['qd_score']:.3f}"
        print(
            f"{r['algorithm']:<11} {r['rank']:>4} {r['morphological_mutation']:>6g} {r['crossover']:>6g} "
            f"{r['controller_mutation']:>6g} {r['controller_sigma']:>6g} {fit:>9} {qd:>8}"
        )
    print(f"ranking saved to {csv_path}")
    return 0


def _common(p: argparse.ArgumentParser) -> None:
    p.add_argument(
        "--config",
        type=Path,
        default=None,
        help="YAML: shared keys, plus optional sections named ea / nsga2 / map-elites (default: none)",
    )
    p.add_argument(
        "--algorithms", default="ea,nsga2,map-elites", help="comma-separated algorithms (default: all three)"
    )
    p.add_argument(
        "--evaluations", type=int, default=None, help="evaluation budget of every run (default: the config's)"
    )
    p.add_argument("--seed", type=int, default=0, help="master seed; run seeds derive from it (default 0)")
    p.add_argument("--out", type=Path, required=True, help="campaign folder (one run folder per run inside)")
    p.add_argument("--quiet", action="store_true", help="no progress bars")
    add_servo_profile_argument(p, default="the config's evaluation.servo_profile, else the shipped servo")
    add_backend_arguments(p)


def register(sub: argparse._SubParsersAction[argparse.ArgumentParser]) -> None:
    p = sub.add_parser(
        "experiment",
        help="run every repetition of every algorithm (resumable)",
        description="The paper's experiment: --repetitions runs of each algorithm, each with its own seed "
        "derived from --seed, into OUT/<algorithm>/rep-NN/ (one run folder each, as `modbot evolve` "
        "writes). Run the same command again to resume: finished runs are skipped, unfinished ones "
        "continue. Analyse the result with `modbot report OUT --out REPORT`.",
    )
    _common(p)
    p.add_argument("--repetitions", type=int, default=30, help="runs per algorithm (default 30)")
    p.set_defaults(func=_experiment)
    p = sub.add_parser(
        "sweep",
        help="Table I parameter search: 81 settings per algorithm, ranked",
        description="The paper's Table I parameter search. For each algorithm it runs one run per "
        "combination of morphological mutation, crossover and controller mutation in {0.05, 0.1, 0.2} "
        "and controller sigma in {0.01, 0.05, 0.1} (3^4 = 81 settings), all with the algorithm's seed, "
        "into OUT/<algorithm>/<setting>/. Then it ranks the settings of each algorithm by final max "
        "fitness (ties: QD-score), prints the ranking and writes it to OUT/sweep.csv. Resumable like "
        "`experiment`.",
    )
    _common(p)
    p.set_defaults(func=_sweep)
