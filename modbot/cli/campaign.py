"""`modbot experiment` (repetitions of several algorithms) and `modbot sweep` (Table I).

The arguments become an `ExperimentRequest` / `SweepRequest` that `modbot.search.experiment`
runs (as `modbot.experiment` does); this module shows the campaign's progress and its end."""

from __future__ import annotations

import argparse
import sys
import threading
from collections.abc import Callable, Sequence
from pathlib import Path
from typing import TYPE_CHECKING, Any, TypeVar

from modbot.cli import bench_args
from modbot.cli.evolve import add_backend_arguments, backend_from_args
from modbot.cli.lines import warn
from modbot.cli.log_lines import LogLines
from modbot.cli.servo_args import add_servo_profile_argument
from modbot.cli.world_args import add_world_argument, add_worlds_arguments

if TYPE_CHECKING:  # the search stack loads when a campaign starts, not for --help
    from tqdm import tqdm

    from modbot.search.campaign import Job
    from modbot.search.concurrent import Event
    from modbot.search.experiment import CampaignHooks, CampaignOutcome

_Outcome = TypeVar("_Outcome", bound="CampaignOutcome")


class CampaignDisplay:
    """The progress of a campaign: on a terminal one bar for the whole campaign (simulations
    of every run against the sum of their budgets, with the campaign's ETA) and one bar per
    active run; into a log (stderr not a terminal) a plain campaign line at most every 30 s
    (`LogLines`) instead of bar redraws. The runs' start and end lines are printed either way.

    Called from the runs' threads; one lock keeps the bars consistent.
    """

    def __init__(self, jobs: Sequence[Job], enabled: bool, slots: int, lines: LogLines | None = None) -> None:
        from tqdm import tqdm

        self._tqdm = tqdm
        self.jobs = jobs
        self.lines = lines or LogLines(enabled)
        self.enabled = self.lines.bars
        self.budget = sum(j.config.evaluations for j in jobs)
        self.lock = threading.Lock()
        self.n = len(jobs)
        self.done: dict[int, int] = {}  # simulations counted per run (past its budget too)
        self.finished = 0
        self.bars: dict[int, tqdm] = {}
        self.free = list(range(1, slots + 1))
        self.total = tqdm(
            total=self.budget,
            unit="eval",
            desc="campaign",
            disable=not self.enabled,
            dynamic_ncols=True,
            file=sys.stderr,
            smoothing=0.05,
            position=0,
        )

    def _tag(self, index: int) -> str:
        return f"[{index + 1}/{self.n}] {self.jobs[index].label}"

    def _expected(self) -> int:
        """Simulations the campaign will have made: every run's budget, or what it has already
        simulated past it (a generation is finished whole, so the last one overshoots)."""
        return sum(max(j.config.evaluations, self.done.get(i, 0)) for i, j in enumerate(self.jobs))

    def _count(self, index: int, evaluations: int) -> None:
        self.done[index] = max(evaluations, self.done.get(index, 0))
        self.total.total = self._expected()
        self.total.update(sum(self.done.values()) - self.total.n)
        state = f"{len(self.bars)} running, {self.finished}/{self.n} done"
        self.total.set_postfix_str(state, refresh=False)
        elapsed = self.lines.due()
        if elapsed is not None:
            self._say(
                f"campaign: {sum(self.done.values())}/{self._expected()} simulations after {elapsed:.0f} s, {state}"
            )

    def _say(self, line: str, err: bool = True) -> None:
        self._tqdm.write(line, file=sys.stderr if err else sys.stdout)

    def __call__(self, event: Event) -> None:
        from modbot.search.concurrent import JobEnded, JobEvaluated, JobGeneration, JobSkipped, JobStarted

        with self.lock:
            i = event.index
            if isinstance(event, JobSkipped):
                self.finished += 1
                self._count(i, event.job.config.evaluations)
                self._say(f"{self._tag(i)}: {event.status}, skipped")
            elif isinstance(event, JobStarted):
                job = event.job
                state = "starting" if event.resumed_from is None else f"resuming after generation {event.resumed_from}"
                self._say(f"{self._tag(i)}: {state} (seed {job.seed}) -> {job.out}")
                self.bars[i] = self._tqdm(
                    total=max(job.config.evaluations, event.evaluations),
                    initial=event.evaluations,
                    unit="eval",
                    desc=job.label,
                    disable=not self.enabled,
                    dynamic_ncols=True,
                    file=sys.stderr,
                    position=self.free.pop(0) if self.free else None,
                    leave=False,
                )
                self._count(i, event.evaluations)
            elif isinstance(event, JobEvaluated):
                self._advance(i, event.progress.evaluations)
            elif isinstance(event, JobGeneration):
                p = event.progress
                best = "-" if p.best is None else f"{p.best:.3f}"
                if i in self.bars:
                    self.bars[i].set_postfix_str(f"gen {p.gen} best {best} m QD {p.qd_score:.2f}", refresh=False)
                self._advance(i, p.evaluations)
            elif isinstance(event, JobEnded):
                self._end(i, event)

    def _advance(self, i: int, evaluations: int) -> None:
        bar = self.bars.get(i)
        if bar is not None:
            if evaluations > (bar.total or 0):  # the last generation overshoots the budget
                bar.total = evaluations
            bar.update(evaluations - bar.n)
        self._count(i, evaluations)

    def _end(self, i: int, event: Event) -> None:
        from modbot.search.concurrent import JobEnded

        assert isinstance(event, JobEnded)
        s = event.summary
        bar = self.bars.pop(i, None)
        if bar is not None:
            if bar.pos:
                self.free.append(abs(bar.pos))
            bar.close()
        if s.status == "running":  # stopped from outside; it resumes on restart
            return
        self.finished += 1
        self._count(i, s.evaluations)
        best = "-" if s.best is None else f"{s.best:.4f}"
        self._say(
            f"{self._tag(i)}: best {best} m, coverage {100 * s.coverage:.1f}%, QD-score {s.qd_score:.3f}, "
            f"{s.evaluations} evaluations, {s.reused} of {s.children} children reused",
            err=False,
        )
        if s.recheck is not None:
            self._say(f"{self._tag(i)}: rechecked {s.recheck.summary(1)}", err=False)
        if s.stalled:
            self._say(f"{self._tag(i)}: stopped: {s.stop_reason}")

    def close(self) -> None:
        with self.lock:
            for bar in self.bars.values():
                bar.close()
            self.bars.clear()
            self.total.close()


def _request_fields(args: argparse.Namespace) -> dict[str, Any]:
    """What `experiment` and `sweep` share, as the request's fields."""
    return {
        "backend": backend_from_args(args),
        "out": args.out,
        "config": args.config,
        "algorithms": tuple(a.strip() for a in args.algorithms.split(",") if a.strip()),
        "evaluations": args.evaluations,
        "seed": args.seed,
        "concurrent": args.concurrent,
        "servo_profile": args.servo_profile,
        "world": args.world,
        "worlds": args.worlds,
        "robust": args.robust,
        "recheck": args.recheck,
        "prune": args.prune,
    }


def _hooks(args: argparse.Namespace, shown: list[CampaignDisplay]) -> CampaignHooks:
    """The campaign's lines on stderr and its display (made when the campaign starts)."""
    from modbot.events import Events
    from modbot.search.experiment import CampaignHooks

    def start(jobs: Sequence[Job], slots: int) -> None:
        shown.append(CampaignDisplay(jobs, not args.quiet, slots))

    def event(e: Event) -> None:
        shown[0](e)

    return CampaignHooks(Events(info=lambda line: print(line, file=sys.stderr), warning=warn), start, event)


def _run(args: argparse.Namespace, run: Callable[[CampaignHooks], _Outcome]) -> _Outcome:
    shown: list[CampaignDisplay] = []
    try:
        return run(_hooks(args, shown))
    finally:
        for display in shown:
            display.close()


def check_stalled(stalled: Sequence[str]) -> None:
    """The campaign's one error line when some of its runs stalled (after all were run)."""
    if stalled:
        from modbot.search.stops import RunStalledError

        raise RunStalledError(
            f"{len(stalled)} run(s) stopped without spending their budget ({', '.join(stalled)}); "
            "see the 'stopped:' lines above"
        )


def _experiment(args: argparse.Namespace) -> int:
    from modbot.search.experiment import ExperimentRequest, run_experiment

    request = ExperimentRequest(repetitions=args.repetitions, **_request_fields(args))
    outcome = _run(args, lambda hooks: run_experiment(request, hooks))
    print(
        f"experiment complete: {len(outcome.jobs)} runs in {args.out}  "
        f"(analyse with: modbot report {args.out} --out report)"
    )
    check_stalled(outcome.stalled)
    return 0


def _sweep(args: argparse.Namespace) -> int:
    from modbot.search.experiment import SweepRequest, run_sweep

    request = SweepRequest(**_request_fields(args))
    outcome = _run(args, lambda hooks: run_sweep(request, hooks))
    print(f"{'algorithm':<11} {'rank':>4} {'morph':>6} {'cross':>6} {'ctrl':>6} {'sigma':>6} {'max fit':>9} {'QD':>8}")
    for r in outcome.ranking:
        fit = "-" if r["max_fitness"] is None else f"{r['max_fitness']:.4f}"
        qd = "-" if r["qd_score"] is None else f"{r['qd_score']:.3f}"
        print(
            f"{r['algorithm']:<11} {r['rank']:>4} {r['morphological_mutation']:>6g} {r['crossover']:>6g} "
            f"{r['controller_mutation']:>6g} {r['controller_sigma']:>6g} {fit:>9} {qd:>8}"
        )
    print(f"ranking saved to {outcome.ranking_file}")
    check_stalled(outcome.stalled)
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
    p.add_argument(
        "--seed", type=bench_args.seed, default=0, help="master seed, 0..2**32-1; run seeds derive from it (default 0)"
    )
    p.add_argument("--out", type=Path, required=True, help="campaign folder (one run folder per run inside)")
    p.add_argument("--quiet", action="store_true", help="no progress bars")
    p.add_argument(
        "--concurrent",
        type=int,
        default=None,
        metavar="K",
        help="runs in flight at once on the shared workers; on a cluster each is a process (default: enough "
        "to keep every worker busy, max(2, 10 x workers x robots per task / batch size), e.g. 7 on 64 "
        "workers; 1 with a single worker)",
    )
    add_servo_profile_argument(p, default="the config's evaluation.servo_profile, else the shipped servo")
    add_world_argument(p, default="the config's evaluation.world, else the shipped physics")
    add_worlds_arguments(p)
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
    p.add_argument(
        "--repetitions",
        type=int,
        default=30,
        help="runs per algorithm (default 30: with the paper's 100,000 "
        "simulations per run about 306 core-hours, days on one machine; see docs/search.md)",
    )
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
