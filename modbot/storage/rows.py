"""Typed rows of a run store and the checks that turn raw SQLite values into them.

SQLite keeps whatever a column is given (an edited store can hold text where a number
belongs), so every read converts and checks its values here and raises StoreError naming
the table, the row and the column, never a TypeError from deep inside a caller.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any, NamedTuple, TypedDict

import numpy as np

from modbot.errors import StoreError
from modbot.storage.schema import SCHEMA_VERSION
from modbot.validation import excerpt


class GenerationRow(TypedDict):
    """One row of the generations table (max/mean fitness are None when all were invalid).

    ``evaluations`` is the cumulative number of simulations; the per-generation counts of
    children simulated and reused are in `GenerationArrays` (``simulated``, ``reused``).
    """

    gen: int
    evaluations: int
    max_fitness: float | None
    mean_fitness: float | None
    qd_score: float
    coverage: float
    filled: int
    invalid: int
    batch: int
    wall_time: float


class ResultRow(NamedTuple):
    """One distinct robot the run simulated: the hash of its canonical genome and evaluation
    settings, the generation it was simulated in, and its result (fitness None = invalid)."""

    key: bytes
    gen: int
    fitness: float | None
    m: int
    j: int
    size: int
    reason: str


class EvaluationRow(NamedTuple):
    """One evaluated robot: its generation, index in the batch, fitness (None = invalid), m, j."""

    gen: int
    idx: int
    fitness: float | None
    m: int
    j: int


@dataclass(frozen=True)
class PopulationRow:
    """How many members of a generation's population fell in cell (m, j)."""

    gen: int
    m: int
    j: int
    count: int


@dataclass(frozen=True, kw_only=True)
class RunInfo:
    """What identifies a run and bounds its repertoire, read from the store's metadata.

    ``budget`` is the configured evaluation count (None when the config has none) and
    ``max_modules`` the run's module limit (20, the paper's, when the config has none);
    ``stop_reason`` says why an ended run stopped before its budget (None otherwise).
    """

    algorithm: str
    seed: int
    status: str
    created: float | None
    modbot_version: str | None
    budget: int | None
    max_modules: int
    stop_reason: str | None = None
    schema_version: int = SCHEMA_VERSION


@dataclass(frozen=True, kw_only=True)
class GenerationArrays:
    """The generations table as aligned columns (index i is generation ``gen[i]``).

    Integer columns are int64; float columns float64 with nan where the store has NULL.
    ``evaluations`` is cumulative simulations; ``batch`` = ``simulated`` + ``reused`` children
    (a schema 1 store simulated every child: ``simulated`` = ``batch``, ``reused`` = 0).
    """

    gen: np.ndarray
    evaluations: np.ndarray
    max_fitness: np.ndarray
    mean_fitness: np.ndarray
    qd_score: np.ndarray
    coverage: np.ndarray
    filled: np.ndarray
    invalid: np.ndarray
    batch: np.ndarray
    wall_time: np.ndarray
    simulated: np.ndarray
    reused: np.ndarray

    def __len__(self) -> int:
        return int(self.gen.size)


@dataclass(frozen=True, kw_only=True)
class EliteArrays:
    """Elite rows sorted by (m, j, gen): ``rows`` (n, 3) int64 [gen, m, j], ``fitness`` (n,).

    The last row of a cell is its best elite (an elite only enters a cell by beating it).
    """

    rows: np.ndarray
    fitness: np.ndarray


# ---- checks --------------------------------------------------------------------------
def damaged(where: str, what: str) -> StoreError:
    """The one message for a value the store should not hold."""
    return StoreError(f"{where}: run store is damaged: {what}")


def as_int(value: Any, where: str, what: str) -> int:
    """An INTEGER column's value, or StoreError."""
    if isinstance(value, bool) or not isinstance(value, int):
        raise damaged(where, f"{what} is {excerpt(value)}, expected an integer")
    return value


def as_float(value: Any, where: str, what: str, *, nullable: bool = False) -> float | None:
    """A REAL column's value (None allowed only when nullable), or StoreError."""
    if value is None and nullable:
        return None
    if isinstance(value, bool) or not isinstance(value, (int, float)) or math.isnan(value):
        raise damaged(where, f"{what} is {excerpt(value)}, expected a number")
    return float(value)


def as_fitness(value: Any, where: str, what: str) -> float:
    """An elite's fitness: a finite number."""
    f = as_float(value, where, what)
    if f is None or not math.isfinite(f):
        raise damaged(where, f"{what} is {excerpt(f)}, expected a finite number")
    return f


def row_label(table: str, names: Sequence[str], key: Sequence[str], row: Sequence[Any]) -> str:
    """How a message names a row: by its key, e.g. ``elites row (m=3, j=2, gen=1)``."""
    return f"{table} row (" + ", ".join(f"{k}={excerpt(row[names.index(k)])}" for k in key) + ")"


def columns(
    rows: Sequence[tuple[Any, ...]],
    names: Sequence[str],
    ints: Sequence[str],
    where: str,
    table: str,
    key: Sequence[str],
    nullable: Sequence[str] = (),
) -> dict[str, np.ndarray]:
    """Rows as one numpy column per name: ints -> int64, the others -> float64 (NULL -> nan).

    StoreError names the row (by its ``key`` columns) and the first value that is not a
    number, is NULL where it may not be, or (for an integer column) is not a whole number.
    """
    out: dict[str, np.ndarray] = {}
    for k, name in enumerate(names):
        col = [r[k] for r in rows]
        bad = next((i for i, v in enumerate(col) if not _numeric(v, name in nullable)), None)
        if bad is not None:
            at = row_label(table, names, key, rows[bad])
            raise damaged(where, f"{at}: {name} is {excerpt(col[bad])}, expected a number")
        arr = np.array([np.nan if v is None else v for v in col], dtype=float)
        if name in ints:
            frac = np.flatnonzero(~np.isfinite(arr) | (arr != np.round(arr)))
            if frac.size:
                i = int(frac[0])
                raise damaged(
                    where, f"{row_label(table, names, key, rows[i])}: {name} is {excerpt(col[i])}, expected an integer"
                )
            out[name] = arr.astype(np.int64)
        else:
            out[name] = arr
    return out


def trusted_columns(
    rows: Sequence[tuple[Any, ...]], names: Sequence[str], ints: Sequence[str]
) -> dict[str, np.ndarray]:
    """`columns` for rows already known to hold numbers of the right kind (checked in SQL)."""
    if set(names) <= set(ints):
        whole = np.array(rows, dtype=np.int64).reshape(-1, len(names))
        return {name: whole[:, k] for k, name in enumerate(names)}
    arr = np.array(rows, dtype=float).reshape(-1, len(names))  # NULL -> nan
    return {name: arr[:, k].astype(np.int64) if name in ints else arr[:, k] for k, name in enumerate(names)}


def _numeric(v: Any, nullable: bool) -> bool:
    if v is None:
        return nullable
    return not isinstance(v, bool) and isinstance(v, (int, float))
