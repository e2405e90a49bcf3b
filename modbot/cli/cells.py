"""`modbot cells`: the filled cells of a run's repertoire, with the fitness of each elite.

Cell counts follow the run's own grid (its stored max_modules), not the default 20.
"""

from __future__ import annotations

import argparse
from pathlib import Path
from typing import TYPE_CHECKING

if TYPE_CHECKING:
    from modbot.repertoire import RunArchive


def cells_table(archive: RunArchive, sort: str = "cell") -> list[str]:
    """Lines of the listing; the best cell is marked with '*'."""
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
    lines.append("  cell    fitness (m)  generation")
    for cell in cells:
        e = archive.entries[cell]
        mark = "  * best" if cell == best else ""
        lines.append(f"  {cell[0]:>2},{cell[1]:<3}  {e.fitness:>11.4f}  {e.generation:>10}{mark}")
    lines.append(f"build one with: modbot assemble M,J --run {archive.run_dir}")
    return lines


def _cells(args: argparse.Namespace) -> int:
    from modbot.storage import open_archive

    archive = open_archive(args.run, newest=True)
    print("\n".join(cells_table(archive, args.sort)))
    return 0


def register(sub: argparse._SubParsersAction[argparse.ArgumentParser]) -> None:
    p = sub.add_parser(
        "cells",
        help="list the filled cells M,J of a run's repertoire with their fitness",
        description="List the filled cells M,J of a run's repertoire (M non-movable modules, the root "
        "included, and J joints), the fitness and generation of each elite, the best one marked. Any "
        "cell can then be built (modbot assemble M,J), watched (modbot view M,J / modbot video M,J) or "
        "played (modbot play M,J).",
    )
    p.add_argument(
        "--run",
        type=Path,
        default=None,
        help="run folder (default: the newest run under ./runs/); for an experiment name one run, "
        "e.g. OUT/map-elites/rep-03",
    )
    p.add_argument(
        "--sort", choices=("cell", "fitness"), default="cell", help="order of the listing (default: by cell)"
    )
    p.set_defaults(func=_cells)
