"""Making a child: crossover, then morphological mutation, then controller mutation, each
with its configured probability, all from one Generator (the order of draws is fixed)."""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from modbot.config.schema import RunConfig
from modbot.genome.operators import Limits, crossover, mutate_controller, mutate_morphology
from modbot.genome.tree import Genome


@dataclass(frozen=True)
class VariationRates:
    """Per-child probabilities of each operator and the controller's sigma (in [0, 1])."""

    crossover: float
    morphological_mutation: float
    controller_mutation: float
    controller_sigma: float

    @classmethod
    def from_config(cls, config: RunConfig) -> VariationRates:
        """The rates a run's configuration sets."""
        return cls(
            crossover=config.crossover,
            morphological_mutation=config.morphological_mutation,
            controller_mutation=config.controller_mutation,
            controller_sigma=config.controller_sigma,
        )


def make_child(
    first: Genome, pick_mate: Callable[[], Genome], rates: VariationRates, rng: np.random.Generator, limits: Limits
) -> Genome:
    """One child of `first` (and of a mate drawn only when crossover happens).

    A child no operator touched is `first` itself, not a copy: genomes are never changed in
    place (every operator returns a new tree), and its result is reused anyway, so a deep
    copy per clone (about half the children) would only cost main-process time.
    """
    child = first
    if rng.random() < rates.crossover:
        child, _ = crossover(first, pick_mate(), rng, limits)
    if rng.random() < rates.morphological_mutation:
        child, _ = mutate_morphology(child, rng, limits)
    if rng.random() < rates.controller_mutation:
        child = mutate_controller(child, rng, rates.controller_sigma)
    return child
