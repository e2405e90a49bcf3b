"""Racing a robust MAP-Elites run's K worlds: a robot is not simulated in more of them once it
cannot enter the map.

A robust robot costs K simulations, so a robust run of N simulations makes N / K robots; most
of a MAP-Elites run's children do not beat their cell's elite and are thrown away. With the
`worst` and `lower-half` statistics (the mean of the h = ceil(K/2) smallest of the K distances;
`worst` is h = 1) a robot's fitness can be bounded from the worlds simulated so far: the i-th
smallest of all K distances is at most the i-th smallest of any of them, so the fitness is at
most the mean of the h smallest distances of the worlds already simulated. Once that bound is
not above the elite of the robot's cell (the map takes a robot only if it is strictly better),
the other worlds cannot change its fate and are not simulated.

The run is then exactly the run without pruning, generation by generation (the same robots
asked, the same map), only cheaper: a budget buys more generations. A pruned child's result
records its bound as its fitness, with a reason that says so (`pruned after 1 of 2 worlds:
...`); the result-reuse cache keeps it, which stays exact because a cell's elite only ever
improves. `mean` and `mean-sd` have no such bound (one world can raise them without limit).
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Callable, Sequence

import numpy as np

from modbot.genome.tree import Genome
from modbot.search.evaluators import Evaluator, OnDone
from modbot.simulation.evaluate import EvalSettings, EvaluationResult
from modbot.simulation.robust import DEFAULT_STATISTIC, robust_outcome

#: How a pruned result's reason begins.
PRUNED = "pruned after "

#: The fitness of the elite of a cell (m, j), None when the cell is empty.
EliteFitness = Callable[[tuple[int, int]], float | None]


def counted_worlds(k: int, statistic: str) -> int:
    """How many of the K smallest distances the statistic averages (h)."""
    return 1 if statistic == "worst" else max(1, math.ceil(k / 2))


def upper_bound(distances: Sequence[float], h: int) -> float:
    """The most the statistic of all K distances can be, from those simulated so far (>= h)."""
    return float(np.mean(np.sort(np.asarray(distances, dtype=float))[:h]))


def is_pruned(result: EvaluationResult) -> bool:
    """A result whose fitness is only a bound: the robot was not simulated in all its worlds."""
    return result.fitness is not None and result.reason.startswith(PRUNED)


def simulate_pruned(
    evaluator: Evaluator,
    genomes: Sequence[Genome],
    settings: EvalSettings,
    elite_fitness: EliteFitness,
    on_done: OnDone | None = None,
) -> tuple[list[EvaluationResult], int]:
    """Every robot in the K worlds of `settings`, one world at a time (each a batch on the
    evaluator), dropping after each world from the h-th on the robots that cannot beat their
    cell's elite; the results in order and the simulations made. `on_done(n)` counts simulations."""
    worlds, statistic = settings.worlds, settings.statistic or DEFAULT_STATISTIC
    k, h = len(worlds), counted_worlds(len(worlds), statistic)
    one = dataclasses.replace(settings, worlds=())
    done: list[list[EvaluationResult]] = [[] for _ in genomes]
    dropped: dict[int, tuple[float, float]] = {}  # robot -> (bound, elite) when it was dropped
    alive, spent = list(range(len(genomes))), 0
    for w, world in enumerate(worlds):
        if not alive:
            break
        got = evaluator.evaluate([genomes[i] for i in alive], dataclasses.replace(one, world=world), on_done)
        spent += len(alive)
        for i, r in zip(alive, got):
            done[i].append(r)
        if h <= w + 1 < k:
            for i in alive:
                found = _bound_and_elite(done[i], h, elite_fitness)
                if found is not None:
                    dropped[i] = found
            alive = [i for i in alive if i not in dropped]
    return [_outcome(r, k, statistic, dropped.get(i)) for i, r in enumerate(done)], spent


def _distances(results: Sequence[EvaluationResult]) -> list[float]:
    return [0.0 if r.fitness is None else r.fitness for r in results]  # invalid: 0 m (robust.py)


def _bound_and_elite(
    results: Sequence[EvaluationResult], h: int, elite_fitness: EliteFitness
) -> tuple[float, float] | None:
    """(bound, elite) when the robot cannot enter its cell any more, else None."""
    elite = elite_fitness((results[0].m, results[0].j))
    bound = upper_bound(_distances(results), h)
    return None if elite is None or bound > elite else (bound, elite)


def _outcome(
    results: list[EvaluationResult], k: int, statistic: str, dropped: tuple[float, float] | None
) -> EvaluationResult:
    """The robot's result: over its K worlds as `evaluate` gives it, or its bound when dropped
    (`dropped`: its bound and its cell's elite)."""
    first = results[0]
    if dropped is None:
        assert len(results) == k
        fitness, reason = robust_outcome([r.fitness for r in results], [r.reason for r in results], statistic)
        return EvaluationResult(fitness, first.m, first.j, first.size, reason)
    bound, elite = dropped
    reason = f"{PRUNED}{len(results)} of {k} worlds: at most {bound:.4f} m, not above its cell's elite ({elite:.4f} m)"
    return EvaluationResult(bound, first.m, first.j, first.size, reason)
