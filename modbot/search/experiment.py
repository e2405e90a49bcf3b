"""A campaign, start to end: the paper's experiment (`modbot experiment`, `modbot.experiment`)
and its Table I sweep (`modbot sweep`).

A request (`ExperimentRequest`, `SweepRequest`) names the campaign folder, the shared
config, the algorithms, the budget and seed of every run, and the backend; everything is
checked (every run store included) before the manifest, the first thing written, and the
manifest only once the workers are up. Runs go `concurrent` at once on the shared workers
(`modbot.search.concurrent`); finished ones are skipped and unfinished ones resumed, so the
same request again continues a killed campaign. SIGTERM in the main thread is Ctrl-C: the
committed generations stay (`RunInterrupted`, exit 130).

``hooks.events.info`` hears how the campaign runs, ``hooks.on_start(jobs, concurrent)`` is
called before the first run starts and ``hooks.on_event`` with each run's events (from the
runs' threads: it must be thread-safe).
"""

from __future__ import annotations

import csv
import io
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from modbot.config.schema import ALGORITHMS, read_config_file
from modbot.errors import ConfigError
from modbot.events import SILENT, Events
from modbot.search.backend import Backend
from modbot.search.campaign import (
    MAX_REPETITIONS,
    SWEEP_GRID,
    Job,
    check_manifest,
    experiment_jobs,
    rank_sweep,
    sweep_jobs,
)
from modbot.search.cluster import ClusterSecurity
from modbot.search.concurrent import Event, default_concurrency, run_jobs
from modbot.search.evaluators import Evaluator, WorkerLostError
from modbot.search.request import check_config_source, check_count, check_flag, check_seed, check_worlds_source
from modbot.search.runner import RunSummary
from modbot.search.stops import RunInterrupted, sigterm_as_interrupt
from modbot.storage import store_path
from modbot.userfiles import check_appendable, check_output_path, write_output

#: The columns of a sweep's ranking file (OUT/sweep.csv).
SWEEP_FIELDS = ("algorithm", "rank", *SWEEP_GRID, "max_fitness", "qd_score", "coverage", "run")


def check_algorithms(algorithms: Sequence[str]) -> tuple[str, ...]:
    """The algorithms of a campaign, each known, at least one."""
    algos = tuple(algorithms)
    bad = [a for a in algos if a not in ALGORITHMS]
    if bad or not algos:
        raise ConfigError(
            f"--algorithms: unknown {', '.join(map(str, bad)) or '(none given)'} (choose from {', '.join(ALGORITHMS)})"
        )
    return algos


@dataclass(frozen=True, kw_only=True)
class CampaignRequest:
    """What every campaign takes: its folder ``out`` (a run folder per run inside), the shared
    ``config`` (a YAML file or a mapping: shared keys plus optional sections named after the
    algorithms), the ``algorithms``, every run's ``evaluations`` budget, the master ``seed``
    the runs' seeds derive from, runs in flight at once (``concurrent``; None: enough to keep
    every worker busy), the simulated servo and world, a world distribution ``worlds`` (a file,
    or its content as a mapping) and the
    count ``robust`` of its worlds each robot is simulated in (every run draws its worlds from
    its own seed), ``recheck``: how many unseen worlds every run rechecks its best in
    (search/recheck.py), ``prune``: whether the MAP-Elites runs skip the other worlds of a robot
    that cannot enter the map (search/pruning.py), and the ``backend``."""

    out: Path
    config: Path | Mapping[str, Any] | None = None
    algorithms: tuple[str, ...] = ALGORITHMS
    evaluations: int | None = None
    seed: int = 0
    concurrent: int | None = None
    servo_profile: Path | None = None
    world: Path | None = None
    worlds: Path | Mapping[str, Any] | None = None
    robust: int | None = None
    recheck: int | None = None
    prune: bool | None = None
    backend: Backend = field(default_factory=Backend)

    def __post_init__(self) -> None:
        check_worlds_source(self.worlds)
        check_count(self.robust, "--robust")
        check_count(self.recheck, "--recheck")
        check_flag(self.prune, "--prune")
        if not isinstance(self.out, Path):
            raise ConfigError(f"out must be a campaign folder's path, got {type(self.out).__name__}")
        check_config_source(self.config)
        check_count(self.evaluations, "--evaluations")
        check_seed(self.seed)
        check_count(self.concurrent, "--concurrent")
        if self.concurrent is not None and self.concurrent < 1:
            raise ConfigError(f"--concurrent must be at least 1, got {self.concurrent}")
        object.__setattr__(self, "algorithms", check_algorithms(self.algorithms))

    def user_config(self) -> dict[str, Any]:
        """The config's mapping, with the servo profile, the world, the world distribution and
        its count as its evaluation keys."""
        config = self.config
        user = {} if config is None else dict(config) if isinstance(config, Mapping) else read_config_file(config)
        evaluation = user.get("evaluation", {})
        given = (("servo_profile", self.servo_profile), ("world", self.world), ("worlds", self.worlds))
        for key, value in (*given, ("robust", self.robust), ("recheck", self.recheck)):
            if value is not None and isinstance(evaluation, dict):
                kept = dict(value) if isinstance(value, Mapping) else value if isinstance(value, int) else str(value)
                user = {**user, "evaluation": {**evaluation, key: kept}}  # a content, a count, a path
                evaluation = user["evaluation"]
        if self.prune is not None:  # MAP-Elites' alone: its section's evaluation, else the shared one
            own = user.get("map-elites", {})
            if isinstance(own, dict):
                base = own.get("evaluation", user.get("evaluation", {}))
                if isinstance(base, dict):
                    user = {**user, "map-elites": {**own, "evaluation": {**base, "prune": self.prune}}}
        return user


@dataclass(frozen=True, kw_only=True)
class ExperimentRequest(CampaignRequest):
    """The paper's experiment: ``repetitions`` runs of each algorithm, into
    OUT/<algorithm>/rep-NN/."""

    repetitions: int = 30

    def __post_init__(self) -> None:
        super().__post_init__()
        check_count(self.repetitions, "--repetitions")
        if not 1 <= self.repetitions <= MAX_REPETITIONS:
            raise ConfigError(f"--repetitions must be 1..{MAX_REPETITIONS}, got {self.repetitions}")


@dataclass(frozen=True, kw_only=True)
class SweepRequest(CampaignRequest):
    """The Table I sweep: 81 settings of each algorithm, into OUT/<algorithm>/<setting>/."""


@dataclass(frozen=True)
class CampaignHooks:
    """What a caller hears while a campaign goes (see the module docstring)."""

    events: Events = SILENT
    on_start: Callable[[Sequence[Job], int], None] | None = None
    on_event: Callable[[Event], None] | None = None


@dataclass(frozen=True)
class CampaignOutcome:
    """The campaign's runs (in campaign order) and the labels of those that stalled."""

    out: Path
    jobs: tuple[Job, ...]
    stalled: tuple[str, ...]


@dataclass(frozen=True)
class SweepOutcome(CampaignOutcome):
    """A sweep's runs, and its ranking (rows of OUT/sweep.csv, written) per algorithm."""

    ranking: tuple[dict[str, Any], ...] = ()
    ranking_file: Path | None = None


def run_experiment(request: ExperimentRequest, hooks: CampaignHooks | None = None) -> CampaignOutcome:
    """Run (or continue) the experiment of ``request``."""
    security = _check_folder(request)
    user = request.user_config()
    jobs = experiment_jobs(
        request.out, user, list(request.algorithms), request.repetitions, request.seed, request.evaluations
    )
    manifest = {
        "kind": "experiment",
        "algorithms": list(request.algorithms),
        "repetitions": request.repetitions,
        "seed": request.seed,
        "configs": {j.config.algorithm: j.config.to_dict() for j in jobs},
    }
    return _run(request, jobs, manifest, hooks or CampaignHooks(), security)


def run_sweep(request: SweepRequest, hooks: CampaignHooks | None = None) -> SweepOutcome:
    """Run (or continue) the sweep of ``request``, then rank it and write OUT/sweep.csv."""
    security = _check_folder(request, ranking=request.out / "sweep.csv")
    user = request.user_config()
    jobs = sweep_jobs(request.out, user, list(request.algorithms), request.seed, request.evaluations)
    manifest = {
        "kind": "sweep",
        "algorithms": list(request.algorithms),
        "seed": request.seed,
        "configs": {j.label: j.config.to_dict() for j in jobs},
    }
    done = _run(request, jobs, manifest, hooks or CampaignHooks(), security)
    rows = rank_sweep(jobs)
    path = request.out / "sweep.csv"
    text = io.StringIO()
    writer = csv.DictWriter(text, fieldnames=list(SWEEP_FIELDS))
    writer.writeheader()
    writer.writerows(rows)
    write_output(path, text.getvalue(), "sweep ranking", ConfigError)
    return SweepOutcome(done.out, done.jobs, done.stalled, tuple(rows), path)


def _check_folder(request: CampaignRequest, ranking: Path | None = None) -> ClusterSecurity | None:
    """The backend's security and the campaign folder, checked before anything is read or
    created (a ranking written at the end but found unwritable then would be too late)."""
    security = request.backend.security()
    if request.out.exists() and not request.out.is_dir():
        raise ConfigError(f"--out {request.out} is a file, not a campaign folder")
    check_output_path(request.out / "campaign.json", "campaign folder", ConfigError)
    if ranking is not None:
        check_output_path(ranking, "sweep ranking", ConfigError)
    return security


def _run(
    request: CampaignRequest,
    jobs: list[Job],
    manifest: dict[str, Any],
    hooks: CampaignHooks,
    security: ClusterSecurity | None,
) -> CampaignOutcome:
    """Every run store checked, the manifest checked, then written once the workers are up;
    then every run."""
    for job in jobs:  # each is written in place: none may be a link or a device (checked now, not at its turn)
        check_appendable(store_path(job.out), "run store", ConfigError)
    check_manifest(request.out, manifest, write=False)
    with request.backend.open(security) as evaluator:
        k = concurrency(jobs, evaluator, request.concurrent)
        check_manifest(request.out, manifest)  # the first state: every argument was good, the workers are up
        hooks.events.info(f"{len(jobs)} runs, up to {k} at once on {evaluator.description}")
        if hooks.on_start is not None:
            hooks.on_start(jobs, k)
        summaries = _run_jobs(jobs, evaluator, k, hooks.on_event)
    stalled = tuple(j.label for j, s in zip(jobs, summaries) if s is not None and s.stalled)
    return CampaignOutcome(request.out, tuple(jobs), stalled)


def concurrency(jobs: list[Job], evaluator: Evaluator, concurrent: int | None) -> int:
    """How many runs are in flight at once: ``concurrent`` (at most the number of runs) or
    the default; refused when the evaluator cannot be shared. Checked before anything is written."""
    k = default_concurrency(evaluator, jobs) if concurrent is None else min(concurrent, max(1, len(jobs)))
    if k > 1 and not evaluator.concurrent:
        raise ConfigError(f"--concurrent {concurrent} needs --workers 2 or more (one worker runs one run at a time)")
    return k


def _run_jobs(
    jobs: list[Job], evaluator: Evaluator, k: int, on_event: Callable[[Event], None] | None
) -> list[RunSummary | None]:
    kept = "every committed generation is kept. Continue with the same command"
    try:
        with sigterm_as_interrupt():
            return run_jobs(jobs, evaluator, k, on_event or _ignore)
    except KeyboardInterrupt:
        raise RunInterrupted(f"interrupted; {kept}") from None
    except WorkerLostError as exc:
        raise WorkerLostError(f"{exc}; {kept}") from None


def _ignore(_event: Event) -> None:
    """No display."""
