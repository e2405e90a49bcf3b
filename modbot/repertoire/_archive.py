"""The repertoire: a grid over (m, j) keeping the best robot ever seen per cell (paper §III-A, eq. 3).

Every run has one. MAP-Elites searches from it; for the EA and NSGA-II it is the
projection of every evaluated robot, as the paper does. The cells are read-only from the
outside: robots enter through `add` / `add_batch`, a checkpoint comes back through
`restore`, a stored repertoire through `from_elites`.
"""

from __future__ import annotations

import math
from collections.abc import Iterable, Iterator, Mapping, Sequence
from dataclasses import dataclass
from enum import StrEnum
from types import MappingProxyType
from typing import Any, Protocol

from modbot.genome.io import genome_from_dict, genome_to_dict
from modbot.genome.library import MAX_MODULES
from modbot.genome.tree import Genome
from modbot.repertoire._cells import Cell, cell_count, infeasible_reason, nearest_cells
from modbot.repertoire._elite import Elite


class AddStatus(StrEnum):
    """What `Repertoire.add` did with a robot (compares equal to its string value)."""

    NEW = "new"  #: the robot filled an empty cell
    IMPROVED = "improved"  #: it beat the cell's elite
    NOT_ADDED = "not_added"  #: invalid, or no better than the cell's elite (ties keep the incumbent)


NEW, IMPROVED, NOT_ADDED = AddStatus.NEW, AddStatus.IMPROVED, AddStatus.NOT_ADDED


class Evaluated(Protocol):
    """What the repertoire reads of an evaluation (`simulation.EvaluationResult` is one)."""

    @property
    def fitness(self) -> float | None:
        """The objective; None for an invalid (unstable) robot."""

    @property
    def m(self) -> int:
        """Non-movable modules of the realised body."""

    @property
    def j(self) -> int:
        """Joint modules of the realised body."""


@dataclass(frozen=True)
class ArchiveStats:
    """Summary of a repertoire: filled cells, coverage, QD-score and objective range.

    ``coverage`` is filled / feasible cells; ``norm_qd_score`` is the QD-score per feasible
    cell; max and mean fitness are None while the repertoire is empty.
    """

    filled: int
    coverage: float
    qd_score: float
    max_fitness: float | None
    mean_fitness: float | None
    norm_qd_score: float = 0.0


class Repertoire:
    """Best-per-cell archive over the (m, j) grid of robots of at most ``max_modules`` modules.

    ``cells`` maps each filled cell to its `Elite` (a read-only view). `add` raises
    ValueError for a robot whose descriptors lie outside the grid: the genome limits keep
    every robot inside it, so such a robot is a bug, not a result to drop silently.
    """

    def __init__(self, *, max_modules: int = MAX_MODULES) -> None:
        if isinstance(max_modules, bool) or not isinstance(max_modules, int) or max_modules < 1:
            raise ValueError(f"max_modules: expected an integer >= 1, got {max_modules!r}")
        self.max_modules = max_modules
        self.n_cells = cell_count(max_modules)
        self._cells: dict[Cell, Elite] = {}

    @classmethod
    def from_elites(cls, elites: Iterable[Elite], *, max_modules: int = MAX_MODULES) -> Repertoire:
        """A repertoire holding exactly these elites (one per cell); ValueError otherwise."""
        rep = cls(max_modules=max_modules)
        for e in elites:
            rep._put(e)
        return rep

    # ---- reading ---------------------------------------------------------------------
    @property
    def cells(self) -> Mapping[Cell, Elite]:
        """Filled cell -> its elite (read-only)."""
        return MappingProxyType(self._cells)

    def get(self, cell: Cell) -> Elite | None:
        """The elite of ``cell``, or None when it is empty (or infeasible)."""
        return self._cells.get(cell)

    def filled(self) -> list[Cell]:
        """Filled cells, best fitness first (ties by cell)."""
        return sorted(self._cells, key=lambda c: (-self._cells[c].fitness, c))

    def best(self) -> Cell | None:
        """The cell of the best elite, None when empty."""
        cells = self.filled()
        return cells[0] if cells else None

    def nearest(self, cell: Cell, k: int = 3) -> list[Cell]:
        """The k filled cells closest to ``cell`` (see `nearest_cells`)."""
        return nearest_cells(cell, self._cells, k)

    def stats(self) -> ArchiveStats:
        """Filled cells, coverage, QD-score and fitness range, independent of insertion order."""
        fits = [e.fitness for e in self._cells.values()]
        # fsum is exactly rounded, so the score does not depend on insertion order
        # (a resumed run rebuilds the cells in another order than it filled them).
        qd = math.fsum(fits)
        return ArchiveStats(
            filled=len(fits),
            coverage=len(fits) / self.n_cells,
            qd_score=qd,
            max_fitness=max(fits) if fits else None,
            mean_fitness=qd / len(fits) if fits else None,
            norm_qd_score=qd / self.n_cells,
        )

    def __len__(self) -> int:
        return len(self._cells)

    def __contains__(self, cell: object) -> bool:
        return cell in self._cells

    def __iter__(self) -> Iterator[Cell]:
        return iter(sorted(self._cells))

    # ---- adding ----------------------------------------------------------------------
    def add(self, genome: Genome, result: Evaluated, generation: int) -> AddStatus:
        """Insert one evaluated robot; NEW, IMPROVED or NOT_ADDED (invalid or not better)."""
        if result.fitness is None:
            return NOT_ADDED
        cell = (result.m, result.j)
        self._check(cell)
        old = self._cells.get(cell)
        if old is not None and result.fitness <= old.fitness:
            return NOT_ADDED
        self._cells[cell] = Elite(cell=cell, fitness=float(result.fitness), generation=generation, genome=genome)
        return NEW if old is None else IMPROVED

    def add_batch(self, genomes: Sequence[Genome], results: Sequence[Evaluated], generation: int) -> list[AddStatus]:
        """Insert a batch in order; the status of each robot (a later one can beat an earlier)."""
        if len(genomes) != len(results):
            raise ValueError(f"add_batch: {len(genomes)} genomes but {len(results)} results")
        return [self.add(g, r, generation) for g, r in zip(genomes, results)]

    # ---- checkpoints -----------------------------------------------------------------
    def state(self) -> list[list[Any]]:
        """JSON-able contents, sorted by cell: ``[m, j, generation, fitness, genome dict]`` rows."""
        return [[m, j, e.generation, e.fitness, genome_to_dict(e.genome)] for (m, j), e in sorted(self._cells.items())]

    def restore(self, state: Sequence[Sequence[Any]]) -> None:
        """Replace the contents with what `state` returned.

        Raises ValueError/TypeError/KeyError for malformed rows (the run loop reports them as
        an unreadable checkpoint) and GenomeError for a malformed genome; on error the
        repertoire is left as it was.
        """
        rebuilt = Repertoire(max_modules=self.max_modules)
        for row in state:
            m, j, gen, fit, genome = row
            rebuilt._put(
                Elite(
                    cell=(_as_int(m, "m"), _as_int(j, "j")),
                    generation=_as_int(gen, "generation"),
                    fitness=_as_fitness(fit),
                    genome=genome_from_dict(genome),
                )
            )
        self._cells = rebuilt._cells

    def _check(self, cell: Cell) -> None:
        reason = infeasible_reason(cell, self.max_modules)
        if reason is not None:
            raise ValueError(f"cell {cell[0]},{cell[1]} is outside the repertoire: {reason}")

    def _put(self, elite: Elite) -> None:
        self._check(elite.cell)
        if elite.cell in self._cells:
            raise ValueError(f"cell {elite.m},{elite.j} is given twice")
        self._cells[elite.cell] = elite


def _as_int(value: Any, what: str) -> int:
    if isinstance(value, bool) or not isinstance(value, int):
        raise TypeError(f"{what}: expected an integer, got {value!r}")
    return value


def _as_fitness(value: Any) -> float:
    if isinstance(value, bool) or not isinstance(value, (int, float)):
        raise TypeError(f"fitness: expected a number, got {value!r}")
    if not math.isfinite(value):
        raise ValueError(f"fitness: expected a finite number, got {value!r}")
    return float(value)
