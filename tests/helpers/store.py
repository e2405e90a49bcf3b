"""Helpers of the storage tests: a run store written by hand (no evolution), with contents
the tests know exactly, and a way to edit it behind modbot's back."""

from __future__ import annotations

import sqlite3
from collections.abc import Iterator
from contextlib import contextmanager
from pathlib import Path
from typing import Any

from modbot.genome import Genome, rect, servo
from modbot.repertoire import Elite
from modbot.storage import GenerationRecord, RunStore

CONFIG: dict[str, Any] = {"algorithm": "map-elites", "evaluations": 6, "limits": {"max_modules": 5, "max_depth": 4}}


def genome(n_servos: int = 0) -> Genome:
    node = rect()
    for _ in range(n_servos):
        node = rect(0, **{"+x": servo((0.1, 1.0, 0.0, 0.0), 0, **{"+x": node})})
    return Genome(node)


def _elite(cell: tuple[int, int], fitness: float, gen: int, servos: int = 0) -> Elite:
    return Elite(cell=cell, fitness=fitness, generation=gen, genome=genome(servos))


#: Three generations: elites improve (2, 1) in generation 1; generation 2 is all invalid.
RECORDS = [
    GenerationRecord(
        gen=0,
        evaluations=3,
        max_fitness=0.5,
        mean_fitness=0.4,
        qd_score=0.8,
        coverage=2 / 15,
        filled=2,
        invalid=1,
        batch=3,
        wall_time=0.25,
        fitness_m_j=[(0.5, 2, 1), (None, 1, 0), (0.3, 1, 0)],
        population={(2, 1): 1, (1, 0): 2},
        new_elites=[_elite((2, 1), 0.5, 0, 1), _elite((1, 0), 0.3, 0)],
        checkpoint={"at": 0},
    ),
    GenerationRecord(
        gen=1,
        evaluations=5,
        max_fitness=0.9,
        mean_fitness=0.5,
        qd_score=1.3,
        coverage=3 / 15,
        filled=3,
        invalid=0,
        batch=2,
        wall_time=0.5,
        fitness_m_j=[(0.9, 2, 1), (0.1, 3, 2)],
        population={(2, 1): 2, (3, 2): 1},
        new_elites=[_elite((2, 1), 0.9, 1, 1), _elite((3, 2), 0.1, 1, 2)],
        checkpoint={"at": 1},
    ),
    GenerationRecord(
        gen=2,
        evaluations=6,
        max_fitness=None,
        mean_fitness=None,
        qd_score=1.3,
        coverage=3 / 15,
        filled=3,
        invalid=1,
        batch=1,
        wall_time=0.125,
        fitness_m_j=[(None, 1, 0)],
        population={(1, 0): 1},
        new_elites=[],
        checkpoint={"at": 2},
    ),
]


def write_store(
    run_dir: Path, *, config: dict[str, Any] | None = None, generations: int = 3, created: float = 1000.0
) -> Path:
    """A store holding the first ``generations`` of RECORDS."""
    with RunStore.create(
        run_dir, algorithm="map-elites", seed=7, config=CONFIG if config is None else config, created=created
    ) as store:
        for rec in RECORDS[:generations]:
            store.commit_generation(rec)
    return run_dir


def store_with_checkpoint(run_dir: Path, config: dict[str, Any], state: dict[str, Any]) -> Path:
    """A map-elites store of one generation (RECORDS[0]) whose checkpoint is ``state``."""
    from dataclasses import replace

    with RunStore.create(run_dir, algorithm="map-elites", seed=1, config=config) as store:
        store.commit_generation(replace(RECORDS[0], checkpoint=state))
    return run_dir


def committed_generations(run_dir: Path) -> int:
    """How many generations a store (maybe being written, maybe not there yet) has committed."""
    try:
        c = sqlite3.connect(run_dir / "run.sqlite", timeout=1)
        n = c.execute("SELECT COUNT(*) FROM generations").fetchone()[0]
        c.close()
        return int(n)
    except sqlite3.Error:
        return 0


@contextmanager
def edit(run_dir: Path) -> Iterator[sqlite3.Connection]:
    """Change a store behind modbot's back (what a user with sqlite3 can do)."""
    conn = sqlite3.connect(run_dir / "run.sqlite")
    try:
        with conn:
            yield conn
    finally:
        conn.close()


#: The schema of a version 1 store, frozen as modbot wrote it before results were reused
#: (issue 13): no results table, no simulated / reused counts.
SCHEMA_V1 = """
CREATE TABLE meta (key TEXT PRIMARY KEY, value TEXT NOT NULL);
CREATE TABLE generations (
    gen INTEGER PRIMARY KEY, evaluations INTEGER NOT NULL, max_fitness REAL, mean_fitness REAL,
    qd_score REAL NOT NULL, coverage REAL NOT NULL, filled INTEGER NOT NULL,
    invalid INTEGER NOT NULL, batch INTEGER NOT NULL, wall_time REAL NOT NULL);
CREATE TABLE evaluations (
    gen INTEGER NOT NULL, idx INTEGER NOT NULL, fitness REAL, m INTEGER NOT NULL, j INTEGER NOT NULL,
    PRIMARY KEY (gen, idx)) WITHOUT ROWID;
CREATE TABLE population (
    gen INTEGER NOT NULL, m INTEGER NOT NULL, j INTEGER NOT NULL, count INTEGER NOT NULL,
    PRIMARY KEY (gen, m, j)) WITHOUT ROWID;
CREATE TABLE elites (
    m INTEGER NOT NULL, j INTEGER NOT NULL, gen INTEGER NOT NULL, fitness REAL NOT NULL,
    genome BLOB NOT NULL, PRIMARY KEY (m, j, gen)) WITHOUT ROWID;
CREATE TABLE checkpoint (id INTEGER PRIMARY KEY CHECK (id = 0), gen INTEGER NOT NULL, state BLOB NOT NULL);
"""


def _v1_tail(r: GenerationRecord) -> tuple[Any, ...]:
    return (r.filled, r.invalid, r.batch, r.wall_time)


def write_v1_store(run_dir: Path, *, status: str = "running", config: dict[str, Any] | None = None) -> Path:
    """A schema 1 store holding RECORDS, written with the version 1 SQL (as old modbot did)."""
    import json
    import zlib

    from modbot.genome.io import genome_to_dict

    def pack(obj: Any) -> bytes:
        return zlib.compress(json.dumps(obj, separators=(",", ":")).encode(), 6)

    run_dir.mkdir(parents=True, exist_ok=True)
    conn = sqlite3.connect(run_dir / "run.sqlite")
    try:
        with conn:
            conn.executescript(SCHEMA_V1)
            meta = {
                "format": "modbot-run",
                "schema_version": "1",
                "modbot_version": "0.9.0",
                "algorithm": "map-elites",
                "seed": "7",
                "config": json.dumps(CONFIG if config is None else config, sort_keys=True),
                "status": status,
                "created": "1000.0",
            }
            conn.executemany("INSERT INTO meta VALUES (?, ?)", meta.items())
            for r in RECORDS:
                conn.execute(
                    "INSERT INTO generations VALUES (?,?,?,?,?,?,?,?,?,?)",
                    (r.gen, r.evaluations, r.max_fitness, r.mean_fitness, r.qd_score, r.coverage, *_v1_tail(r)),
                )
                conn.executemany(
                    "INSERT INTO evaluations VALUES (?,?,?,?,?)",
                    ((r.gen, i, f, m, j) for i, (f, m, j) in enumerate(r.fitness_m_j)),
                )
                conn.executemany(
                    "INSERT INTO population VALUES (?,?,?,?)",
                    ((r.gen, m, j, n) for (m, j), n in sorted(r.population.items())),
                )
                conn.executemany(
                    "INSERT INTO elites VALUES (?,?,?,?,?)",
                    ((e.m, e.j, r.gen, e.fitness, pack(genome_to_dict(e.genome))) for e in r.new_elites),
                )
                conn.execute("INSERT OR REPLACE INTO checkpoint VALUES (0, ?, ?)", (r.gen, pack(r.checkpoint)))
    finally:
        conn.close()
    return run_dir
