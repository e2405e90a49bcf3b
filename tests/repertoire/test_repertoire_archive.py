"""The in-memory repertoire: statuses, read-only cells, statistics and checkpoint round trips."""

from __future__ import annotations

import math
from dataclasses import dataclass

import pytest

from modbot.errors import GenomeError
from modbot.genome import Genome, rect, servo
from modbot.genome.io import genome_to_dict
from modbot.repertoire import IMPROVED, NEW, NOT_ADDED, AddStatus, ArchiveStats, Elite, Repertoire


@dataclass(frozen=True)
class Result:
    """What the repertoire reads of an evaluation (any object with these three fields)."""

    fitness: float | None
    m: int
    j: int


def _genome(n_servos: int = 0) -> Genome:
    node = rect()
    for _ in range(n_servos):
        node = rect(0, **{"+x": servo((0.1, 1.0, 0.0, 0.0), 0, **{"+x": node})})
    return Genome(node)


def test_constructor_is_keyword_only_and_checks_the_grid_size() -> None:
    with pytest.raises(TypeError):
        Repertoire(20)  # type: ignore[misc]
    for bad in (0, -3, 2.5, True):
        with pytest.raises(ValueError, match="max_modules: expected an integer >= 1"):
            Repertoire(max_modules=bad)  # type: ignore[arg-type]
    rep = Repertoire(max_modules=5)
    assert rep.max_modules == 5 and rep.n_cells == 15 and len(rep) == 0


def test_add_statuses_are_strings_and_ties_keep_the_incumbent() -> None:
    rep = Repertoire(max_modules=5)
    g = _genome()
    assert rep.add(g, Result(0.5, 2, 1), 0) == NEW == "new"
    assert rep.add(g, Result(0.5, 2, 1), 1) == NOT_ADDED == "not_added"
    assert rep.add(g, Result(0.4, 2, 1), 1) is AddStatus.NOT_ADDED
    assert rep.add(g, Result(None, 1, 0), 1) == NOT_ADDED and (1, 0) not in rep
    assert rep.add(g, Result(0.7, 2, 1), 2) == IMPROVED == "improved"
    e = rep.get((2, 1))
    assert e is not None and e.fitness == 0.7 and e.generation == 2 and e.cell == (2, 1) and (e.m, e.j) == (2, 1)
    assert rep.get((1, 0)) is None


def test_a_robot_outside_the_grid_is_an_error_not_a_silent_drop() -> None:
    rep = Repertoire(max_modules=5)
    with pytest.raises(ValueError, match=r"cell 3,3 is outside the repertoire: m \+ j = 6"):
        rep.add(_genome(), Result(1.0, 3, 3), 0)
    assert len(rep) == 0
    assert rep.add(_genome(), Result(None, 3, 3), 0) == NOT_ADDED  # invalid robots are never placed


def test_batch_statuses_follow_insertion_order() -> None:
    rep = Repertoire()
    genomes = [_genome(), _genome(1), _genome(), _genome()]
    results = [Result(0.2, 1, 0), Result(0.3, 2, 1), Result(0.5, 1, 0), Result(0.1, 1, 0)]
    assert rep.add_batch(genomes, results, 4) == [NEW, NEW, IMPROVED, NOT_ADDED]
    assert rep.cells[(1, 0)].genome is genomes[2]
    with pytest.raises(ValueError, match="2 genomes but 1 results"):
        rep.add_batch(genomes[:2], results[:1], 5)


def test_cells_are_read_only() -> None:
    rep = Repertoire()
    rep.add(_genome(), Result(0.2, 1, 0), 0)
    with pytest.raises(TypeError):
        rep.cells[(1, 0)] = rep.cells[(1, 0)]  # type: ignore[index]
    with pytest.raises(AttributeError):
        rep.cells[(1, 0)].fitness = 3.0  # type: ignore[misc]


def test_filled_best_nearest_and_iteration() -> None:
    rep = Repertoire(max_modules=5)
    assert rep.best() is None and rep.filled() == []
    for cell, f in {(1, 0): 0.2, (3, 1): 0.9, (2, 2): 0.9, (1, 4): 0.1}.items():
        rep.add(_genome(), Result(f, *cell), 0)
    assert rep.filled() == [(2, 2), (3, 1), (1, 0), (1, 4)]  # best first, ties by cell
    assert rep.best() == (2, 2)
    assert rep.nearest((1, 1), k=2) == [(1, 0), (2, 2)]
    assert list(rep) == [(1, 0), (1, 4), (2, 2), (3, 1)]


def test_stats_are_an_immutable_record_independent_of_insertion_order() -> None:
    empty = Repertoire(max_modules=5).stats()
    assert empty == ArchiveStats(
        filled=0, coverage=0.0, qd_score=0.0, max_fitness=None, mean_fitness=None, norm_qd_score=0.0
    )
    fits = {(1, 0): 0.1, (1, 1): 0.2, (2, 0): 0.3, (3, 2): 1e-17}
    a, b = Repertoire(max_modules=5), Repertoire(max_modules=5)
    for cell, f in fits.items():
        a.add(_genome(), Result(f, *cell), 0)
    for cell, f in reversed(list(fits.items())):
        b.add(_genome(), Result(f, *cell), 0)
    s = a.stats()
    assert s == b.stats()
    assert s.filled == 4 and s.coverage == 4 / 15
    assert s.qd_score == math.fsum(fits.values()) and s.norm_qd_score == s.qd_score / 15
    assert s.max_fitness == 0.3 and s.mean_fitness == pytest.approx(0.6 / 4)
    with pytest.raises(AttributeError):
        s.filled = 3  # type: ignore[misc]


def test_state_and_restore_round_trip() -> None:
    rep = Repertoire(max_modules=5)
    rep.add(_genome(1), Result(0.25, 2, 1), 3)
    rep.add(_genome(), Result(0.75, 1, 0), 7)
    state = rep.state()
    assert [row[:4] for row in state] == [[1, 0, 7, 0.75], [2, 1, 3, 0.25]]  # sorted by cell
    back = Repertoire(max_modules=5)
    back.add(_genome(), Result(9.0, 4, 0), 0)  # restore replaces, it does not merge
    back.restore(state)
    assert back.stats() == rep.stats() and back.state() == state
    assert sorted(back.cells) == [(1, 0), (2, 1)] and back.cells[(2, 1)].generation == 3
    assert genome_to_dict(back.cells[(2, 1)].genome) == genome_to_dict(rep.cells[(2, 1)].genome)


@pytest.mark.parametrize(
    "row, error",
    [
        ([1, 0, 0, 0.5], ValueError),  # a field missing
        ([1.5, 0, 0, 0.5, None], TypeError),  # m not an integer
        ([1, 0, "3", 0.5, None], TypeError),  # generation not an integer
        ([1, 0, 0, "fast", None], TypeError),  # fitness not a number
        ([1, 0, 0, float("inf"), None], ValueError),  # fitness not finite
        ([3, 3, 0, 0.5, None], ValueError),  # outside the 5-module grid
        ([1, 0, 0, 0.5, {"format": "other"}], GenomeError),  # not a genome
    ],
)
def test_restore_rejects_malformed_rows_and_keeps_the_contents(row: list, error: type[Exception]) -> None:
    rep = Repertoire(max_modules=5)
    rep.add(_genome(), Result(0.1, 2, 0), 0)
    good = rep.state()
    genome = genome_to_dict(_genome())
    bad = [r if r is not None else genome for r in row]
    with pytest.raises(error):
        rep.restore([*good, bad])
    assert rep.state() == good


def test_restore_rejects_a_cell_given_twice() -> None:
    rep = Repertoire()
    rep.add(_genome(), Result(0.1, 2, 0), 0)
    with pytest.raises(ValueError, match="cell 2,0 is given twice"):
        rep.restore(rep.state() * 2)


def test_from_elites() -> None:
    elites = [
        Elite(cell=(1, 0), fitness=0.5, generation=1, genome=_genome()),
        Elite(cell=(2, 3), fitness=0.7, generation=2, genome=_genome()),
    ]
    rep = Repertoire.from_elites(elites, max_modules=5)
    assert sorted(rep.cells) == [(1, 0), (2, 3)] and rep.cells[(2, 3)] is elites[1]
    with pytest.raises(ValueError, match="outside the repertoire"):
        Repertoire.from_elites([Elite(cell=(4, 2), fitness=0.1, generation=0, genome=_genome())], max_modules=5)
    with pytest.raises(TypeError):
        Elite((1, 0), 0.5, 1, _genome())  # type: ignore[misc]  # keyword-only
