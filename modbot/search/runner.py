"""The run loop: ask the algorithm for a batch, evaluate it, update the repertoire, and
commit the generation (statistics, evaluations, descriptors, new elites, checkpoint) to the
run store in one transaction. A resumed run continues from the last checkpoint with the
same RNG state, so it ends exactly where an uninterrupted run would."""

from __future__ import annotations

import time
from collections import Counter
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

import numpy as np

from modbot.config.schema import RunConfig
from modbot.errors import GenomeError, StoreError
from modbot.repertoire import IMPROVED, NEW, Cell, Elite, Repertoire
from modbot.search import ALGORITHM_CLASSES
from modbot.search.base import SearchAlgorithm
from modbot.search.evaluators import Evaluator
from modbot.storage import GenerationRecord, RunStore


@dataclass(frozen=True)
class Progress:
    """What a progress display needs after each generation."""

    gen: int
    evaluations: int
    budget: int
    best: float | None
    coverage: float
    qd_score: float


@dataclass(frozen=True)
class RunSummary:
    """How a run ended: its size, best fitness and repertoire, and where it resumed from."""

    generations: int
    evaluations: int
    best: float | None
    coverage: float
    qd_score: float
    filled: int
    resumed_from: int | None


class EvolutionRun:
    """One run of one algorithm, bound to its store."""

    def __init__(self, config: RunConfig, seed: int, store: RunStore) -> None:
        self.config = config
        self.seed = seed
        self.store = store
        self.repertoire = Repertoire(max_modules=config.limits.max_modules)
        self.rng = np.random.default_rng(seed)
        self.algorithm: SearchAlgorithm = ALGORITHM_CLASSES[config.algorithm](config, self.rng, self.repertoire)
        self.gen = 0
        self.evaluations = 0
        self.resumed_from: int | None = None
        cp = store.checkpoint()
        if cp is not None:
            self._restore(*cp)

    def _restore(self, gen: int, state: dict[str, Any]) -> None:
        try:
            self.rng.bit_generator.state = state["rng"]
            self.algorithm.restore(state["algorithm"])
            self.repertoire.restore(state["repertoire"])
            self.evaluations = int(state["evaluations"])
        except (KeyError, TypeError, ValueError, GenomeError) as exc:
            raise StoreError(f"{self.store.path}: checkpoint of generation {gen} is unreadable ({exc})") from None
        self.gen = gen + 1
        self.resumed_from = gen

    @property
    def done(self) -> bool:
        """True once the evaluation budget is spent."""
        return self.evaluations >= self.config.evaluations

    def step(self, evaluator: Evaluator) -> Progress:
        """Run and commit one generation."""
        t0 = time.perf_counter()
        batch = self.algorithm.ask(self.config.evaluations - self.evaluations)
        results = evaluator.evaluate(batch, self.config.eval_settings)
        self.algorithm.tell(batch, results)
        statuses = self.repertoire.add_batch(batch, results, self.gen)
        self.evaluations += len(batch)
        stats = self.repertoire.stats()
        valid = [r.fitness for r in results if r.fitness is not None]
        # The cells this batch improved, each with its final elite (a later robot of the
        # batch may have beaten an earlier one in the same cell).
        improved: set[Cell] = {(r.m, r.j) for r, s in zip(results, statuses) if s in (NEW, IMPROVED)}
        new_elites: list[Elite] = [e for cell, e in sorted(self.repertoire.cells.items()) if cell in improved]
        checkpoint = {
            "rng": self.rng.bit_generator.state,
            "evaluations": self.evaluations,
            "algorithm": self.algorithm.state(),
            "repertoire": self.repertoire.state(),
        }
        self.store.commit_generation(
            GenerationRecord(
                gen=self.gen,
                evaluations=self.evaluations,
                max_fitness=max(valid) if valid else None,
                mean_fitness=float(np.mean(valid)) if valid else None,
                qd_score=stats.qd_score,
                coverage=stats.coverage,
                filled=stats.filled,
                invalid=len(results) - len(valid),
                batch=len(batch),
                wall_time=time.perf_counter() - t0,
                fitness_m_j=[(r.fitness, r.m, r.j) for r in results],
                population=dict(Counter(self.algorithm.population_descriptors())),
                new_elites=new_elites,
                checkpoint=checkpoint,
            )
        )
        progress = Progress(
            self.gen, self.evaluations, self.config.evaluations, stats.max_fitness, stats.coverage, stats.qd_score
        )
        self.gen += 1
        return progress

    def run(self, evaluator: Evaluator, on_generation: Callable[[Progress], None] | None = None) -> RunSummary:
        """Run until the evaluation budget is spent, then mark the store finished."""
        while not self.done:
            p = self.step(evaluator)
            if on_generation:
                on_generation(p)
        self.store.mark_finished()
        return self.summary()

    def summary(self) -> RunSummary:
        """The run as it stands (after `run`, as it ended)."""
        stats = self.repertoire.stats()
        return RunSummary(
            self.gen,
            self.evaluations,
            stats.max_fitness,
            stats.coverage,
            stats.qd_score,
            stats.filled,
            self.resumed_from,
        )
