"""A run store's tables as plain rows: what `modbot export` writes and `Run.history()`
returns. Every value is read through the store's typed, checked reads, so a damaged store
is a StoreError here, never a half-written table; the columns are documented in
docs/export.md."""

from __future__ import annotations

import json
import math
from dataclasses import dataclass
from typing import Any

from modbot.genome.io import genome_to_dict
from modbot.storage.run_store import RunStore
from modbot.storage.schema import GENERATION_COLUMNS

#: The tables `modbot export` writes, in order.
TABLE_NAMES = ("generations", "evaluations", "elites")
EVALUATION_COLUMNS = ("gen", "idx", "fitness", "m", "j")
ELITE_COLUMNS = ("m", "j", "fitness", "generation", "genome_modules", "genome")
#: The type of the columns that are not floats.
COLUMN_KINDS = {
    **dict.fromkeys(("gen", "evaluations", "filled", "invalid", "batch", "simulated", "reused"), "int"),
    **dict.fromkeys(("idx", "m", "j", "generation", "genome_modules"), "int"),
    "genome": "str",
}


@dataclass(frozen=True)
class Table:
    """One table: its name, its column names and its rows (None where a value is missing:
    the fitness of an invalid robot, the max and mean fitness of an all-invalid generation)."""

    name: str
    columns: tuple[str, ...]
    rows: list[tuple[Any, ...]]

    def kind(self, column: str) -> str:
        """``int``, ``float`` or ``str``: the type of every value of a column (or None)."""
        return COLUMN_KINDS.get(column, "float")

    def records(self) -> list[dict[str, Any]]:
        """The rows as dictionaries, column name -> value."""
        return [dict(zip(self.columns, row)) for row in self.rows]


def _value(v: Any) -> Any:
    return None if isinstance(v, float) and math.isnan(v) else v


def generations_table(store: RunStore) -> Table:
    """One row per committed generation: cumulative simulations, fitness, coverage, QD-score..."""
    a = store.generation_arrays()
    cols = [getattr(a, c).tolist() for c in GENERATION_COLUMNS]
    rows = [tuple(_value(v) for v in row) for row in zip(*cols)]
    return Table("generations", GENERATION_COLUMNS, rows)


def evaluations_table(store: RunStore) -> Table:
    """One row per child evaluated (simulated or given a reused result), in order."""
    return Table("evaluations", EVALUATION_COLUMNS, [tuple(r) for r in store.evaluations()])


def elites_table(store: RunStore) -> Table:
    """One row per filled cell: its best elite, with its genome as JSON (what a genome file holds)."""
    rows = [
        (
            e.cell[0],
            e.cell[1],
            e.fitness,
            e.generation,
            e.genome.size(),
            json.dumps(genome_to_dict(e.genome), sort_keys=True, separators=(",", ":")),
        )
        for e in store.elites().values()
    ]
    return Table("elites", ELITE_COLUMNS, rows)


def run_tables(store: RunStore) -> list[Table]:
    """Every exported table of a run, read at once (one consistent view of the store, its
    metadata checked)."""
    with store.snapshot():
        store.info()  # the metadata too: a damaged one is an error, not an export of a guess
        return [generations_table(store), evaluations_table(store), elites_table(store)]
