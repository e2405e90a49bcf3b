"""What every search algorithm offers the run loop: ask for a batch, tell its results,
report the population's descriptors, and save/restore its state for checkpoints."""

from __future__ import annotations

import abc
from dataclasses import dataclass
from typing import Any

import numpy as np

from modbot.config.schema import RunConfig
from modbot.errors import ConfigError
from modbot.genome.io import genome_from_dict, genome_to_dict
from modbot.genome.operators import random_genome
from modbot.genome.tree import Genome
from modbot.repertoire import Repertoire
from modbot.search.variation import VariationRates, make_child
from modbot.simulation.evaluate import EvaluationResult

#: Stand-in objective for an invalid (unstable) robot: below every real distance.
INVALID_FITNESS = -1.0


@dataclass(frozen=True)
class Individual:
    """An evaluated robot."""

    genome: Genome
    result: EvaluationResult

    @property
    def fitness(self) -> float:
        """The fitness selection compares: the distance, or INVALID_FITNESS for an unstable robot."""
        return INVALID_FITNESS if self.result.fitness is None else self.result.fitness

    def to_dict(self) -> dict[str, Any]:
        """JSON-able form for checkpoints."""
        r = self.result
        return {
            "genome": genome_to_dict(self.genome),
            "fitness": r.fitness,
            "m": r.m,
            "j": r.j,
            "size": r.size,
            "reason": r.reason,
        }

    @classmethod
    def from_dict(cls, d: dict[str, Any]) -> Individual:
        """Rebuild what `to_dict` wrote."""
        return cls(
            genome_from_dict(d["genome"]),
            EvaluationResult(d["fitness"], int(d["m"]), int(d["j"]), int(d["size"]), d["reason"]),
        )


def at_most(n: int, n_max: int | None) -> int:
    """A batch of n, or of n_max when that is smaller."""
    return n if n_max is None else min(n, n_max)


class SearchAlgorithm(abc.ABC):
    """A generational search over robots; all its randomness comes from `rng`."""

    name: str = ""

    def __init__(self, config: RunConfig, rng: np.random.Generator, repertoire: Repertoire) -> None:
        self.config = config
        self.rng = rng
        self.repertoire = repertoire
        self.limits = config.limits
        self.rates = VariationRates.from_config(config)

    @abc.abstractmethod
    def ask(self, n_max: int | None = None) -> list[Genome]:
        """The next batch to evaluate: the full batch, or at most n_max robots.

        The run loop always asks for full batches, so what a generation asks never depends
        on the budget: a run extended to a larger budget equals one started with it.
        """

    @abc.abstractmethod
    def tell(self, genomes: list[Genome], results: list[EvaluationResult]) -> None:
        """Take the batch's results (the run loop has already added them to the repertoire)."""

    @abc.abstractmethod
    def population_descriptors(self) -> list[tuple[int, int]]:
        """(m, j) of every member of the current population (the map for MAP-Elites)."""

    @abc.abstractmethod
    def state(self) -> dict[str, Any]:
        """JSON-able state, enough with the repertoire and RNG to continue identically."""

    @abc.abstractmethod
    def restore(self, state: dict[str, Any]) -> None:
        """Load what `state` returned."""


class PopulationAlgorithm(SearchAlgorithm):
    """A population of fixed size: a random first batch, then children of selected parents.

    Subclasses say how a parent is selected and how the population takes a batch's results.
    """

    def __init__(self, *args: Any, **kwargs: Any) -> None:
        super().__init__(*args, **kwargs)
        self.population: list[Individual] = []
        if self.config.tournament_size is None:
            raise ConfigError(f"{self.name} needs a 'tournament_size' in its config")
        self.tournament_size = self.config.tournament_size

    @abc.abstractmethod
    def _select(self) -> Genome:
        """One parent drawn from the current population."""

    def ask(self, n_max: int | None = None) -> list[Genome]:
        """A random first batch, then children of selected parents (at most n_max)."""
        if not self.population:
            n = at_most(self.config.initial_population, n_max)
            return [random_genome(self.rng, self.limits) for _ in range(n)]
        n = at_most(self.config.batch_size, n_max)
        return [make_child(self._select(), self._select, self.rates, self.rng, self.limits) for _ in range(n)]

    def population_descriptors(self) -> list[tuple[int, int]]:
        """(m, j) of every member of the current population."""
        return [(ind.result.m, ind.result.j) for ind in self.population]

    def state(self) -> dict[str, Any]:
        """The population, for a checkpoint."""
        return {"population": [ind.to_dict() for ind in self.population]}

    def restore(self, state: dict[str, Any]) -> None:
        """Load the population `state` returned."""
        self.population = [Individual.from_dict(d) for d in state["population"]]
