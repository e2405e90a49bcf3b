"""The cells of the repertoire: the (m, j) grid of paper §III-A, eq. 3 and its one feasibility rule.

A cell is (m, j): m non-movable modules (the root Rect included, so m >= 1) and j >= 0
joint modules; a robot has at most ``max_modules`` modules, so m + j <= max_modules.
`infeasible_reason` is the only place that rule is written; everything else (the cell
list, counts, masks, the text and image heatmaps) asks it.
"""

from __future__ import annotations

import re
from collections.abc import Collection, Iterable, Mapping

import numpy as np

from modbot.errors import ModbotError
from modbot.genome.library import MAX_MODULES

#: A repertoire cell: (non-movable modules, joint modules).
Cell = tuple[int, int]

_CELL_RE = re.compile(r"^\s*\(?\s*(-?\d+)\s*[,x ]\s*(-?\d+)\s*\)?\s*$")


class CellError(ModbotError):
    """A cell argument is malformed, infeasible, or names a cell the repertoire has not filled."""


def infeasible_reason(cell: Cell, max_modules: int = MAX_MODULES) -> str | None:
    """Why no robot of at most ``max_modules`` modules can fall in ``cell``, or None if one can."""
    m, j = cell
    if m < 1:
        return f"m = {m} but every robot has at least one non-movable module (its root Rect), so m >= 1"
    if j < 0:
        return f"j = {j} but a robot cannot have a negative number of joints, so j >= 0"
    if m + j > max_modules:
        return f"m + j = {m + j} but a robot has at most {max_modules} modules, so m + j <= {max_modules}"
    return None


def is_feasible(cell: Cell, max_modules: int = MAX_MODULES) -> bool:
    """True when some robot of at most ``max_modules`` modules has these descriptors."""
    return infeasible_reason(cell, max_modules) is None


def feasible_cells(max_modules: int = MAX_MODULES) -> list[Cell]:
    """Every feasible cell, sorted by (m, j): 210 for the paper's 20 modules."""
    span = range(max_modules + 1)
    return [(m, j) for m in span for j in span if is_feasible((m, j), max_modules)]


def cell_count(max_modules: int = MAX_MODULES) -> int:
    """How many feasible cells the grid has (the denominator of coverage)."""
    return len(feasible_cells(max_modules))


def feasible_mask(max_modules: int = MAX_MODULES) -> np.ndarray:
    """(max_modules, max_modules) bool array indexed [m - 1, j]: True where the cell is feasible."""
    mask = np.zeros((max_modules, max_modules), dtype=bool)
    for m, j in feasible_cells(max_modules):
        mask[m - 1, j] = True
    return mask


def cell_array(values: Mapping[Cell, float], max_modules: int = MAX_MODULES) -> np.ndarray:
    """(max_modules, max_modules) float array indexed [m - 1, j]: the value of each feasible
    cell that has one, nan elsewhere (cells outside the grid are left out)."""
    out = np.full((max_modules, max_modules), np.nan)
    for cell, value in values.items():
        if is_feasible(cell, max_modules):
            out[cell[0] - 1, cell[1]] = value
    return out


def nearest_cells(cell: Cell, filled: Iterable[Cell], k: int = 3) -> list[Cell]:
    """The k cells of ``filled`` closest to ``cell`` by |dm| + |dj| (ties broken by m, then j)."""
    m, j = cell
    return sorted(filled, key=lambda c: (abs(c[0] - m) + abs(c[1] - j), c))[:k]


def parse_cell(text: str) -> Cell:
    """`"3,2"` -> (3, 2); also accepts `(3, 2)` and `3x2`. CellError says what a cell looks like.

    Feasibility is not checked here: it depends on the run's ``max_modules``.
    """
    match = _CELL_RE.match(text) if len(text) <= 40 else None  # a cell is a few digits, never thousands
    if not match or len(match.group(1)) > 6 or len(match.group(2)) > 6:
        shown = text if len(text) <= 40 else text[:37] + "..."
        raise CellError(f"cannot read cell {shown!r}: write it as M,J (non-movable modules, joints), e.g. 3,2")
    return int(match.group(1)), int(match.group(2))


def as_cell(cell: object) -> Cell:
    """A cell given as text (`parse_cell`) or as a pair of whole numbers ``(m, j)``, checked
    the same way (at most 6 digits each); CellError otherwise."""
    if isinstance(cell, str):
        return parse_cell(cell)
    if (
        isinstance(cell, tuple | list)
        and len(cell) == 2
        and all(isinstance(v, int) and not isinstance(v, bool) and abs(v) < 10**6 for v in cell)
    ):
        return int(cell[0]), int(cell[1])
    shown = str(cell) if len(str(cell)) <= 40 else str(cell)[:37] + "..."
    raise CellError(f"cannot read cell {shown!r}: give it as (m, j), two whole numbers, or as 'M,J'")


def format_cells(cells: Collection[Cell]) -> str:
    """`[(2, 2), (3, 1)]` -> `"2,2, 3,1"`, the way a user types cells."""
    return ", ".join(f"{m},{j}" for m, j in cells)
