"""`modbot evolve`: one run of EA, NSGA-II or MAP-Elites into a run store, resumable and
extensible (`--resume --evaluations N` with a larger N continues a finished run).

The arguments become an `EvolveRequest` and `modbot.search.evolve.evolve` runs it (as
`modbot.evolve` and `Run.resume` do); this module shows its progress and prints its end."""

from __future__ import annotations

import argparse
import sys
from pathlib import Path
from typing import TYPE_CHECKING

from modbot.cli import bench_args
from modbot.cli.lines import warn
from modbot.cli.log_lines import LogLines
from modbot.cli.parsing import ALGORITHM_CHOICES
from modbot.cli.servo_args import add_servo_profile_argument
from modbot.cli.world_args import add_world_argument, add_worlds_arguments
from modbot.errors import ConfigError, counted

if TYPE_CHECKING:  # the run's modules load when a run starts, not for --help
    from modbot.analysis.run_stream import RunStream
    from modbot.search.backend import Backend
    from modbot.search.request import EvolveRequest
    from modbot.search.runner import EvaluationProgress, EvolutionRun, Progress, RunSummary


def backend_from_args(args: argparse.Namespace) -> Backend:
    """--workers, --cluster and --cluster-security as the request's backend (checked)."""
    from modbot.search.backend import Backend

    return Backend(workers=args.workers, cluster=args.cluster, cluster_security=args.cluster_security)


def request_from_args(args: argparse.Namespace) -> EvolveRequest:
    """The run the arguments ask for (every number checked; nothing read or created yet)."""
    from modbot.search.request import EvolveRequest

    backend = backend_from_args(args)
    if args.rerun is not None:  # an unwritable --rerun is a warning (the run matters more), but a
        from modbot.userfiles import refuse_special  # link, device or FIFO is refused before anything starts

        refuse_special(args.rerun, "live view", ConfigError)
    return EvolveRequest(
        algorithm=args.algorithm,
        config=args.config,
        evaluations=args.evaluations,
        seed=args.seed,
        out=args.out,
        resume=args.resume,
        servo_profile=args.servo_profile,
        world=args.world,
        worlds=args.worlds,
        robust=args.robust,
        recheck=args.recheck,
        prune=args.prune,
        backend=backend,
    )


class _ProgressBar:
    """Progress over the budget of simulations: on a terminal a tqdm bar advancing per
    finished simulation, with the generation, best fitness, coverage, QD-score, share of
    children reused and the ETA; into a log (stderr not a terminal: a cluster job, `2> log`)
    one plain line per generation, at most one every 30 s (`LogLines`)."""

    def __init__(self, budget: int, done: int, enabled: bool, lines: LogLines | None = None) -> None:
        from tqdm import tqdm

        self.lines = lines or LogLines(enabled)
        self.budget = budget
        if self.lines.log:  # a log hears at once that the run is under way, not after a first generation
            print(f"{done}/{budget} simulations: started", file=sys.stderr, flush=True)
        self.bar = tqdm(
            total=budget,
            initial=done,
            unit="eval",
            disable=not self.lines.bars,
            dynamic_ncols=True,
            file=sys.stderr,
            smoothing=0.1,
        )
        self.children = 0
        self.reused = 0

    def _advance(self, evaluations: int) -> None:
        if evaluations > (self.bar.total or 0):  # the last generation overshoots the budget
            self.bar.total = evaluations
        self.bar.update(evaluations - self.bar.n)

    def evaluation(self, p: EvaluationProgress) -> None:
        """One or more simulations finished: the bar moves; a log gets a line when one is due,
        so a long generation (MAP-Elites' initial batch of 1,000 robots) is not silent."""
        self._advance(p.evaluations)
        elapsed = self.lines.due()
        if elapsed is not None:
            print(
                f"{p.evaluations}/{self.budget} simulations after {elapsed:.0f} s: gen {p.gen} "
                f"{p.done}/{p.simulating} simulated",
                file=sys.stderr,
                flush=True,
            )

    def __call__(self, p: Progress) -> None:
        """A generation was committed."""
        self.children += p.simulated + p.reused
        self.reused += p.reused
        best = "-" if p.best is None else f"{p.best:.3f}"
        share = f" reused {100 * self.reused / self.children:.0f}%" if self.children else ""
        status = f"gen {p.gen} best {best} m cov {100 * p.coverage:.1f}% QD {p.qd_score:.2f}{share}"
        self.bar.set_postfix_str(status, refresh=False)
        self._advance(p.evaluations)
        elapsed = self.lines.due()
        if elapsed is not None:
            print(
                f"{p.evaluations}/{self.budget} simulations after {elapsed:.0f} s: {status}",
                file=sys.stderr,
                flush=True,
            )

    def close(self) -> None:
        self.bar.close()


def print_summary(summary: RunSummary, out: Path, algorithm: str, seed: int, worlds: int = 0) -> None:
    """The run's end; `worlds`: the K worlds of a robust run (an evaluation is then one of a
    robot's K simulations, fewer where pruning dropped it)."""
    best = "none valid" if summary.best is None else f"{summary.best:.4f} m"
    robots = summary.children - summary.reused
    simulated = f"{robots} robots in up to {worlds} worlds each" if worlds else "robots simulated"
    print(
        f"{algorithm} seed {seed}: {summary.evaluations} evaluations ({simulated}) in "
        f"{counted(summary.generations, 'generation')}; {summary.reused} of "
        f"{counted(summary.children, 'child', 'children')} reused a result"
    )
    print(
        f"  best fitness {best}, coverage {100 * summary.coverage:.1f}% ({summary.filled} cells), "
        f"QD-score {summary.qd_score:.3f}"
    )
    if summary.stopped_early:
        print(f"  stopped early: {summary.stopped_early}")
    if summary.recheck is not None:
        print(f"  rechecked {summary.recheck.summary()}")
    print(f"  run stored in {out}  (see it with: modbot show {out})")


def _evolve(args: argparse.Namespace) -> int:
    from modbot.events import Events
    from modbot.search.evolve import RunHooks, evolve
    from modbot.search.stops import RunStalledError

    request = request_from_args(args)
    display = _RunDisplay(args)
    hooks = RunHooks(Events(info=_stderr, warning=warn), display.start, display.generation, display.evaluation)
    try:
        outcome = evolve(request, hooks)
    finally:
        display.close()
    if outcome.already_finished:
        print(
            f"{outcome.out} is already finished ({outcome.summary.evaluations} of "
            f"{outcome.config.evaluations} evaluations); nothing to do"
        )
        return 0
    print_summary(
        outcome.summary, outcome.out, outcome.config.algorithm, outcome.seed, outcome.config.evaluation.robust_count
    )
    if outcome.stalled:
        raise RunStalledError(f"{outcome.summary.stop_reason}; the run is kept in {outcome.out}")
    return 0


def _stderr(line: str) -> None:
    print(line, file=sys.stderr)


class _RunDisplay:
    """What `modbot evolve` shows while a run goes: the progress bar, and the Rerun live
    view of `--rerun FILE.rrd` / `--spawn`; both start when the run does."""

    def __init__(self, args: argparse.Namespace) -> None:
        self.args = args
        self.bar: _ProgressBar | None = None
        self.live: RunStream | None = None

    def start(self, run: EvolutionRun) -> None:
        args = self.args
        if args.rerun is not None or args.spawn:
            from modbot.analysis.run_stream import RunStream

            self.live = RunStream(run.repertoire, run.store, path=args.rerun, spawn=args.spawn)
            for warning in self.live.warnings:
                warn(warning)
        self.bar = _ProgressBar(run.config.evaluations, run.evaluations, not args.quiet)

    def generation(self, p: Progress) -> None:
        if self.bar is not None:
            self.bar(p)
        if self.live is not None:
            self.live(p)

    def evaluation(self, p: EvaluationProgress) -> None:
        if self.bar is not None:
            self.bar.evaluation(p)

    def close(self) -> None:
        if self.bar is not None:
            self.bar.close()
        if self.live is not None:
            self.live.close()


def add_backend_arguments(p: argparse.ArgumentParser) -> None:
    p.add_argument("--workers", type=int, default=None, help="worker processes, 1..1024 (default: one per core)")
    p.add_argument(
        "--cluster",
        default=None,
        metavar="ADDRESS",
        help="evaluate on a Dask cluster: tcp://HOST:8786 or tls://HOST:8786, or 'local' for a LocalCluster "
        "(default: a local process pool). Anyone who can reach a scheduler can run code on its workers: "
        "trusted networks only, see docs/search.md",
    )
    p.add_argument(
        "--cluster-security",
        type=Path,
        default=None,
        metavar="FILE",
        help="YAML naming the cluster's TLS files (tls_ca_file, tls_client_cert, tls_client_key; see "
        "docs/search.md); encryption and client certificates are then required (default: Dask's own "
        "configuration)",
    )


def register(sub: argparse._SubParsersAction[argparse.ArgumentParser]) -> None:
    p = sub.add_parser(
        "evolve",
        help="evolve robots with EA, NSGA-II or MAP-Elites",
        description="One run of one algorithm into a run folder (run.sqlite: every generation, every "
        "evaluation, the repertoire, a checkpoint). The configuration is the algorithm's defaults (the "
        "paper's Table III; print them with `modbot config show ALGORITHM`) with --config and "
        "--evaluations on top. Ctrl-C or a kill keeps every committed generation: continue with "
        "--resume --out DIR, which ends exactly where an uninterrupted run would.",
    )
    p.add_argument("--algorithm", choices=ALGORITHM_CHOICES, default=None, help=ALGORITHM_HELP)
    p.add_argument(
        "--config", type=Path, default=None, help="YAML config (overrides the algorithm's defaults; default: none)"
    )
    p.add_argument(
        "--evaluations",
        type=int,
        default=None,
        help="budget of simulations; a child identical to an evaluated robot reuses its result and is not "
        "counted. A generation is evaluated whole, so the last one may go past N; MAP-Elites' first generation "
        "is its initial population of 1000 random robots, so with --evaluations 300 it simulates about 1,000 "
        "(default: the config's, the paper's 100000, hours on a few cores). With --resume, a larger N extends "
        "the run",
    )
    p.add_argument(
        "--seed", type=bench_args.seed, default=None, help="random seed, 0..2**32-1 (default: drawn and stored)"
    )
    p.add_argument("--out", type=Path, default=None, help="run folder (default: a new folder under ./runs/)")
    p.add_argument("--resume", action="store_true", help="continue the run in --out (default: start a new run)")
    p.add_argument("--quiet", action="store_true", help="no progress bar")
    add_servo_profile_argument(p, default="the config's evaluation.servo_profile, else the shipped servo")
    add_world_argument(p, default="the config's evaluation.world, else the shipped physics")
    add_worlds_arguments(p)
    add_backend_arguments(p)
    p.add_argument(
        "--rerun",
        type=Path,
        default=None,
        metavar="FILE.rrd",
        help="also record a live view of the run to this Rerun file: per generation max and mean fitness, "
        "coverage, QD-score and the repertoire heatmap (default: none)",
    )
    p.add_argument("--spawn", action="store_true", help="stream that live view to a Rerun viewer (started if needed)")
    p.set_defaults(func=_evolve)


ALGORITHM_HELP = (
    "ea (single-objective EA), nsga2 (NSGA-II with module-count diversity), map-elites (MAP-Elites over "
    "the (m, j) grid) (default: the 'algorithm' key of --config)"
)
