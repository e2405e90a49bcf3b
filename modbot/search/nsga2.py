"""NSGA-II with morphological diversity (paper §III-B): maximise fitness, D_m and D_j.

D(x) = mean over y in P of 1 - exp(-|b_x - b_y|), for b = m (D_m) and b = j (D_j),
recomputed every time the population changes. Non-dominated sorting and crowding
distance come from DEAP; tournaments use modbot's Generator, not Python's `random`.
"""

from __future__ import annotations

from typing import Any

import numpy as np
from deap import base, tools

from modbot.genome.tree import Genome
from modbot.search.base import Individual, PopulationAlgorithm
from modbot.simulation.evaluate import EvaluationResult


class _Fitness(base.Fitness):
    weights = (1.0, 1.0, 1.0)


class _Member:
    """What DEAP's tools need: an object with a `fitness`; `index` points into our list."""

    def __init__(self, index: int, values: tuple[float, float, float]) -> None:
        self.index = index
        self.fitness = _Fitness(values)


def diversity(values: np.ndarray) -> np.ndarray:
    """D for each member: mean over the population of 1 - exp(-|v_x - v_y|)."""
    v = np.asarray(values, dtype=float)
    distance: np.ndarray = (1.0 - np.exp(-np.abs(v[:, None] - v[None, :]))).mean(axis=1)
    return distance


def objectives(population: list[Individual]) -> np.ndarray:
    """(n, 3) objectives (fitness, D_m, D_j) of a population, all to maximise."""
    m = np.array([ind.result.m for ind in population])
    j = np.array([ind.result.j for ind in population])
    fit = np.array([ind.fitness for ind in population])
    return np.column_stack([fit, diversity(m), diversity(j)])


def _members(population: list[Individual]) -> list[_Member]:
    return [_Member(i, tuple(row)) for i, row in enumerate(objectives(population))]


def rank_and_crowding(population: list[Individual]) -> tuple[np.ndarray, np.ndarray]:
    """Pareto front index (0 = best) and crowding distance of every member."""
    members = _members(population)
    rank = np.zeros(len(members), dtype=int)
    crowd = np.zeros(len(members))
    for r, front in enumerate(tools.sortNondominated(members, len(members))):
        tools.emo.assignCrowdingDist(front)
        for mem in front:
            rank[mem.index] = r
            crowd[mem.index] = mem.fitness.crowding_dist
    return rank, crowd


def select_survivors(population: list[Individual], k: int) -> list[Individual]:
    """NSGA-II environmental selection of k members (objectives computed on `population`)."""
    chosen = tools.selNSGA2(_members(population), k)
    return [population[mem.index] for mem in sorted(chosen, key=lambda mem: mem.index)]


class NSGA2(PopulationAlgorithm):
    """(mu + lambda) NSGA-II with crowded binary tournaments."""

    name = "nsga2"

    def __init__(self, *args: Any, **kwargs: Any) -> None:
        super().__init__(*args, **kwargs)
        self._rank = np.zeros(0, dtype=int)
        self._crowd = np.zeros(0)

    def _refresh(self) -> None:
        self._rank, self._crowd = rank_and_crowding(self.population)

    def _select(self) -> Genome:
        """Crowded tournament: lower front wins, then larger crowding distance."""
        entrants = self.rng.integers(len(self.population), size=self.tournament_size)
        best = int(entrants[0])
        for e in (int(x) for x in entrants[1:]):
            if (self._rank[e], -self._crowd[e]) < (self._rank[best], -self._crowd[best]):
                best = e
        return self.population[best].genome

    def tell(self, genomes: list[Genome], results: list[EvaluationResult]) -> None:
        """Merge the batch with the population and keep the best fronts (crowding breaks ties)."""
        offspring = [Individual(g, r) for g, r in zip(genomes, results)]
        if not self.population:
            self.population = offspring
        else:
            merged = self.population + offspring
            self.population = select_survivors(merged, self.config.batch_size)
        self._refresh()

    def restore(self, state: dict[str, Any]) -> None:
        """Load the population and recompute ranks and crowding."""
        super().restore(state)
        self._refresh()
