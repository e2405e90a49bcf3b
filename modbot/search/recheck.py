"""The recheck: at a robust run's end, its best elites simulated again in worlds its search
never saw (`evaluation.recheck`; repertoire/_recheck.py says why, docs/transfer.md what it
measured).

The `recheck_elites` best of the map (by the search's fitness) are simulated in `recheck`
worlds drawn from the run's distribution on a stream of their own (`EvaluationConfig.
recheck_settings`), through the run's evaluator (the same results with any workers or a Dask
cluster), and scored by the run's statistic. Their simulations come out of the run's budget:
the search stops `recheck_cost` short of it, so a rechecked run costs what an unrechecked one
of the same budget does.
"""

from __future__ import annotations

from modbot.config.schema import EvaluationConfig
from modbot.repertoire import Recheck, RecheckedElite, Repertoire, ranked
from modbot.search.evaluators import Evaluator, OnDone


def recheck_best(
    repertoire: Repertoire, evaluation: EvaluationConfig, searched: int, evaluator: Evaluator, on_done: OnDone | None
) -> Recheck:
    """Simulate the map's best in the recheck's worlds; `searched`: the search's simulations."""
    elites = [repertoire.cells[c] for c in repertoire.filled()[: evaluation.recheck_elites]]
    results = evaluator.evaluate([e.genome for e in elites], evaluation.recheck_settings(), on_done)
    pairs = zip(elites, results, strict=True)
    rechecked = [RecheckedElite(e.cell, e.generation, e.fitness, r.fitness, r.reason) for e, r in pairs]
    return Recheck(evaluation.recheck, searched, ranked(rechecked))
