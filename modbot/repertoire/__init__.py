"""The repertoire and its cells: one home for the (m, j) grid of paper §III-A, eq. 3.

- cells: `Cell`, `feasible_cells`, `cell_count`, `is_feasible`, `infeasible_reason` (the one
  feasibility rule), `feasible_mask`, `cell_array`, `nearest_cells`, `parse_cell`, `as_cell`,
  `format_cells`, `CellError`
- `Elite`: the best robot of a cell (in memory, in the store, in `modbot assemble`)
- `Repertoire(*, max_modules)`: the in-memory best-per-cell archive; `add` / `add_batch`
  return `AddStatus` (NEW, IMPROVED, NOT_ADDED); `stats()` -> `ArchiveStats`
- `RunArchive`: a run's stored repertoire with its provenance
- `Recheck`, `RecheckedElite`: a run's best simulated again in worlds its search never saw
  (`recheck_from_dict` reads the stored form, `ranked` orders them)

It imports only `modbot.genome` (and `modbot.errors`): search, storage, analysis, assembly
and the CLI import it, never the other way round.
"""

from modbot.repertoire._archive import (
    IMPROVED,
    NEW,
    NOT_ADDED,
    AddStatus,
    ArchiveStats,
    Evaluated,
    Repertoire,
)
from modbot.repertoire._cells import (
    Cell,
    CellError,
    as_cell,
    cell_array,
    cell_count,
    feasible_cells,
    feasible_mask,
    format_cells,
    infeasible_reason,
    is_feasible,
    nearest_cells,
    parse_cell,
)
from modbot.repertoire._elite import Elite
from modbot.repertoire._recheck import Recheck, RecheckedElite, ranked, recheck_from_dict
from modbot.repertoire._run import RunArchive

__all__ = [
    "IMPROVED",
    "NEW",
    "NOT_ADDED",
    "AddStatus",
    "ArchiveStats",
    "Cell",
    "CellError",
    "Elite",
    "Evaluated",
    "Recheck",
    "RecheckedElite",
    "Repertoire",
    "RunArchive",
    "as_cell",
    "cell_array",
    "cell_count",
    "feasible_cells",
    "feasible_mask",
    "format_cells",
    "infeasible_reason",
    "is_feasible",
    "nearest_cells",
    "parse_cell",
    "ranked",
    "recheck_from_dict",
]
