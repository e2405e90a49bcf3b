"""What a run writes into its store, each change in one transaction.

A generation (`GenerationRecord`: its statistics, every child, the robots simulated, the
population, the new elites and the checkpoint) is committed all at once, so a run killed at
any instant loses at most the generation in flight; the status and the budget change the
same way. The connection comes from `RunStore`, which holds the writer's lock.
"""

from __future__ import annotations

import json
import sqlite3
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from modbot.errors import StoreError
from modbot.genome.io import genome_to_dict
from modbot.repertoire import Elite
from modbot.storage.rows import ResultRow
from modbot.storage.schema import RUNNING, pack


@dataclass(frozen=True)
class GenerationRecord:
    """Everything one generation adds to the store (written in one transaction).

    ``fitness_m_j`` holds (fitness or None, m, j) of each child in batch order,
    ``population`` the population's cell counts and ``new_elites`` the elites that entered
    their cell this generation. ``evaluations`` is the cumulative number of simulations;
    of the ``batch`` children ``simulated`` were simulated (default: all) and ``reused``
    took the result of an identical robot; ``results`` are the robots simulated this
    generation, one row each, kept so a resumed run can reuse them too.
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
    fitness_m_j: Sequence[tuple[float | None, int, int]]
    population: dict[tuple[int, int], int]
    new_elites: Sequence[Elite]
    checkpoint: dict[str, Any]
    simulated: int | None = None
    reused: int = 0
    results: Sequence[ResultRow] = ()


def _statistics(rec: GenerationRecord) -> tuple[Any, ...]:
    """The generations row of a record, in GENERATION_COLUMNS order."""
    simulated = rec.batch if rec.simulated is None else rec.simulated
    return (
        *(rec.gen, rec.evaluations, rec.max_fitness, rec.mean_fitness, rec.qd_score, rec.coverage),
        *(rec.filled, rec.invalid, rec.batch, rec.wall_time, simulated, rec.reused),
    )


def commit_generation(conn: sqlite3.Connection, where: Path, rec: GenerationRecord) -> None:
    """Write one generation atomically (all of it or nothing); StoreError if SQLite refuses."""
    try:
        with conn:
            conn.execute("INSERT INTO generations VALUES (?,?,?,?,?,?,?,?,?,?,?,?)", _statistics(rec))
            conn.executemany(
                "INSERT INTO results VALUES (?,?,?,?,?,?,?)",
                ((r.key, rec.gen, r.fitness, r.m, r.j, r.size, r.reason) for r in rec.results),
            )
            conn.executemany(
                "INSERT INTO evaluations VALUES (?,?,?,?,?)",
                ((rec.gen, i, f, m, j) for i, (f, m, j) in enumerate(rec.fitness_m_j)),
            )
            conn.executemany(
                "INSERT INTO population VALUES (?,?,?,?)",
                ((rec.gen, m, j, n) for (m, j), n in sorted(rec.population.items())),
            )
            conn.executemany(
                "INSERT INTO elites VALUES (?,?,?,?,?)",
                ((e.m, e.j, rec.gen, e.fitness, pack(genome_to_dict(e.genome))) for e in rec.new_elites),
            )
            conn.execute("INSERT OR REPLACE INTO checkpoint VALUES (0, ?, ?)", (rec.gen, pack(rec.checkpoint)))
    except sqlite3.Error as exc:
        raise StoreError(f"{where}: cannot write generation {rec.gen} ({exc})") from None


def set_status(
    conn: sqlite3.Connection, status: str, reason: str | None, recheck: dict[str, Any] | None = None
) -> None:
    """Record the run's status and why it stopped (``reason``, None for none), with the recheck
    of its best when it made one (search/recheck.py), all at once."""
    with conn:
        conn.execute("UPDATE meta SET value = ? WHERE key = 'status'", (status,))
        conn.execute("DELETE FROM meta WHERE key IN ('stop_reason', 'recheck')")
        if reason is not None:
            conn.execute("INSERT INTO meta VALUES ('stop_reason', ?)", (reason,))
        if recheck is not None:
            conn.execute("INSERT INTO meta VALUES ('recheck', ?)", (json.dumps(recheck, sort_keys=True),))


def store_config(conn: sqlite3.Connection, config: dict[str, Any]) -> None:
    """Replace the stored config (a larger budget) and mark the run running again, at once
    (a recheck of the old end goes: the extended run rechecks its own end)."""
    with conn:
        conn.execute("UPDATE meta SET value = ? WHERE key = 'config'", (json.dumps(config, sort_keys=True),))
        conn.execute("UPDATE meta SET value = ? WHERE key = 'status'", (RUNNING,))
        conn.execute("DELETE FROM meta WHERE key IN ('stop_reason', 'recheck')")
