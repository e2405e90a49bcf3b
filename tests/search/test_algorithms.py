"""The algorithms' pieces against hand-computed values."""

from __future__ import annotations

import numpy as np
import pytest
from scipy import stats

from modbot.config import resolve_config
from modbot.genome import Genome, rect, servo
from modbot.repertoire import IMPROVED, NEW, NOT_ADDED
from modbot.search import Repertoire, feasible_cells
from modbot.search.base import Individual
from modbot.search.map_elites import MapElites
from modbot.search.nsga2 import diversity, objectives, rank_and_crowding, select_survivors
from modbot.search.selection import tournament
from modbot.simulation.evaluate import EvaluationResult


def _ind(fitness: float | None, m: int, j: int) -> Individual:
    return Individual(Genome(rect()), EvaluationResult(fitness, m, j, m + j))


def test_feasible_cells_are_210() -> None:
    cells = feasible_cells()
    assert len(cells) == 210 == len(set(cells))
    assert all(m >= 1 and j >= 0 and m + j <= 20 for m, j in cells)
    assert (20, 0) in cells and (1, 19) in cells and (1, 20) not in cells and (0, 3) not in cells


def test_diversity_against_hand_values() -> None:
    # m = (1, 2, 4): D(1) = mean(0, 1-e^-1, 1-e^-3); D(2) = mean(1-e^-1, 0, 1-e^-2); ...
    d = diversity(np.array([1, 2, 4]))
    e = np.exp
    expected = [
        (0 + (1 - e(-1)) + (1 - e(-3))) / 3,
        ((1 - e(-1)) + 0 + (1 - e(-2))) / 3,
        ((1 - e(-3)) + (1 - e(-2)) + 0) / 3,
    ]
    np.testing.assert_allclose(d, expected, rtol=1e-12)
    assert diversity(np.array([5, 5, 5])).tolist() == [0.0, 0.0, 0.0]


def test_objectives_use_fitness_and_both_descriptors() -> None:
    pop = [_ind(1.0, 1, 0), _ind(None, 3, 2), _ind(0.5, 1, 2)]
    obj = objectives(pop)
    assert obj[:, 0].tolist() == [1.0, -1.0, 0.5]
    np.testing.assert_allclose(obj[:, 1], diversity(np.array([1, 3, 1])))
    np.testing.assert_allclose(obj[:, 2], diversity(np.array([0, 2, 2])))


def test_non_dominated_selection_on_hand_made_population() -> None:
    # Same descriptors everywhere -> D_m = D_j = 0 for all; selection reduces to fitness order,
    # i.e. fronts are single fitness levels.
    pop = [_ind(f, 2, 2) for f in (0.1, 0.9, 0.5, 0.3)]
    rank, _ = rank_and_crowding(pop)
    assert rank.tolist() == [3, 0, 1, 2]
    kept = select_survivors(pop, 2)
    assert sorted(i.result.fitness for i in kept) == [0.5, 0.9]


def test_diverse_but_unfit_member_survives() -> None:
    # Three clones with m=1 and one outlier m=10 that is the least fit: the outlier has the
    # highest D_m, so it is non-dominated and survives; among the clones the fittest survives.
    pop = [_ind(0.9, 1, 1), _ind(0.8, 1, 1), _ind(0.7, 1, 1), _ind(0.1, 10, 1)]
    rank, _crowd = rank_and_crowding(pop)
    assert rank[0] == 0 and rank[3] == 0 and rank[1] > 0
    kept = select_survivors(pop, 2)
    assert {(i.result.fitness, i.result.m) for i in kept} == {(0.9, 1), (0.1, 10)}


def test_repertoire_insertion() -> None:
    rep = Repertoire()
    g = Genome(rect())
    assert rep.add(g, EvaluationResult(0.5, 2, 1, 3), 0) == NEW
    assert rep.add(g, EvaluationResult(0.4, 2, 1, 3), 1) == NOT_ADDED
    assert rep.add(g, EvaluationResult(0.5, 2, 1, 3), 1) == NOT_ADDED  # ties keep the incumbent
    assert rep.cells[(2, 1)].generation == 0
    assert rep.add(g, EvaluationResult(0.7, 2, 1, 3), 2) == IMPROVED
    assert rep.add(g, EvaluationResult(None, 3, 1, 4, "unstable"), 2) == NOT_ADDED
    assert rep.add(g, EvaluationResult(0.2, 1, 0, 1), 2) == NEW
    s = rep.stats()
    assert s.filled == 2 and s.coverage == 2 / 210
    assert s.qd_score == pytest.approx(0.9) and s.max_fitness == 0.7
    assert rep.cells[(2, 1)].fitness == 0.7 and rep.cells[(2, 1)].generation == 2


def test_tournament_selection_statistics() -> None:
    """Size-2 tournament with replacement: P(k-th worst of n wins) = (2k - 1) / n^2."""
    rng = np.random.default_rng(7)
    scores = [0.3, 0.1, 0.4, 0.2]  # ranks from the bottom: 3, 1, 4, 2
    n, draws = len(scores), 40_000
    counts = np.bincount([tournament(scores, 2, rng) for _ in range(draws)], minlength=n)
    ranks = np.array([3, 1, 4, 2])
    expected = draws * (2 * ranks - 1) / n**2
    assert stats.chisquare(counts, expected).pvalue > 1e-3
    # and it really prefers the best: the best wins 7/16, the worst 1/16
    assert counts[2] > 5 * counts[1]


def test_map_elites_selects_uniformly_from_filled_cells() -> None:
    cfg = resolve_config(
        "map-elites",
        {
            "initial_population": 4,
            "batch_size": 4,
            "crossover": 0.0,
            "morphological_mutation": 0.0,
            "controller_mutation": 0.0,
        },
    )
    rep = Repertoire()
    me = MapElites(cfg, np.random.default_rng(0), rep)
    first = me.ask(100)
    assert len(first) == 4  # the initial random batch
    a = Genome(rect(**{"+x": servo((0.1, 1.0, 0.0, 0.0))}))
    b = Genome(rect(**{"+y": rect()}))
    rep.add(a, EvaluationResult(1.0, 1, 1, 2), 0)
    rep.add(b, EvaluationResult(0.1, 2, 0, 2), 0)
    me.tell(first, [EvaluationResult(None, 1, 0, 1)] * 4)
    kids = [k for _ in range(200) for k in me.ask(4)]
    from_a = sum(k.size() == 2 and k.root.children.get("+x") is not None for k in kids)
    assert 0.4 < from_a / len(kids) < 0.6  # uniform over cells, not fitness-proportional
    assert me.ask(3) and len(me.ask(3)) == 3  # budget truncates the batch
