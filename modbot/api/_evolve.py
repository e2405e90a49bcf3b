"""`evolve`: one run of EA, NSGA-II or MAP-Elites into a run folder, from Python.

run = modbot.evolve("map-elites", evaluations=200, seed=1, out="runs/small", workers=2)
"""

from __future__ import annotations

from collections.abc import Callable
from typing import TYPE_CHECKING, Unpack

from modbot.api._requests import EvolveOptions

if TYPE_CHECKING:
    from modbot.api._run import Run
    from modbot.search.request import EvolveRequest
    from modbot.search.runner import Progress


def evolve(
    algorithm: str | EvolveRequest | None = None,
    *,
    on_generation: Callable[[Progress], None] | None = None,
    on_info: Callable[[str], None] | None = None,
    on_warning: Callable[[str], None] | None = None,
    **options: Unpack[EvolveOptions],
) -> Run:
    """Run one search into ``out`` and return the finished `Run`: the same run `modbot
    evolve` makes with the same arguments (same config and seed: same run, whatever the
    number of workers).

        run = modbot.evolve("map-elites", evaluations=200, seed=1, out="runs/small")
        run = modbot.evolve(config="my.yaml", out="runs/mine")      # 'algorithm' in the file
        run = modbot.evolve("ea", config={"evaluation": {"duration": 5.0}}, evaluations=100)

    ``algorithm`` is ``ea``, ``nsga2`` or ``map-elites`` (or a whole
    `modbot.search.request.EvolveRequest`); ``config`` a YAML file or a mapping over the
    algorithm's defaults (`modbot config show ALGORITHM`); ``evaluations`` the budget of
    simulations; ``seed`` drawn when None; ``out`` a new folder (default: one under ./runs/),
    which must not hold a run; ``servo_profile`` / ``world`` a servo profile / world file (as
    ``--servo-profile`` / ``--world``); ``worlds`` a world distribution (a file, its content as
    a mapping, or a `WorldDistribution`; as ``--worlds``, docs/transfer.md) and ``robust`` the
    K worlds drawn from it that every robot is simulated in (as ``--robust``), ``recheck`` the
    unseen worlds its best are simulated in again at the end (as ``--recheck``; `Run.recheck`
    holds what it found), ``prune`` whether a MAP-Elites robot that cannot enter the map skips
    its other worlds (as ``--prune``); ``workers``
    processes (default: one per core), or a
    Dask ``cluster`` address. ``on_generation(progress)`` is called after each committed
    generation, ``on_info(line)`` with what the command prints as it starts, and
    ``on_warning(line)`` with what a user should know (a MAP-Elites first generation larger
    than the budget simulates more robots than the budget; default: a Python warning). A run
    that made no new robot for too long returns with ``status == "stalled"``. Ctrl-C keeps
    every committed generation (continue with `Run.resume`). Safe to call at the top of a
    script: the workers never run the script again.
    """
    from modbot.api._args import check_keywords, events
    from modbot.api._requests import evolve_request
    from modbot.api._run import Run
    from modbot.search.evolve import RunHooks
    from modbot.search.evolve import evolve as run_evolve
    from modbot.search.request import EvolveRequest

    if isinstance(algorithm, EvolveRequest):
        check_keywords("evolve (with a request)", options, ())
        request = algorithm
    else:
        check_keywords("evolve", options, EvolveOptions.__annotations__)
        request = evolve_request(algorithm, options)
    hooks = RunHooks(events(on_info, on_warning), on_generation=on_generation)
    return Run(run_evolve(request, hooks).out)
