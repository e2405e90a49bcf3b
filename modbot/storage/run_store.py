"""The run store: one embedded SQLite database per run (`run.sqlite` in the run folder).

It keeps the resolved config, seed and modbot version, per-generation statistics (with
the number of children simulated and reused), (generation, fitness, m, j) of every child,
the result of every distinct robot simulated (keyed by the hash of its canonical form, so
a resumed run rebuilds its cache of results), the population's descriptors per
generation, the repertoire's elites as they improve and one checkpoint. Each generation is
written in a single transaction, so a run killed at any instant loses at most the generation
in flight. Genomes and checkpoints are zlib-compressed JSON: parsed and validated on the way
back, never unpickled. Opening anything that is not a modbot run, is from a newer schema or
is damaged raises StoreError and changes nothing on disk; a store only read is opened
read-only, so a run on a read-only file system or with read-only permissions reads as well.

All SQL of modbot is in this package, in parts with one job each: `schema` (the tables,
their versions and the checks on opening), `reads` (the typed, checked readers), `writes`
(the per-generation transaction), `verify` (a whole store before a run continues from it),
`connect` (read-only and locked connections) and `atomic` (creating a store complete or
not at all). This module opens, creates and closes a store and joins them.
"""

from __future__ import annotations

import json
import os
import sqlite3
import time
from pathlib import Path
from typing import Any, Self

from modbot.errors import StoreError, one_line
from modbot.repertoire import Recheck
from modbot.storage import writes
from modbot.storage.atomic import already_a_run, build_atomically
from modbot.storage.connect import TIMEOUT, connect_for_reading, lock_for_writing, refuse_read_only
from modbot.storage.reads import StoreReads
from modbot.storage.schema import (
    FINISHED,
    FORMAT,
    RUNNING,
    SCHEMA_VERSION,
    STALLED,
    STORE_NAME,
    fill_new_store,
    is_blank,
    schema_version,
    store_path,
    validate_store,
)
from modbot.storage.verify import verify
from modbot.storage.writes import GenerationRecord
from modbot.userfiles import check_appendable
from modbot.version import __version__


def simulator_version() -> str:
    """The installed MuJoCo's version (from its package metadata, without importing it): a run
    records it, because another MuJoCo gives other bits and a resumed run would mix them."""
    from importlib.metadata import PackageNotFoundError, version

    try:
        return version("mujoco")
    except PackageNotFoundError:
        return "unknown"


__all__ = ["GenerationRecord", "RunStore"]


class RunStore(StoreReads):
    """One run's database. Use `create` for a new run, `open` for an existing one; both are
    context managers that close the store on exit."""

    def __init__(self, path: Path, conn: sqlite3.Connection, readonly: bool) -> None:
        self.path = path
        self._conn = conn
        self.readonly = readonly
        self._meta_cache: dict[str, str] | None = None
        self._lock: int | None = None
        if not readonly:
            try:
                self._lock = lock_for_writing(path)
            except StoreError:
                conn.close()
                raise

    # ---- opening ---------------------------------------------------------------------
    @classmethod
    def create(
        cls, run_dir: str | Path, *, algorithm: str, seed: int, config: dict[str, Any], created: float | None = None
    ) -> RunStore:
        """Create the folder and a fresh store; StoreError if the folder already holds a run.

        The store is built complete in a temporary file next to it and then linked into
        place, so a run killed at any instant leaves either a complete store (resumable) or
        none; of two processes creating the same store at once exactly one wins, the other
        gets the "already holds a run" error. ``created`` (seconds since the epoch, default
        now) is when the run counts as started: the newest run is the one created last.
        """
        d = Path(run_dir)
        path = store_path(d)
        check_appendable(path, "run store", StoreError)  # never through a link, over a device or FIFO
        if path.exists() and not is_blank(path):
            raise already_a_run(d)
        try:
            d.mkdir(parents=True, exist_ok=True)
        except OSError as exc:
            raise StoreError(f"cannot create a run store in {d}: {exc.strerror or exc}") from None
        meta = {
            "format": FORMAT,
            "schema_version": str(SCHEMA_VERSION),
            "modbot_version": __version__,
            "mujoco_version": simulator_version(),
            "algorithm": algorithm,
            "seed": str(seed),
            "config": json.dumps(config, sort_keys=True),
            "status": RUNNING,
            "created": str(time.time() if created is None else created),
        }
        build_atomically(path, lambda conn: fill_new_store(conn, meta))
        try:
            conn = sqlite3.connect(path, timeout=TIMEOUT)
            conn.execute("PRAGMA synchronous=NORMAL")
        except sqlite3.Error as exc:
            raise StoreError(f"cannot open the new run store in {d}: {exc}") from None
        return cls(path, conn, readonly=False)

    @classmethod
    def open(cls, run_dir: str | Path, *, readonly: bool = True, check: bool = True) -> RunStore:
        """Open an existing store (a run folder or its `run.sqlite`), validating that it is an
        intact modbot run of a known schema; ``check`` also runs SQLite's quick_check.

        Read-only (the default) writes nothing, and reads a store on a read-only file system
        or with read-only permissions; for writing, such a store is refused as read-only.
        """
        d = Path(run_dir)
        path = d if d.is_file() else store_path(d)
        if not path.exists():
            raise StoreError(f"{d}: no modbot run here (no {STORE_NAME})")
        if not readonly:  # written in place: never through a link, a device or a FIFO (nothing opened yet)
            check_appendable(path, "run store", StoreError)
        elif not path.is_file():  # a FIFO would block SQLite, a device is no store
            raise StoreError(f"{path}: not a regular file, so not a run store")
        if is_blank(path):
            raise StoreError(
                f"{path}: holds no run yet (a run was killed while an older modbot created it); "
                "start the run again without --resume"
            )
        try:
            conn = connect_for_reading(path)
        except sqlite3.Error as exc:
            raise StoreError(f"{path}: cannot open the run store ({exc})") from None
        try:
            meta = validate_store(conn, path, check)
            if not readonly:
                cls._check_continuable(path, meta)
                conn.close()
                conn = sqlite3.connect(path, timeout=TIMEOUT)
                conn.execute("PRAGMA synchronous=NORMAL")
        except sqlite3.DatabaseError as exc:
            conn.close()
            raise StoreError(f"{path}: run store is corrupted or not a database ({exc})") from None
        except StoreError:
            conn.close()
            raise
        store = cls(path, conn, readonly)
        store._meta_cache = meta
        return store

    @staticmethod
    def _check_continuable(path: Path, meta: dict[str, str]) -> None:
        """StoreError unless this modbot can write the (valid) store at ``path``."""
        if schema_version(meta) < SCHEMA_VERSION:
            raise StoreError(
                f"{path}: this run was written by modbot {meta.get('modbot_version', '?')} (store schema "
                f"{schema_version(meta)}), which simulated every child; this modbot reads it (report, show, "
                "cells, assemble) but cannot continue it: start a new run"
            )
        refuse_read_only(path, "continued")

    def close(self) -> None:
        """Close the connection (what is committed stays committed) and release the lock."""
        self._conn.close()
        if self._lock is not None:
            os.close(self._lock)
            self._lock = None

    def __enter__(self) -> Self:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()

    def simulator_change(self) -> str | None:
        """Why a resume in this environment is not the run it began as: another MuJoCo than the
        one it was started with (None: the same, or a run from before the version was kept)."""
        stored = self.meta().get("mujoco_version")
        now = simulator_version()
        if stored is None or stored == now:
            return None
        return (
            f"{self.path.parent} was started with MuJoCo {one_line(stored, 40)} and goes on with MuJoCo {now}: "
            "its later generations will not be bit-identical to an uninterrupted run "
            "(constraints/ pins the versions modbot was tested with)"
        )

    def verify(self) -> None:
        """Read every table through the checked readers (StoreError at the first damaged
        value), so a run is continued only from a store that is intact throughout."""
        verify(self)

    # ---- writing ---------------------------------------------------------------------
    def commit_generation(self, rec: GenerationRecord) -> None:
        """Write one generation atomically (all of it or nothing)."""
        writes.commit_generation(self._conn, self.path, rec)

    def mark_finished(self, reason: str | None = None, recheck: Recheck | None = None) -> None:
        """Record that the run ended as configured: it spent its budget (or, with ``reason``,
        reached its max_generations), with the recheck of its best when it made one."""
        writes.set_status(self._conn, FINISHED, reason, None if recheck is None else recheck.to_dict())
        self._meta_cache = None

    def mark_stalled(self, reason: str, recheck: Recheck | None = None) -> None:
        """Record that the run stopped because it could not make new robots (``reason`` says how)."""
        writes.set_status(self._conn, STALLED, reason, None if recheck is None else recheck.to_dict())
        self._meta_cache = None

    def extend_budget(self, config: dict[str, Any]) -> None:
        """Store the config of a run being extended (a larger budget) and mark it running again.

        The new config must differ from the stored one in ``evaluations`` only; the caller
        checks that. Written in one transaction, so a kill leaves either the old or new budget.
        """
        writes.store_config(self._conn, config)
        self._meta_cache = None

    def truncate_wal(self) -> None:
        """Fold the write-ahead log into the database file, so the file's size is the store's."""
        self._query("PRAGMA wal_checkpoint(TRUNCATE)")
