"""The single-objective EA of the paper: (mu, lambda) generational replacement with
tournament selection of size 2 on fitness."""

from __future__ import annotations

from modbot.genome.tree import Genome
from modbot.search.base import Individual, PopulationAlgorithm
from modbot.search.selection import tournament
from modbot.simulation.evaluate import EvaluationResult


class EvolutionaryAlgorithm(PopulationAlgorithm):
    """lambda children replace the mu parents every generation (no elitism)."""

    name = "ea"

    def _select(self) -> Genome:
        scores = [ind.fitness for ind in self.population]
        return self.population[tournament(scores, self.tournament_size, self.rng)].genome

    def tell(self, genomes: list[Genome], results: list[EvaluationResult]) -> None:
        """(mu, lambda): the batch replaces the population."""
        self.population = [Individual(g, r) for g, r in zip(genomes, results)]
