"""The on-disk schema of a run store (schema version 2), how a new one is filled, how an
existing one is checked on opening, and how blobs are packed.

Existing stores must keep opening: change this only additively, and bump SCHEMA_VERSION
when a reader of the old version could no longer read the new one.

Version 2 (issue 13) added the per-generation ``simulated`` / ``reused`` counts and the
``results`` table (one row per distinct robot simulated, keyed by the hash of its canonical
genome and evaluation settings), from which a resumed run rebuilds its cache of results.
Version 1 stores simulated every child: they are read as ``simulated = batch, reused = 0``
and can be reported, shown and assembled, but not continued.
"""

from __future__ import annotations

import json
import sqlite3
import zlib
from pathlib import Path
from typing import Any

from modbot.errors import StoreError
from modbot.storage.connect import connect_immutable
from modbot.validation import excerpt

#: The file a run folder holds.
STORE_NAME = "run.sqlite"
FORMAT = "modbot-run"
SCHEMA_VERSION = 2
#: The oldest schema this modbot reads (it continues only SCHEMA_VERSION stores).
OLDEST_READABLE = 1
#: Values of the ``status`` meta key: a run is RUNNING until it spends its budget (or reaches
#: max_generations), then FINISHED; STALLED when it stopped because it made no new robot.
RUNNING, FINISHED, STALLED = "running", "finished", "stalled"
#: Statuses of a run that will not continue.
ENDED = frozenset({FINISHED, STALLED})
#: Every status a store may record.
STATUSES = (RUNNING, FINISHED, STALLED)
#: The algorithms a store may name (`modbot.config.schema.ALGORITHMS`; a test keeps them equal).
KNOWN_ALGORITHMS = ("ea", "nsga2", "map-elites")

SCHEMA = """
CREATE TABLE meta (key TEXT PRIMARY KEY, value TEXT NOT NULL);
CREATE TABLE generations (
    gen INTEGER PRIMARY KEY, evaluations INTEGER NOT NULL, max_fitness REAL, mean_fitness REAL,
    qd_score REAL NOT NULL, coverage REAL NOT NULL, filled INTEGER NOT NULL,
    invalid INTEGER NOT NULL, batch INTEGER NOT NULL, wall_time REAL NOT NULL,
    simulated INTEGER NOT NULL, reused INTEGER NOT NULL);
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
CREATE TABLE results (
    key BLOB PRIMARY KEY, gen INTEGER NOT NULL, fitness REAL, m INTEGER NOT NULL, j INTEGER NOT NULL,
    size INTEGER NOT NULL, reason TEXT NOT NULL) WITHOUT ROWID;
"""
#: The tables of each schema version.
TABLES_V1 = frozenset({"meta", "generations", "evaluations", "population", "elites", "checkpoint"})
TABLES = TABLES_V1 | {"results"}

#: Columns of the generations table, in order.
GENERATION_COLUMNS = (
    "gen",
    "evaluations",
    "max_fitness",
    "mean_fitness",
    "qd_score",
    "coverage",
    "filled",
    "invalid",
    "batch",
    "wall_time",
    "simulated",
    "reused",
)
#: The columns a version 1 store has (the rest are derived: simulated = batch, reused = 0).
GENERATION_COLUMNS_V1 = GENERATION_COLUMNS[:-2]


def store_path(run_dir: str | Path) -> Path:
    """The store file of a run folder."""
    return Path(run_dir) / STORE_NAME


def pack(obj: Any) -> bytes:
    """Compressed JSON (genomes and checkpoints)."""
    return zlib.compress(json.dumps(obj, separators=(",", ":")).encode(), 6)


def unpack(blob: Any, what: str, where: str) -> Any:
    """The JSON value `pack` wrote; StoreError naming the store and ``what`` if the blob is damaged."""
    try:
        return json.loads(zlib.decompress(blob).decode())
    except (zlib.error, UnicodeDecodeError, json.JSONDecodeError, TypeError):
        raise StoreError(f"{where}: corrupted {what} in the run store") from None


def fill_new_store(conn: sqlite3.Connection, meta: dict[str, str]) -> None:
    """The schema and the metadata of a new store, in one transaction."""
    conn.execute("PRAGMA journal_mode=WAL")
    with conn:
        conn.execute("BEGIN")
        for statement in SCHEMA.split(";"):
            if statement.strip():
                conn.execute(statement)
        conn.executemany("INSERT INTO meta VALUES (?, ?)", meta.items())


def is_blank(path: Path) -> bool:
    """True for a store file that holds nothing yet: empty, or a database without tables (a
    run killed while creating its store leaves one; it is created again in its place).

    Read as the file is on disk, creating nothing beside it (a reader that opened a WAL
    store read-only would leave its ``-wal`` and ``-shm``); a store whose write-ahead log
    holds changes is not blank.
    """
    try:
        if path.stat().st_size == 0:
            return True
        conn = connect_immutable(path)
    except (OSError, sqlite3.Error):
        return False
    if conn is None:
        return False
    try:
        return bool(conn.execute("SELECT COUNT(*) FROM sqlite_master").fetchone()[0] == 0)
    except sqlite3.Error:
        return False
    finally:
        conn.close()


def schema_version(meta: dict[str, str]) -> int:
    """The schema version a store's metadata records (0 when absent or not a number)."""
    try:
        return int(meta.get("schema_version", "0"))
    except (TypeError, ValueError):
        return 0


def validate_store(conn: sqlite3.Connection, path: Path, check: bool) -> dict[str, str]:
    """The meta table of an intact store of a known schema; StoreError otherwise."""
    tables = {r[0] for r in conn.execute("SELECT name FROM sqlite_master WHERE type='table'")}
    if "meta" not in tables:
        raise StoreError(f"{path}: not a modbot run store")
    meta = dict(conn.execute("SELECT key, value FROM meta").fetchall())
    if meta.get("format") != FORMAT:
        raise StoreError(f"{path}: not a modbot run store")
    try:
        version = int(meta.get("schema_version", "0"))
    except (TypeError, ValueError):
        raise StoreError(
            f"{path}: incomplete or unknown run store (schema {excerpt(meta.get('schema_version'))})"
        ) from None
    if version > SCHEMA_VERSION:
        raise StoreError(
            f"{path}: run store schema {version} is newer than this modbot reads ({SCHEMA_VERSION}); upgrade modbot"
        )
    if version < OLDEST_READABLE or not tables >= (TABLES if version >= 2 else TABLES_V1):
        raise StoreError(f"{path}: incomplete or unknown run store (schema {version})")
    if check:
        ok = conn.execute("PRAGMA quick_check").fetchone()[0]
        if ok != "ok":
            raise StoreError(f"{path}: run store is corrupted ({ok})")
    return meta
