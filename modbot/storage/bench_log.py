"""The transfer log of a run: real plays of its robots and the distance they walked.

A small SQLite file next to the run's store (`RUN/bench.sqlite`, apart from run.sqlite so a
run being evolved is never locked by a bench session). Each entry is one play of a cell's
robot on the bench: the cell, the fitness the simulation gave it, one distance per trial
(a tape measure or a motion-capture system), the robot file that was played, the servo
profile its fitness was simulated with, a note, when, and how the distance was measured
(`source`: "tape" when typed in with `modbot gap add`, "camera" when `modbot play --camera`
tracked it). `modbot gap add` and `play --camera` write it, `modbot gap` and `modbot report`
read it.

Versions: 1 had no source (its plays read as "tape"); 2 adds it. A version-1 log is
brought to version 2 when it is next written to (one ALTER TABLE, in one transaction).
"""

from __future__ import annotations

import json
import math
import sqlite3
import time
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from modbot.errors import StoreError
from modbot.storage.atomic import build_atomically
from modbot.storage.connect import refuse_read_only
from modbot.userfiles import check_appendable
from modbot.validation import excerpt

BENCH_LOG_NAME = "bench.sqlite"
FORMAT = "modbot-bench-log"
VERSION = 2
#: How a distance was measured.
SOURCES = ("tape", "camera")
_SOURCE_COLUMN = "source TEXT NOT NULL DEFAULT 'tape'"
#: Bounds of the values a bench log holds, checked when it is read: a cell index (as
#: `modbot.repertoire.parse_cell` reads one), a distance or fitness (m), a time (s since the
#: epoch, before the year 2286).
MAX_INDEX = 999_999
MAX_DISTANCE = 1e6
MAX_TIME = 1e10
_SCHEMA = f"""
CREATE TABLE meta (key TEXT PRIMARY KEY, value TEXT NOT NULL);
CREATE TABLE plays (
    id INTEGER PRIMARY KEY, m INTEGER NOT NULL, j INTEGER NOT NULL, simulated REAL,
    recorded REAL NOT NULL, robot TEXT NOT NULL, servo_profile TEXT, note TEXT NOT NULL,
    {_SOURCE_COLUMN});
CREATE TABLE trials (
    play INTEGER NOT NULL REFERENCES plays(id), k INTEGER NOT NULL, distance REAL NOT NULL,
    PRIMARY KEY (play, k)) WITHOUT ROWID;
"""


@dataclass(frozen=True)
class Measurement:
    """One play on the bench: the cell, its simulated fitness (m), the measured distance of
    every trial (m), when (s since the epoch), the robot file played (its mapping), the
    servo profile its fitness was simulated with (None: the shipped servo), a note."""

    cell: tuple[int, int]
    simulated: float | None
    distances: tuple[float, ...]
    recorded: float
    robot: dict[str, Any]
    servo_profile: str | None = None
    note: str = ""
    source: str = "tape"


def bench_log_path(run_dir: str | Path) -> Path:
    """The bench log of a run folder (it may not exist yet)."""
    return Path(run_dir) / BENCH_LOG_NAME


def has_bench_log(run_dir: str | Path) -> bool:
    return bench_log_path(run_dir).is_file()


def _fill(conn: sqlite3.Connection) -> None:
    """The schema and metadata of a new bench log, in one transaction."""
    with conn:
        conn.execute("BEGIN")
        for statement in _SCHEMA.split(";"):
            if statement.strip():
                conn.execute(statement)
        conn.executemany("INSERT INTO meta VALUES (?, ?)", [("format", FORMAT), ("version", str(VERSION))])


class BenchLog:
    """One run's bench log; `open(run_dir, create=True)` makes it on first use and may
    write, `open(run_dir)` only reads."""

    def __init__(self, path: Path, conn: sqlite3.Connection, version: int = VERSION) -> None:
        self.path = path
        self._conn = conn
        self.version = version

    @classmethod
    def open(cls, run_dir: str | Path, *, create: bool = False) -> BenchLog:
        path = bench_log_path(run_dir)
        if create:  # appended to in place: never through a link (another run's log), a device or a FIFO
            check_appendable(path, "bench log", StoreError)
        fresh = not path.exists()
        if not fresh and not path.is_file():  # a FIFO would block SQLite, a device is no log
            raise StoreError(f"{path}: not a regular file, so not a bench log")
        if fresh and not create:
            raise StoreError(f"{Path(run_dir)}: no bench log yet (add a measurement: modbot gap add CELL --run ...)")
        if create:
            refuse_read_only(path, "added to")
        if fresh:  # built complete next to its name and linked into place: a kill leaves all or nothing
            build_atomically(path, _fill, exist_ok=True)
        try:
            if create:
                conn = sqlite3.connect(path, timeout=30)
            else:  # reading (gap, report): never write into a run folder
                conn = sqlite3.connect(f"{path.resolve().as_uri()}?mode=ro", uri=True, timeout=30)
            meta = dict(conn.execute("SELECT key, value FROM meta").fetchall())
        except sqlite3.Error as exc:
            raise StoreError(f"{path}: cannot open the bench log ({exc})") from None
        if meta.get("format") != FORMAT:
            conn.close()
            raise StoreError(f"{path}: not a modbot bench log")
        version = str(meta.get("version", "0"))
        if not version.isdigit():
            conn.close()
            raise StoreError(f"{path}: bench log is damaged: version is {excerpt(version)}, expected an integer")
        if int(version) > VERSION:
            conn.close()
            raise StoreError(f"{path}: bench log version {meta['version']} is newer than this modbot reads; upgrade")
        log = cls(path, conn, int(version))
        if create and log.version < VERSION:
            log._upgrade()
        return log

    def _upgrade(self) -> None:
        """Version 1 -> 2: the source column (every earlier play was typed in: "tape")."""
        try:
            with self._conn:
                self._conn.execute("BEGIN IMMEDIATE")
                columns = {row[1] for row in self._conn.execute("PRAGMA table_info(plays)")}
                if "source" not in columns:
                    self._conn.execute(f"ALTER TABLE plays ADD COLUMN {_SOURCE_COLUMN}")
                self._conn.execute("UPDATE meta SET value = ? WHERE key = 'version'", (str(VERSION),))
        except sqlite3.Error as exc:
            raise StoreError(f"{self.path}: cannot bring the bench log to version {VERSION} ({exc})") from None
        self.version = VERSION

    def close(self) -> None:
        self._conn.close()

    def __enter__(self) -> BenchLog:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()

    def add(
        self,
        cell: tuple[int, int],
        simulated: float | None,
        distances: Sequence[float],
        robot: dict[str, Any],
        *,
        servo_profile: str | None = None,
        note: str = "",
        recorded: float | None = None,
        source: str = "tape",
    ) -> int:
        """Store one play's trials (at least one, finite, >= 0 m); returns its number."""
        if not distances or not all(math.isfinite(d) and d >= 0 for d in distances):
            raise ValueError(f"distances must be finite and >= 0, at least one: {list(distances)}")
        if source not in SOURCES:
            raise ValueError(f"source must be one of {SOURCES}, not {source!r}")
        try:
            with self._conn:
                cur = self._conn.execute(
                    "INSERT INTO plays (m, j, simulated, recorded, robot, servo_profile, note, source) "
                    "VALUES (?, ?, ?, ?, ?, ?, ?, ?)",
                    (
                        int(cell[0]),
                        int(cell[1]),
                        simulated,
                        time.time() if recorded is None else recorded,
                        json.dumps(robot, sort_keys=True),
                        servo_profile,
                        note,
                        source,
                    ),
                )
                play = int(cur.lastrowid or 0)
                self._conn.executemany(
                    "INSERT INTO trials VALUES (?, ?, ?)", [(play, k, float(d)) for k, d in enumerate(distances)]
                )
        except sqlite3.Error as exc:
            raise StoreError(f"{self.path}: cannot add to the bench log ({exc})") from None
        return play

    def measurements(self) -> list[Measurement]:
        """Every play, oldest first; StoreError naming the play and the value when one is
        not what `add` writes (the log is a user-editable file like the run store)."""
        try:
            source = "source" if self.version >= 2 else "'tape'"
            plays = self._conn.execute(
                f"SELECT id, m, j, simulated, recorded, robot, servo_profile, note, {source} FROM plays ORDER BY id"
            ).fetchall()
            trials: dict[int, list[float]] = {}
            for play, k, distance in self._conn.execute("SELECT play, k, distance FROM trials ORDER BY play, k"):
                where = f"trials row (play={excerpt(play)}, k={excerpt(k)})"
                trials.setdefault(_integer(self.path, play, where, "play"), []).append(
                    _metres(self.path, distance, where)
                )
        except sqlite3.Error as exc:
            raise StoreError(f"{self.path}: the bench log is damaged ({exc})") from None
        return [_measurement(self.path, row, trials) for row in plays]


def _damaged(path: Path, what: str) -> StoreError:
    return StoreError(f"{path}: bench log is damaged: {what}")


def _integer(path: Path, value: Any, where: str, name: str, low: int = 0, high: int = MAX_INDEX) -> int:
    if isinstance(value, bool) or not isinstance(value, int) or not low <= value <= high:
        raise _damaged(path, f"{where}: {name} is {excerpt(value)}, expected an integer in {low}..{high}")
    return value


def _number(path: Path, value: Any, where: str, name: str, low: float, high: float) -> float:
    if isinstance(value, bool) or not isinstance(value, (int, float)) or not low <= value <= high:
        raise _damaged(path, f"{where}: {name} is {excerpt(value)}, expected a number in {low:g}..{high:g}")
    return float(value)


def _metres(path: Path, value: Any, where: str) -> float:
    return _number(path, value, where, "distance", 0.0, MAX_DISTANCE)


def _measurement(path: Path, row: tuple[Any, ...], trials: dict[int, list[float]]) -> Measurement:
    """One plays row as a Measurement, every value checked (a NaN is read back as NULL)."""
    pid, m, j, sim, rec, robot, profile, note, source = row
    where = f"plays row (id={excerpt(pid)})"
    play = _integer(path, pid, where, "id", 0, 2**63 - 1)
    cell = (_integer(path, m, where, "m"), _integer(path, j, where, "j"))
    simulated = None if sim is None else _number(path, sim, where, "simulated", -MAX_DISTANCE, MAX_DISTANCE)
    recorded = _number(path, rec, where, "recorded", 0.0, MAX_TIME)
    try:
        robot_dict = json.loads(robot) if isinstance(robot, str) else None
    except (json.JSONDecodeError, RecursionError):
        robot_dict = None
    if not isinstance(robot_dict, dict):
        raise _damaged(path, f"{where}: robot is {excerpt(robot)}, expected a robot file's mapping as JSON")
    if profile is not None and not isinstance(profile, str):
        raise _damaged(path, f"{where}: servo_profile is {excerpt(profile)}, expected text")
    if not isinstance(note, str):
        raise _damaged(path, f"{where}: note is {excerpt(note)}, expected text")
    if source not in SOURCES:
        raise _damaged(path, f"{where}: source is {excerpt(source)}, expected one of {', '.join(SOURCES)}")
    distances = tuple(trials.get(play, ()))
    if not distances:
        raise _damaged(path, f"{where}: the play has no trial")
    return Measurement(cell, simulated, distances, recorded, robot_dict, profile, note, source)


def read_measurements(run_dir: str | Path) -> list[Measurement]:
    """The measurements of a run (none when it has no bench log)."""
    if not has_bench_log(run_dir):
        return []
    with BenchLog.open(run_dir) as log:
        return log.measurements()
