"""Typed reads of a run store: every value a caller gets was converted and checked here.

`StoreReads` is the reading half of `RunStore` (which adds opening, writing and closing): the
metadata (algorithm, seed, status, config, limits), the per-generation statistics, every
evaluation, the populations, the elites and the checkpoint, as dataclass / named-tuple rows
or numpy columns. An edited or damaged value is a StoreError naming the row and column,
never a crash further on.
"""

from __future__ import annotations

import contextlib
import json
import math
import sqlite3
from collections.abc import Iterable, Iterator, Sequence
from pathlib import Path
from typing import Any

import numpy as np

from modbot.errors import ModbotError, StoreError
from modbot.genome.io import genome_from_dict
from modbot.genome.library import MAX_MODULES
from modbot.repertoire import Cell, Elite, Recheck, Repertoire, recheck_from_dict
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
    GENERATION_COLUMNS,
    GENERATION_COLUMNS_V1,
    KNOWN_ALGORITHMS,
    STATUSES,
    schema_version,
    unpack,
)
from modbot.validation import excerpt


def _none_if_nan(value: float) -> float | None:
    return None if math.isnan(value) else value


def _up_to(up_to_gen: int | None) -> tuple[str, tuple[Any, ...]]:
    return ("", ()) if up_to_gen is None else (" WHERE gen <= ?", (int(up_to_gen),))


class StoreReads:
    """The checked readers over one open connection (``path`` names the store in messages)."""

    path: Path
    _conn: sqlite3.Connection
    _meta_cache: dict[str, str] | None

    def _query(self, sql: str, params: Iterable[Any] = ()) -> list[tuple[Any, ...]]:
        try:
            return self._conn.execute(sql, tuple(params)).fetchall()
        except sqlite3.DatabaseError as exc:
            raise StoreError(f"{self.path}: run store is corrupted ({exc})") from None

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

    @property
    def schema_version(self) -> int:
        """The store's schema version (1: every child simulated, no results table)."""
        return schema_version(self.meta())

    @property
    def stop_reason(self) -> str | None:
        """Why an ended run stopped before spending its budget (None when it did not)."""
        return self.meta().get("stop_reason")

    def recheck(self) -> Recheck | None:
        """The recheck of the run's best (search/recheck.py), None when it made none (yet)."""
        raw = self.meta().get("recheck")
        if raw is None:
            return None
        try:
            return recheck_from_dict(json.loads(raw))
        except (ValueError, KeyError, TypeError) as exc:
            raise StoreError(f"{self.path}: the stored recheck is damaged ({excerpt(str(exc))})") from None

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
        return self._evaluation_mapping("servo_profile")

    def world(self) -> dict[str, Any] | None:
        """The world file the run simulates (the content its config keeps under
        evaluation.world), None for the shipped physics."""
        return self._evaluation_mapping("world")

    def worlds(self) -> dict[str, Any] | None:
        """The world distribution the run draws its worlds from (the content its config keeps
        under evaluation.worlds), None for a run in one world."""
        return self._evaluation_mapping("worlds")

    def _evaluation_mapping(self, key: str) -> dict[str, Any] | None:
        evaluation = self.config().get("evaluation", {})
        value = evaluation.get(key) if isinstance(evaluation, dict) else None
        if value is not None and not isinstance(value, dict):
            raise damaged(str(self.path), f"evaluation.{key} in the stored config is {excerpt(value)}")
        return value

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

    # ---- generations -----------------------------------------------------------------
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
        cond, params = _up_to(up_to_gen)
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
        cond, params = _up_to(up_to_gen)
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

    # ---- elites ----------------------------------------------------------------------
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

    def _elite_rows(self, up_to_gen: int | None) -> list[tuple[Cell, int, float, Any]]:
        cond, params = _up_to(up_to_gen)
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
