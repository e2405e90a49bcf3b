"""MAP-Elites over (m, j) (paper §III-B): a random initial batch, then batches of children
of elites chosen uniformly from the map. The map is the run's repertoire."""

from __future__ import annotations

from typing import Any

from modbot.genome.operators import random_genome
from modbot.genome.tree import Genome
from modbot.search.base import SearchAlgorithm, at_most
from modbot.search.variation import make_child
from modbot.simulation.evaluate import EvaluationResult


class MapElites(SearchAlgorithm):
    """Uniform selection over the filled cells; insertion happens in the repertoire."""

    name = "map-elites"

    def __init__(self, *args: Any, **kwargs: Any) -> None:
        super().__init__(*args, **kwargs)
        self.started = False

    def _uniform_elite(self) -> Genome:
        keys = sorted(self.repertoire.cells)
        return self.repertoire.cells[keys[int(self.rng.integers(len(keys)))]].genome

    def ask(self, n_max: int | None = None) -> list[Genome]:
        """The random initial batch until the map has elites, then children of uniform elites."""
        if not self.started or not self.repertoire.cells:
            n = at_most(self.config.initial_population, n_max)
            return [random_genome(self.rng, self.limits) for _ in range(n)]
        n = at_most(self.config.batch_size, n_max)
        return [
            make_child(self._uniform_elite(), self._uniform_elite, self.rates, self.rng, self.limits) for _ in range(n)
        ]

    def tell(self, genomes: list[Genome], results: list[EvaluationResult]) -> None:
        """Nothing to keep: the run loop has put the batch into the map."""
        self.started = True

    def population_descriptors(self) -> list[tuple[int, int]]:
        """The filled cells of the map (its population)."""
        return sorted(self.repertoire.cells)

    def state(self) -> dict[str, Any]:
        """Whether the initial batch has been asked (the map itself is checkpointed by the run)."""
        return {"started": self.started}

    def restore(self, state: dict[str, Any]) -> None:
        """Load what `state` returned."""
        self.started = bool(state["started"])
