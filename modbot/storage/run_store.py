"""The run store: one embedded SQLite database per run (`run.sqlite` in the run folder).

It keeps the resolved config, seed and modbot version, per-generation statistics (with
the number of children simulated and reused), (generation, fitness, m, j) of every child,
the result of every distinct robot simulated (keyed by the hash of its canonical form, so
a resumed run rebuilds its cache of results), the population's descriptors per
generation, the repertoire's elites as they improve and one checkpoint. Each generation is
written in a single transaction, so a run killed at any instant loses at most the generation
in flight. Genomes and checkpoints are zlib-compressed JSON: parsed and validated on the way
back, never unpickled. Opening anything that is not a modbot run, is from a newer schema or
is damaged raises StoreError and changes nothing on disk.

All SQL of modbot is in this package: callers read through the typed methods below
(dataclass/named-tuple rows, or numpy columns for analysis), and every value read is
checked, so an edited or damaged row is a StoreError, never a crash further on.
"""

from __future__ import annotations

import contextlib
import json
import math
import os
import sqlite3
import time
from collections.abc import Iterable, Iterator, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Self

import numpy as np

from modbot.errors import ModbotError, StoreError
from modbot.genome.io import genome_from_dict, genome_to_dict
from modbot.genome.library import MAX_MODULES
from modbot.repertoire import Cell, Elite, Repertoire
from modbot.storage.atomic import already_a_run, build_atomically
from modbot.storage.rows import (
    EliteArrays,
    EvaluationRow,
    GenerationArrays,
    GenerationRow,
    PopulationRow,
    ResultRow,
    RunInfo,
    as_fitness,
    as_int,
    columns,
    damaged,
    row_label,
    trusted_columns,
)
from modbot.storage.schema import (
    FINISHED,
    FORMAT,
    GENERATION_COLUMNS,
    GENERATION_COLUMNS_V1,
    KNOWN_ALGORITHMS,
    RUNNING,
    SCHEMA,
    SCHEMA_VERSION,
    STALLED,
    STATUSES,
    STORE_NAME,
    is_blank,
    pack,
    schema_version,
    store_path,
    unpack,
    validate_store,
)
from modbot.validation import excerpt
from modbot.version import __version__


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


def _none_if_nan(value: float) -> float | None:
    return None if math.isnan(value) else value


def _lock_for_writing(path: Path) -> int | None:
    """An exclusive advisory lock on the store file for as long as one writer has it open,
    so two processes never continue the same run (a second `--resume`, or an experiment
    restarted while a run of the old one is still going). The kernel drops it when the
    process dies, even by kill -9. None where flock does not exist (not POSIX)."""
    try:
        import fcntl
    except ImportError:  # pragma: no cover - Windows
        return None
    fd = os.open(path, os.O_RDONLY)
    try:
        fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
    except OSError:
        os.close(fd)
        raise StoreError(
            f"{path.parent} is being written by another modbot process; wait for it to end or stop it first"
        ) from None
    return fd


def _fill_new_store(conn: sqlite3.Connection, meta: dict[str, str]) -> None:
    """The schema and the metadata of a new store, in one transaction."""
    conn.execute("PRAGMA journal_mode=WAL")
    with conn:
        conn.execute("BEGIN")
        for statement in SCHEMA.split(";"):
            if statement.strip():
                conn.execute(statement)
        conn.executemany("INSERT INTO meta VALUES (?, ?)", meta.items())


def _connect(path: Path, readonly: bool) -> sqlite3.Connection:
    """A connection that, when readonly, refuses every write (SQLite may still recover a
    transaction a killed run left behind, which only restores the last committed state)."""
    conn = sqlite3.connect(path, timeout=30)
    if readonly:
        conn.execute("PRAGMA query_only = ON")
    return conn


class RunStore:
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
                self._lock = _lock_for_writing(path)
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
            "algorithm": algorithm,
            "seed": str(seed),
            "config": json.dumps(config, sort_keys=True),
            "status": RUNNING,
            "created": str(time.time() if created is None else created),
        }
        build_atomically(path, lambda conn: _fill_new_store(conn, meta))
        try:
            conn = sqlite3.connect(path, timeout=30)
            conn.execute("PRAGMA synchronous=NORMAL")
        except sqlite3.Error as exc:
            raise StoreError(f"cannot open the new run store in {d}: {exc}") from None
        return cls(path, conn, readonly=False)

    @classmethod
    def open(cls, run_dir: str | Path, *, readonly: bool = True, check: bool = True) -> RunStore:
        """Open an existing store (a run folder or its `run.sqlite`), validating that it is an
        intact modbot run of a known schema; ``check`` also runs SQLite's quick_check."""
        d = Path(run_dir)
        path = d if d.is_file() else store_path(d)
        if not path.exists():
            raise StoreError(f"{d}: no modbot run here (no {STORE_NAME})")
        if is_blank(path):
            raise StoreError(
                f"{path}: holds no run yet (a run was killed while an older modbot created it); "
                "start the run again without --resume"
            )
        try:
            conn = _connect(path, readonly=True)
        except sqlite3.Error as exc:
            raise StoreError(f"{path}: cannot open the run store ({exc})") from None
        try:
            meta = validate_store(conn, path, check)
        except sqlite3.DatabaseError as exc:
            conn.close()
            raise StoreError(f"{path}: run store is corrupted or not a database ({exc})") from None
        except StoreError:
            conn.close()
            raise
        if not readonly and schema_version(meta) < SCHEMA_VERSION:
            conn.close()
            raise StoreError(
                f"{path}: this run was written by modbot {meta.get('modbot_version', '?')} (store schema "
                f"{schema_version(meta)}), which simulated every child; this modbot reads it (report, show, "
                "cells, assemble) but cannot continue it: start a new run"
            )
        if not readonly:
            conn.execute("PRAGMA query_only = OFF")
            conn.execute("PRAGMA synchronous=NORMAL")
        store = cls(path, conn, readonly)
        store._meta_cache = meta
        return store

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

    # ---- metadata --------------------------------------------------------------------
    def meta(self) -> dict[str, str]:
        """The raw key/value metadata (format, versions, algorithm, seed, config, status, created)."""
        if self._meta_cache is None:
            self._meta_cache = {str(k): str(v) for k, v in self._query("SELECT key, value FROM meta")}
        return dict(self._meta_cache)

    def _meta_value(self, key: str) -> str:
        try:
            return self.meta()[key]
        except KeyError:
            raise StoreError(f"{self.path}: run store metadata is incomplete (no {excerpt(key)})") from None

    @property
    def algorithm(self) -> str:
        """The algorithm the run uses ("ea", "nsga2", "map-elites")."""
        value = self._meta_value("algorithm")
        if value not in KNOWN_ALGORITHMS:
            raise damaged(
                str(self.path), f"algorithm is {excerpt(value)}, expected one of {', '.join(KNOWN_ALGORITHMS)}"
            )
        return value

    @property
    def seed(self) -> int:
        """The run's random seed."""
        value = self._meta_value("seed")
        try:
            return int(value)
        except ValueError:
            raise damaged(str(self.path), f"seed is {excerpt(value)}, expected an integer") from None

    @property
    def status(self) -> str:
        """RUNNING until the budget is spent, then FINISHED (or STALLED)."""
        value = self._meta_value("status")
        if value not in STATUSES:
            raise damaged(str(self.path), f"status is {excerpt(value)}, expected one of {', '.join(STATUSES)}")
        return value

    def verify(self) -> None:
        """Read every table through the checked readers (StoreError at the first damaged
        value), so a run is continued only from a store that is intact throughout."""
        self.info()
        checkpoint, last = self.checkpoint(), self.last_generation()
        if (None if checkpoint is None else checkpoint[0]) != last:
            at = "none" if checkpoint is None else f"generation {checkpoint[0]}"
            raise damaged(str(self.path), f"the checkpoint ({at}) is not of the last committed generation ({last})")
        self.generation_arrays()
        self.evaluations()
        self.population_array()
        self.elite_history()
        if self.schema_version >= 2:
            self.results()

    @property
    def schema_version(self) -> int:
        """The store's schema version (1: every child simulated, no results table)."""
        return schema_version(self.meta())

    @property
    def stop_reason(self) -> str | None:
        """Why an ended run stopped before spending its budget (None when it did not)."""
        return self.meta().get("stop_reason")

    @property
    def created(self) -> float | None:
        """When the run was created (seconds since the epoch), None if not recorded."""
        try:
            return float(self.meta()["created"])
        except (KeyError, ValueError):
            return None

    def config(self) -> dict[str, Any]:
        """The resolved run configuration as it was stored (a plain dict)."""
        try:
            config = json.loads(self._meta_value("config"))
        except json.JSONDecodeError:
            raise damaged(str(self.path), "the stored config is not JSON") from None
        if not isinstance(config, dict):
            raise damaged(str(self.path), "the stored config is not a mapping")
        return config

    @property
    def max_modules(self) -> int:
        """The run's module limit (limits.max_modules of its config; 20 when absent)."""
        limits = self.config().get("limits", {})
        if not isinstance(limits, dict):
            raise damaged(str(self.path), f"limits in the stored config is {excerpt(limits)}, expected a mapping")
        value = limits.get("max_modules", MAX_MODULES)
        if isinstance(value, bool) or not isinstance(value, int) or value < 1:
            raise damaged(str(self.path), f"limits.max_modules is {excerpt(value)}, expected an integer >= 1")
        return value

    def servo_profile(self) -> dict[str, Any] | None:
        """The calibrated servo profile the run simulates (the content its config keeps under
        evaluation.servo_profile), None for the shipped servo."""
        evaluation = self.config().get("evaluation", {})
        profile = evaluation.get("servo_profile") if isinstance(evaluation, dict) else None
        if profile is not None and not isinstance(profile, dict):
            raise damaged(str(self.path), f"evaluation.servo_profile in the stored config is {profile!r}")
        return profile

    def info(self) -> RunInfo:
        """Algorithm, seed, status, creation time, version, evaluation budget and module limit."""
        budget = self.config().get("evaluations")
        if budget is not None and (isinstance(budget, bool) or not isinstance(budget, int)):
            raise damaged(str(self.path), f"evaluations in the stored config is {excerpt(budget)}, expected an integer")
        return RunInfo(
            algorithm=self.algorithm,
            seed=self.seed,
            status=self.status,
            created=self.created,
            modbot_version=self.meta().get("modbot_version"),
            budget=budget,
            max_modules=self.max_modules,
            stop_reason=self.stop_reason,
            schema_version=self.schema_version,
        )

    def mark_finished(self, reason: str | None = None) -> None:
        """Record that the run ended as configured: it spent its budget (or, with ``reason``,
        reached its max_generations)."""
        self._set_status(FINISHED, reason)

    def mark_stalled(self, reason: str) -> None:
        """Record that the run stopped because it could not make new robots (``reason`` says how)."""
        self._set_status(STALLED, reason)

    def _set_status(self, status: str, reason: str | None) -> None:
        with self._conn:
            self._conn.execute("UPDATE meta SET value = ? WHERE key = 'status'", (status,))
            self._conn.execute("DELETE FROM meta WHERE key = 'stop_reason'")
            if reason is not None:
                self._conn.execute("INSERT INTO meta VALUES ('stop_reason', ?)", (reason,))
        self._meta_cache = None

    def extend_budget(self, config: dict[str, Any]) -> None:
        """Store the config of a run being extended (a larger budget) and mark it running again.

        The new config must differ from the stored one in ``evaluations`` only; the caller
        checks that. Written in one transaction, so a kill leaves either the old or new budget.
        """
        with self._conn:
            self._conn.execute("UPDATE meta SET value = ? WHERE key = 'config'", (json.dumps(config, sort_keys=True),))
            self._conn.execute("UPDATE meta SET value = ? WHERE key = 'status'", (RUNNING,))
            self._conn.execute("DELETE FROM meta WHERE key = 'stop_reason'")
        self._meta_cache = None

    # ---- writing ---------------------------------------------------------------------
    def commit_generation(self, rec: GenerationRecord) -> None:
        """Write one generation atomically (all of it or nothing)."""
        try:
            with self._conn:
                c = self._conn
                c.execute(
                    "INSERT INTO generations VALUES (?,?,?,?,?,?,?,?,?,?,?,?)",
                    (
                        rec.gen,
                        rec.evaluations,
                        rec.max_fitness,
                        rec.mean_fitness,
                        rec.qd_score,
                        rec.coverage,
                        rec.filled,
                        rec.invalid,
                        rec.batch,
                        rec.wall_time,
                        rec.batch if rec.simulated is None else rec.simulated,
                        rec.reused,
                    ),
                )
                c.executemany(
                    "INSERT INTO results VALUES (?,?,?,?,?,?,?)",
                    ((r.key, rec.gen, r.fitness, r.m, r.j, r.size, r.reason) for r in rec.results),
                )
                c.executemany(
                    "INSERT INTO evaluations VALUES (?,?,?,?,?)",
                    ((rec.gen, i, f, m, j) for i, (f, m, j) in enumerate(rec.fitness_m_j)),
                )
                c.executemany(
                    "INSERT INTO population VALUES (?,?,?,?)",
                    ((rec.gen, m, j, n) for (m, j), n in sorted(rec.population.items())),
                )
                c.executemany(
                    "INSERT INTO elites VALUES (?,?,?,?,?)",
                    ((e.m, e.j, rec.gen, e.fitness, pack(genome_to_dict(e.genome))) for e in rec.new_elites),
                )
                c.execute("INSERT OR REPLACE INTO checkpoint VALUES (0, ?, ?)", (rec.gen, pack(rec.checkpoint)))
        except sqlite3.Error as exc:
            raise StoreError(f"{self.path}: cannot write generation {rec.gen} ({exc})") from None

    def truncate_wal(self) -> None:
        """Fold the write-ahead log into the database file, so the file's size is the store's."""
        self._query("PRAGMA wal_checkpoint(TRUNCATE)")

    # ---- reading ---------------------------------------------------------------------
    @contextlib.contextmanager
    def snapshot(self) -> Iterator[None]:
        """Reads inside see one committed state of the store, even while its run goes on
        writing generations (one read transaction; nothing is written)."""
        if self._conn.in_transaction:
            yield
            return
        self._query("BEGIN")
        try:
            yield
        finally:
            with contextlib.suppress(sqlite3.Error):
                self._conn.rollback()

    def _query(self, sql: str, params: Iterable[Any] = ()) -> list[tuple[Any, ...]]:
        try:
            return self._conn.execute(sql, tuple(params)).fetchall()
        except sqlite3.DatabaseError as exc:
            raise StoreError(f"{self.path}: run store is corrupted ({exc})") from None

    @staticmethod
    def _up_to(up_to_gen: int | None) -> tuple[str, tuple[Any, ...]]:
        return ("", ()) if up_to_gen is None else (" WHERE gen <= ?", (int(up_to_gen),))

    def checkpoint(self) -> tuple[int, dict[str, Any]] | None:
        """(generation, state) of the last committed generation, None before the first."""
        rows = self._query("SELECT gen, state FROM checkpoint WHERE id = 0")
        if not rows:
            return None
        gen = as_int(rows[0][0], str(self.path), "checkpoint generation")
        state = unpack(rows[0][1], "checkpoint", str(self.path))
        if not isinstance(state, dict):
            raise damaged(str(self.path), "the checkpoint is not a mapping")
        return gen, state

    def last_generation(self) -> int | None:
        """The last committed generation, None before the first."""
        row = self._query("SELECT MAX(gen) FROM generations")
        return None if row[0][0] is None else as_int(row[0][0], str(self.path), "last generation")

    def generations(self) -> list[GenerationRow]:
        """Every generation's statistics, in order."""
        a = self.generation_arrays()
        return [
            GenerationRow(
                gen=g,
                evaluations=e,
                max_fitness=_none_if_nan(mx),
                mean_fitness=_none_if_nan(mn),
                qd_score=qd,
                coverage=cov,
                filled=fl,
                invalid=inv,
                batch=b,
                wall_time=w,
            )
            for g, e, mx, mn, qd, cov, fl, inv, b, w in zip(*(getattr(a, c).tolist() for c in GENERATION_COLUMNS_V1))
        ]

    def generation_arrays(self) -> GenerationArrays:
        """The generations table as numpy columns (what the analysis reads)."""
        v1 = self.schema_version < 2
        cols = self._columns(
            "generations",
            GENERATION_COLUMNS_V1 if v1 else GENERATION_COLUMNS,
            key=("gen",),
            order="gen",
            ints=("gen", "evaluations", "filled", "invalid", "batch", "simulated", "reused"),
            nullable=("max_fitness", "mean_fitness"),
        )
        if v1:  # before reuse every child was simulated
            cols["simulated"], cols["reused"] = cols["batch"].copy(), np.zeros_like(cols["batch"])
        return GenerationArrays(**cols)

    def results(self, up_to_gen: int | None = None) -> list[ResultRow]:
        """Every distinct robot the run simulated, by generation (none in a schema 1 store)."""
        if self.schema_version < 2:
            return []
        cond, params = self._up_to(up_to_gen)
        where, out = str(self.path), []
        for key, gen, fit, m, j, size, reason in self._query(
            f"SELECT key, gen, fitness, m, j, size, reason FROM results{cond} ORDER BY gen, key", params
        ):
            at = f"results row (gen={excerpt(gen)})"
            if not isinstance(key, bytes) or not isinstance(reason, str):
                raise damaged(where, f"{at}: key or reason has the wrong type")
            out.append(
                ResultRow(
                    key,
                    as_int(gen, where, f"{at}: gen"),
                    None if fit is None else as_fitness(fit, where, f"{at}: fitness"),
                    as_int(m, where, f"{at}: m"),
                    as_int(j, where, f"{at}: j"),
                    as_int(size, where, f"{at}: size"),
                    reason,
                )
            )
        return out

    def evaluations(self) -> list[EvaluationRow]:
        """Every evaluation: (gen, idx, fitness or None, m, j), in order."""
        names = ("gen", "idx", "fitness", "m", "j")
        cols = self._columns(
            "evaluations",
            names,
            ints=("gen", "idx", "m", "j"),
            key=("gen", "idx"),
            order="gen, idx",
            nullable=("fitness",),
        )
        return [EvaluationRow(g, i, _none_if_nan(f), m, j) for g, i, f, m, j in zip(*(cols[c].tolist() for c in names))]

    def population(self, up_to_gen: int | None = None) -> list[PopulationRow]:
        """Cell counts of each generation's population, sorted by (gen, m, j)."""
        return [PopulationRow(*(int(v) for v in r)) for r in self.population_array(up_to_gen).tolist()]

    def population_array(self, up_to_gen: int | None = None) -> np.ndarray:
        """(n, 4) int64 rows [gen, m, j, count], sorted, optionally up to a generation."""
        names = ("gen", "m", "j", "count")
        cols = self._columns(
            "population", names, ints=names, key=("gen", "m", "j"), order="gen, m, j", up_to_gen=up_to_gen
        )
        return np.stack([cols[c] for c in names], axis=1).reshape(-1, 4)

    def elite_arrays(self, up_to_gen: int | None = None) -> EliteArrays:
        """Every elite row's (gen, m, j) and fitness, sorted by (m, j, gen), without genomes."""
        names = ("gen", "m", "j", "fitness")
        cols = self._columns(
            "elites", names, ints=("gen", "m", "j"), key=("m", "j", "gen"), order="m, j, gen", up_to_gen=up_to_gen
        )
        bad = np.flatnonzero(~np.isfinite(cols["fitness"]))
        if bad.size:
            i = int(bad[0])
            at = row_label("elites", names, ("m", "j", "gen"), [cols[c][i].item() for c in names])
            raise damaged(
                str(self.path), f"{at}: fitness is {excerpt(float(cols['fitness'][i]))}, expected a finite number"
            )
        return EliteArrays(
            rows=np.stack([cols["gen"], cols["m"], cols["j"]], axis=1).reshape(-1, 3), fitness=cols["fitness"]
        )

    def _columns(
        self,
        table: str,
        names: Sequence[str],
        *,
        ints: Sequence[str],
        key: Sequence[str],
        order: str,
        nullable: Sequence[str] = (),
        up_to_gen: int | None = None,
    ) -> dict[str, np.ndarray]:
        """A table's numeric columns as numpy arrays. SQLite checks the value types (fast, in
        C); only a row it flags is examined in Python, to say what is wrong with it."""
        cond, params = self._up_to(up_to_gen)
        select = f"SELECT {', '.join(names)} FROM {table}"
        kinds = {
            n: ("'integer'" if n in ints else "'integer', 'real'") + (", 'null'" if n in nullable else "")
            for n in names
        }
        odd = " OR ".join(f"typeof({n}) NOT IN ({k})" for n, k in kinds.items())
        flagged = self._query(f"{select}{cond}{' AND' if cond else ' WHERE'} ({odd}) ORDER BY {order} LIMIT 1", params)
        if flagged:
            columns(flagged, names, ints, str(self.path), table, key, nullable)  # raises, naming the value
            raise damaged(str(self.path), f"{row_label(table, names, key, flagged[0])}: unexpected value")
        return trusted_columns(self._query(f"{select}{cond} ORDER BY {order}", params), names, ints)

    def _elite_rows(self, up_to_gen: int | None) -> list[tuple[Cell, int, float, Any]]:
        cond, params = self._up_to(up_to_gen)
        where, out = str(self.path), []
        for m, j, gen, fit, blob in self._query(
            f"SELECT m, j, gen, fitness, genome FROM elites{cond} ORDER BY m, j, gen", params
        ):
            at = f"elites row (m={excerpt(m)}, j={excerpt(j)}, gen={excerpt(gen)})"
            cell = (as_int(m, where, f"{at}: m"), as_int(j, where, f"{at}: j"))
            out.append((cell, as_int(gen, where, f"{at}: gen"), as_fitness(fit, where, f"{at}: fitness"), blob))
        return out

    def _elite(self, cell: Cell, gen: int, fitness: float, blob: Any) -> Elite:
        what = f"elite genome of cell ({cell[0]}, {cell[1]})"
        try:
            genome = genome_from_dict(unpack(blob, what, str(self.path)))
        except StoreError:
            raise
        except ModbotError as exc:
            raise damaged(str(self.path), f"{what}: {exc}") from None
        return Elite(cell=cell, fitness=fitness, generation=gen, genome=genome)

    def elite_history(self) -> list[Elite]:
        """Every elite the repertoire ever took, sorted by (m, j, generation)."""
        return [self._elite(*r) for r in self._elite_rows(None)]

    def elites(self, up_to_gen: int | None = None) -> dict[Cell, Elite]:
        """The repertoire: the latest (best) elite of every filled cell, optionally as of a generation."""
        latest = {r[0]: r for r in self._elite_rows(up_to_gen)}  # rows are sorted by gen within a cell
        return {cell: self._elite(*r) for cell, r in sorted(latest.items())}

    def repertoire(self, up_to_gen: int | None = None) -> Repertoire:
        """`elites` as a Repertoire over the run's own grid (its max_modules)."""
        try:
            return Repertoire.from_elites(self.elites(up_to_gen).values(), max_modules=self.max_modules)
        except ValueError as exc:
            raise damaged(str(self.path), f"elites: {exc}") from None
