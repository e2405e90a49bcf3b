"""The elite record: the one type for "the best robot of a cell" everywhere in modbot."""

from __future__ import annotations

from dataclasses import dataclass

from modbot.genome.tree import Genome
from modbot.repertoire._cells import Cell


@dataclass(frozen=True, kw_only=True, eq=False)
class Elite:
    """The best robot found for one cell: what the repertoire keeps, the run store records
    and `modbot assemble` builds. ``generation`` is when it entered its cell."""

    cell: Cell
    fitness: float
    generation: int
    genome: Genome

    @property
    def m(self) -> int:
        """Non-movable modules (root included)."""
        return self.cell[0]

    @property
    def j(self) -> int:
        """Joint modules."""
        return self.cell[1]
