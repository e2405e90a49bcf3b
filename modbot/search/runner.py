"""The run loop: ask the algorithm for a batch, simulate the children that are new, reuse
the results of the others, update the repertoire, and commit the generation (statistics,
children, new results, descriptors, new elites, checkpoint) to the run store in one
transaction. A resumed run continues from the last checkpoint with the same RNG state and
the same cache of results, so it ends exactly where an uninterrupted run would.

The budget counts simulations: a robot simulated in the K worlds of a world distribution
(`evaluation.worlds`, `robust: K`) counts K. Every generation asks a full batch (what it asks never
depends on the budget); the budget is checked between generations: the run continues
while simulations < budget and, when `max_generations` is set, generations <
max_generations. The last generation may therefore overshoot the budget by less than its
own batch. Because of that, a finished run extended to a larger budget continues to
exactly the run that was started with the larger budget.

A robust run with a recheck (`evaluation.recheck`, search/recheck.py) stops its search
`recheck_cost` simulations short of the budget and spends them, when the search has ended,
simulating its best again in worlds the search never saw; the recheck is stored with the
run's end, in the same transaction (a run killed during it rechecks again on resume).

A run stops early, as STALLED, when STALL_GENERATIONS generations in a row simulated
nothing (every child identical to a robot already evaluated, e.g. every variation
probability 0): it cannot spend its budget, and looping would never end.
"""

from __future__ import annotations

import time
from collections import Counter
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

import numpy as np

from modbot.config.schema import RunConfig
from modbot.errors import GenomeError, StoreError
from modbot.genome.tree import Genome
from modbot.repertoire import IMPROVED, NEW, AddStatus, ArchiveStats, Cell, Elite, Recheck, Repertoire
from modbot.search import ALGORITHM_CLASSES
from modbot.search.base import SearchAlgorithm
from modbot.search.evaluators import Evaluator
from modbot.search.pruning import is_pruned, simulate_pruned
from modbot.search.recheck import recheck_best
from modbot.search.reuse import BatchPlan, ResultCache
from modbot.simulation.evaluate import EvaluationResult
from modbot.storage import FINISHED, RUNNING, STALLED, GenerationRecord, ResultRow, RunStore

#: Consecutive generations without a single simulation after which a run is STALLED.
STALL_GENERATIONS = 10


@dataclass(frozen=True)
class Progress:
    """What a progress display needs after each generation.

    ``evaluations`` is the run's cumulative simulations; ``simulated`` and ``reused`` count
    this generation's children.
    """

    gen: int
    evaluations: int
    budget: int
    best: float | None
    coverage: float
    qd_score: float
    simulated: int = 0
    reused: int = 0


@dataclass(frozen=True)
class EvaluationProgress:
    """What a progress display needs after each finished simulation (several at once when
    a worker returns a chunk): the run's cumulative simulations so far, and of generation
    ``gen`` the number finished and to simulate."""

    gen: int
    evaluations: int
    budget: int
    done: int
    simulating: int


@dataclass(frozen=True)
class RunSummary:
    """How a run ended: its size, best fitness and repertoire, and where it resumed from.

    ``evaluations`` counts the search's simulations; ``children`` every child made (simulated
    or reused). ``status`` is RUNNING when the run was stopped from outside (it continues on
    resume); ``stop_reason`` says why an ended run stopped before its budget. ``recheck``: the
    recheck of an ended run that makes one (its simulations are not in ``evaluations``).
    """

    generations: int
    evaluations: int
    best: float | None
    coverage: float
    qd_score: float
    filled: int
    resumed_from: int | None
    children: int = 0
    reused: int = 0
    status: str = RUNNING
    stop_reason: str | None = None
    recheck: Recheck | None = None

    @property
    def stalled(self) -> bool:
        """The run stopped without spending its budget (no new robot for too long)."""
        return self.status == STALLED

    @property
    def stopped_early(self) -> str | None:
        """Why a finished run stopped before its budget (its max_generations), else None."""
        return self.stop_reason if self.status == FINISHED else None


class EvolutionRun:
    """One run of one algorithm, bound to its store.

    ``reuse=False`` simulates every child again (the behaviour before results were reused);
    it exists to measure what reuse saves (`benchmarks/search_throughput.py`).
    """

    def __init__(self, config: RunConfig, seed: int, store: RunStore, *, reuse: bool = True) -> None:
        self.config = config
        self.seed = seed
        self.store = store
        self.repertoire = Repertoire(max_modules=config.limits.max_modules)
        self.rng = np.random.default_rng(seed)
        self.algorithm: SearchAlgorithm = ALGORITHM_CLASSES[config.algorithm](config, self.rng, self.repertoire)
        self.cache = ResultCache(config.eval_settings, enabled=reuse, redraw=config.evaluation.redraw)
        self.gen = 0
        self.evaluations = 0
        self.children = 0
        self.reused = 0
        self.idle = 0
        self.resumed_from: int | None = None
        self.recheck: Recheck | None = None
        cp = store.checkpoint()
        if cp is not None:
            self._restore(*cp)
            self.cache.load(store.results())
            self.recheck = store.recheck()

    def _restore(self, gen: int, state: dict[str, Any]) -> None:
        try:
            self.rng.bit_generator.state = state["rng"]
            self.algorithm.restore(state["algorithm"])
            self.repertoire.restore(state["repertoire"])
            self.evaluations = int(state["evaluations"])
            self.children = int(state.get("children", self.evaluations))
            self.reused = int(state.get("reused", 0))
            self.idle = int(state.get("idle", 0))
        except (KeyError, TypeError, ValueError, GenomeError) as exc:
            raise StoreError(f"{self.store.path}: checkpoint of generation {gen} is unreadable ({exc})") from None
        self.gen = gen + 1
        self.resumed_from = gen

    # ---- when to stop ------------------------------------------------------------------
    def ending(self) -> tuple[str, str | None] | None:
        """(status, reason) once the run must stop, None while it continues."""
        c = self.config
        if self.evaluations >= c.evaluations - c.evaluation.recheck_cost:
            return FINISHED, None
        if self.idle >= STALL_GENERATIONS:
            return STALLED, self._stall_reason()
        if c.max_generations is not None and self.gen >= c.max_generations:
            return FINISHED, (
                f"reached max_generations ({c.max_generations}) after {self.evaluations} of {c.evaluations} evaluations"
            )
        return None

    def _stall_reason(self) -> str:
        c = self.config
        why = "every child was identical to a robot already evaluated"
        if c.crossover == c.morphological_mutation == c.controller_mutation == 0:
            why = "crossover, morphological and controller mutation are all 0, so every child copies its parent"
        return (
            f"no new robot in {STALL_GENERATIONS} generations in a row ({why}); "
            f"stopped at generation {self.gen - 1} after {self.evaluations} of {c.evaluations} evaluations"
        )

    @property
    def done(self) -> bool:
        """True once the run must stop: budget spent, max_generations reached, or stalled."""
        return self.ending() is not None

    # ---- one generation ----------------------------------------------------------------
    def step(self, evaluator: Evaluator, on_evaluation: Callable[[EvaluationProgress], None] | None = None) -> Progress:
        """Run and commit one generation: ask, simulate what is new, tell, commit."""
        t0 = time.perf_counter()
        gen = self.gen
        batch = self.algorithm.ask()
        plan = self.cache.plan(batch)
        simulated, spent = self._simulate(evaluator, batch, plan, on_evaluation)
        new_results = self.cache.complete(plan, simulated, gen)
        results = self.cache.results(plan, simulated)
        self.algorithm.tell(batch, results)
        statuses = self.repertoire.add_batch(batch, results, gen)
        todo = len(plan.simulate)
        self.evaluations += spent
        self.children += len(batch)
        self.reused += plan.reused
        self.idle = 0 if todo else self.idle + 1
        stats = self.repertoire.stats()
        self.store.commit_generation(
            self._record(gen, batch, results, statuses, stats, plan, new_results, time.perf_counter() - t0)
        )
        self.gen += 1
        return Progress(
            gen, self.evaluations, self.config.evaluations, stats.max_fitness, stats.coverage, stats.qd_score,
            todo, plan.reused,
        )  # fmt: skip

    def _simulate(
        self,
        evaluator: Evaluator,
        batch: list[Genome],
        plan: BatchPlan,
        on_evaluation: Callable[[EvaluationProgress], None] | None,
    ) -> tuple[list[EvaluationResult], int]:
        """Simulate the children the plan does not reuse, reporting each that finishes; their
        results and the simulations made (a pruning run counts each world, search/pruning.py)."""
        base, gen, budget, todo = self.evaluations, self.gen, self.config.evaluations, len(plan.simulate)
        settings = self.config.evaluation.settings(gen)  # a redrawing run: this generation's K worlds
        genomes = [batch[i] for i in plan.simulate]
        pruning = self.config.evaluation.prune
        finished, cost = 0, 1 if pruning else self._cost
        planned = todo * self._cost if pruning else todo  # what `finished` counts to: worlds or robots

        def report(n: int) -> None:
            nonlocal finished
            finished += n
            if on_evaluation:
                on_evaluation(EvaluationProgress(gen, base + finished * cost, budget, finished, planned))

        if pruning:
            return simulate_pruned(evaluator, genomes, settings, self._elite_fitness, report)
        return evaluator.evaluate(genomes, settings, report), todo * self._cost

    def _elite_fitness(self, cell: Cell) -> float | None:
        """The fitness of the map's elite of `cell` before this generation (None: empty)."""
        elite = self.repertoire.cells.get(cell)
        return None if elite is None else elite.fitness

    @property
    def _cost(self) -> int:
        """Simulations a robot costs: K in a robust run's K worlds, else 1."""
        return max(1, self.config.evaluation.robust_count)

    def _checkpoint(self) -> dict[str, Any]:
        """Everything a resume needs to continue exactly (RNG, algorithm, repertoire, counters)."""
        return {
            "rng": self.rng.bit_generator.state,
            "evaluations": self.evaluations,
            "children": self.children,
            "reused": self.reused,
            "idle": self.idle,
            "algorithm": self.algorithm.state(),
            "repertoire": self.repertoire.state(),
        }

    def _record(
        self,
        gen: int,
        batch: list[Genome],
        results: list[EvaluationResult],
        statuses: list[AddStatus],
        stats: ArchiveStats,
        plan: BatchPlan,
        new_results: list[ResultRow],
        wall_time: float,
    ) -> GenerationRecord:
        """The generation as the store commits it, in one transaction."""
        valid = [r.fitness for r in results if r.fitness is not None and not is_pruned(r)]  # a bound is no fitness
        # The cells this batch improved, each with its final elite (a later robot of the
        # batch may have beaten an earlier one in the same cell).
        improved: set[Cell] = {(r.m, r.j) for r, s in zip(results, statuses) if s in (NEW, IMPROVED)}
        new_elites: list[Elite] = [e for cell, e in sorted(self.repertoire.cells.items()) if cell in improved]
        return GenerationRecord(
            gen=gen,
            evaluations=self.evaluations,
            max_fitness=max(valid) if valid else None,
            mean_fitness=float(np.mean(valid)) if valid else None,
            qd_score=stats.qd_score,
            coverage=stats.coverage,
            filled=stats.filled,
            invalid=sum(r.fitness is None for r in results),
            batch=len(batch),
            wall_time=wall_time,
            fitness_m_j=[(r.fitness, r.m, r.j) for r in results],
            population=dict(Counter(self.algorithm.population_descriptors())),
            new_elites=new_elites,
            checkpoint=self._checkpoint(),
            simulated=len(plan.simulate),
            reused=plan.reused,
            results=new_results,
        )

    def run(
        self,
        evaluator: Evaluator,
        on_generation: Callable[[Progress], None] | None = None,
        *,
        on_evaluation: Callable[[EvaluationProgress], None] | None = None,
        should_stop: Callable[[], bool] | None = None,
    ) -> RunSummary:
        """Run until the run must stop (see `ending`), then record how it ended in the store.

        ``on_generation`` is called after every committed generation, ``on_evaluation``
        after every finished simulation; when ``should_stop()`` turns true the run returns
        after the generation in flight, still RUNNING (it continues on resume).
        """
        while (end := self.ending()) is None:
            if should_stop and should_stop():
                return self.summary()
            p = self.step(evaluator, on_evaluation)
            if on_generation:
                on_generation(p)
        status, reason = end
        if self.config.evaluation.recheck:
            self.recheck = self._recheck(evaluator, on_evaluation)
        if status == STALLED:
            assert reason is not None
            self.store.mark_stalled(reason, self.recheck)
        else:
            self.store.mark_finished(reason, self.recheck)
        return self.summary()

    def _recheck(self, evaluator: Evaluator, on_evaluation: Callable[[EvaluationProgress], None] | None) -> Recheck:
        """Simulate the map's best again in the recheck's worlds (search/recheck.py)."""
        ev = self.config.evaluation
        base, todo = self.evaluations, min(ev.recheck_elites, len(self.repertoire))
        finished = 0

        def report(n: int) -> None:
            nonlocal finished
            finished += n
            if on_evaluation:
                done = base + finished * ev.recheck
                on_evaluation(EvaluationProgress(self.gen, done, self.config.evaluations, finished, todo))

        return recheck_best(self.repertoire, ev, self.evaluations, evaluator, report)

    def summary(self) -> RunSummary:
        """The run as it stands (after `run`, as it ended)."""
        stats = self.repertoire.stats()
        end = self.ending()
        return RunSummary(
            self.gen,
            self.evaluations,
            stats.max_fitness,
            stats.coverage,
            stats.qd_score,
            stats.filled,
            self.resumed_from,
            children=self.children,
            reused=self.reused,
            status=RUNNING if end is None else end[0],
            stop_reason=None if end is None else end[1],
            recheck=self.recheck,
        )
