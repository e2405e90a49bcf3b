"""`experiment`: the paper's experiment (repetitions of several algorithms), from Python.

runs = modbot.experiment("runs/exp", repetitions=3, evaluations=2000, algorithms=["ea", "map-elites"])
"""

from __future__ import annotations

import os
from collections.abc import Callable, Mapping, Sequence
from typing import TYPE_CHECKING, Any, TypedDict, Unpack

if TYPE_CHECKING:
    from modbot.api._run import Run
    from modbot.search.concurrent import Event
    from modbot.simulation.world_distribution import WorldDistribution

PathArg = str | os.PathLike[str]


class ExperimentOptions(TypedDict, total=False):
    """The keywords of `experiment` (the fields of `modbot.search.experiment.ExperimentRequest`)."""

    algorithms: Sequence[str]
    repetitions: int
    evaluations: int | None
    seed: int
    config: PathArg | Mapping[str, Any] | None
    concurrent: int | None
    workers: int | None
    cluster: str | None
    servo_profile: PathArg | None
    world: PathArg | None
    worlds: PathArg | Mapping[str, Any] | WorldDistribution | None
    robust: int | None
    recheck: int | None
    prune: bool | None


def experiment(
    out: PathArg,
    *,
    on_event: Callable[[Event], None] | None = None,
    on_info: Callable[[str], None] | None = None,
    on_warning: Callable[[str], None] | None = None,
    **options: Unpack[ExperimentOptions],
) -> list[Run]:
    """Run (or continue) the experiment in the campaign folder ``out`` and return its runs,
    as `modbot experiment` does: ``repetitions`` runs (default 30) of each of ``algorithms``
    (default all three), each with a seed derived from the master ``seed`` (default 0), into
    ``out``/<algorithm>/rep-NN/.

        runs = modbot.experiment("runs/exp", repetitions=3, evaluations=2000)
        [(r.algorithm, r.seed, r.status) for r in runs]

    ``config`` is a YAML file or a mapping (shared keys, plus optional sections named after the
    algorithms); ``evaluations`` every run's budget; ``concurrent`` runs in flight at once on
    the shared ``workers`` (or Dask ``cluster``); ``servo_profile``, ``world``, ``worlds``,
    ``robust``, ``recheck`` and ``prune`` as for `modbot.evolve` (every run draws its worlds
    from its own seed; ``prune`` goes to the MAP-Elites runs alone). The same call again skips
    finished runs and continues unfinished ones (a campaign with other settings in ``out`` is an
    error). ``on_event(event)`` hears each run's start, progress and end (from the runs'
    threads), ``on_info`` how the campaign runs, ``on_warning`` what a user should know
    (default: a Python warning). A run that stalled is returned with ``status == "stalled"``.
    Runs `modbot report` can compare: ``modbot report OUT --out REPORT``.
    """
    from modbot.api._args import ArgumentError, as_config, as_optional_path, as_path, check_keywords, events
    from modbot.api._requests import worlds_source
    from modbot.api._run import Run
    from modbot.search.backend import Backend
    from modbot.search.experiment import CampaignHooks, ExperimentRequest, run_experiment

    check_keywords("experiment", options, ExperimentOptions.__annotations__)
    algorithms = options.get("algorithms", ("ea", "nsga2", "map-elites"))
    if isinstance(algorithms, str) or not isinstance(algorithms, Sequence):
        raise ArgumentError(f"algorithms must be a list of names, got {type(algorithms).__name__} {algorithms!r:.40}")
    request = ExperimentRequest(
        out=as_path(out, "out"),
        config=as_config(options.get("config")),
        algorithms=tuple(algorithms),
        repetitions=options.get("repetitions", 30),
        evaluations=options.get("evaluations"),
        seed=options.get("seed", 0),
        concurrent=options.get("concurrent"),
        servo_profile=as_optional_path(options.get("servo_profile"), "servo_profile"),
        world=as_optional_path(options.get("world"), "world"),
        worlds=worlds_source(options.get("worlds")),
        robust=options.get("robust"),
        recheck=options.get("recheck"),
        prune=options.get("prune"),
        backend=Backend(workers=options.get("workers"), cluster=options.get("cluster")),
    )
    outcome = run_experiment(request, CampaignHooks(events(on_info, on_warning), on_event=on_event))
    return [Run(job.out) for job in outcome.jobs]
