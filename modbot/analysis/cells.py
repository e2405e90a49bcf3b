"""`modbot cells`: the filled cells of a run's repertoire, with the fitness of each elite
(and, for a run that rechecked its best, the recheck's fitness: search/recheck.py).

Cell counts follow the run's own grid (its stored max_modules), not the default 20.
"""

from __future__ import annotations

import os

from modbot.errors import ModbotError
from modbot.repertoire import Recheck, RunArchive
from modbot.storage import RunStore, open_archive

#: The orders of the listing: by cell, by the search's fitness, by the recheck's (rechecked first).
SORTS = ("cell", "fitness", "rechecked")


def cells_table(archive: RunArchive, sort: str = "cell", recheck: Recheck | None = None) -> list[str]:
    """Lines of the listing; the best cell is marked with '*', the recheck's first with '+'."""
    if sort == "rechecked" and recheck is None:
        raise ModbotError(f"--sort rechecked: the run {archive.run_dir} has no recheck (evaluation.recheck)")
    best = archive.best()
    n = archive.n_cells
    title = (
        f"run {archive.run_dir} ({archive.algorithm}, seed {archive.seed}, {archive.status}): "
        f"{len(archive.entries)} of {n} cells filled"
    )
    lines = [title]
    if not archive.entries:
        return [*lines, "  no elites yet"]
    cells = archive.filled() if sort == "fitness" else sorted(archive.entries)
    if recheck is not None and sort == "rechecked":
        first = [e.cell for e in recheck.elites]
        cells = first + [c for c in archive.filled() if c not in first]
    head = "  cell    fitness (m)  generation" + ("  rechecked (m)" if recheck is not None else "")
    lines.append(head)
    top = None if recheck is None or recheck.best is None else recheck.best.cell
    for cell in cells:
        e = archive.entries[cell]
        again = "" if recheck is None else f"  {_rechecked(recheck, cell):>13}"
        marks = [m for m, c in (("* best", best), ("+ best rechecked", top)) if c == cell]
        row = f"  {cell[0]:>2},{cell[1]:<3}  {e.fitness:>11.4f}  {e.generation:>10}{again}  {', '.join(marks)}"
        lines.append(row.rstrip())
    if recheck is not None:
        lines.append(f"rechecked: {recheck.heading} (search/recheck.py, docs/transfer.md)")
    lines.append(f"build one with: modbot assemble M,J --run {archive.run_dir}")
    return lines


def _rechecked(recheck: Recheck, cell: tuple[int, int]) -> str:
    e = recheck.of(cell)
    return "" if e is None else "invalid" if e.rechecked is None else f"{e.rechecked:.4f}"


def cell_listing(run: str | os.PathLike[str] | None, sort: str = "cell") -> list[str]:
    """The listing of the run in ``run`` (None: the newest run under ./runs/), by cell or by fitness."""
    if sort not in SORTS:
        raise ValueError(f"sort must be one of {SORTS}, got {sort!r}")
    archive = open_archive(run, newest=True)
    with RunStore.open(archive.run_dir) as store:
        recheck = store.recheck()
    return cells_table(archive, sort, recheck)
