"""A run's repertoire as stored, with where it came from: what `modbot cells`, `assemble`
and `play` pick an elite from. `modbot.storage.open_archive` builds one from a run folder."""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass
from pathlib import Path

from modbot.repertoire._archive import Repertoire
from modbot.repertoire._cells import Cell, CellError, format_cells, infeasible_reason
from modbot.repertoire._elite import Elite


@dataclass(frozen=True, kw_only=True)
class RunArchive:
    """The best elite of every filled cell of one run, and the run's identity.

    ``name`` is a short name for file names (see `modbot.storage.run_name`); feasibility and
    cell counts follow the run's own ``max_modules`` (the repertoire's).
    """

    run_dir: Path
    name: str
    algorithm: str
    seed: int
    status: str
    repertoire: Repertoire

    @property
    def entries(self) -> Mapping[Cell, Elite]:
        """Filled cell -> its elite (read-only)."""
        return self.repertoire.cells

    @property
    def max_modules(self) -> int:
        """The run's module limit (its grid is m + j <= max_modules)."""
        return self.repertoire.max_modules

    @property
    def n_cells(self) -> int:
        """Feasible cells of the run's grid."""
        return self.repertoire.n_cells

    def filled(self) -> list[Cell]:
        """Filled cells, best fitness first (ties by cell)."""
        return self.repertoire.filled()

    def best(self) -> Cell | None:
        """The cell of the run's best elite, None when it has none."""
        return self.repertoire.best()

    def elite(self, cell: Cell) -> Elite:
        """The elite of ``cell``.

        Raises CellError when the cell is infeasible for this run (saying why) or empty
        (naming the nearest filled cells and how to list them all).
        """
        m, j = cell
        reason = infeasible_reason(cell, self.max_modules)
        if reason is not None:
            raise CellError(f"cell {m},{j} is infeasible: {reason}")
        elite = self.repertoire.get(cell)
        if elite is None:
            if not len(self.repertoire):
                raise CellError(f"cell {m},{j} is empty: the run {self.run_dir} has no elites yet")
            near = self.repertoire.nearest(cell)
            raise CellError(
                f"cell {m},{j} is empty in {self.run_dir}; nearest filled cells: "
                f"{format_cells(near)} (list them all with: modbot cells --run {self.run_dir})"
            )
        return elite
