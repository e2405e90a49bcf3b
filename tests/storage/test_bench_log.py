"""The transfer log of a run (issue 12 item 5): a small SQLite file next to the run store,
written only by `gap add`, read-only for everyone else, with one-line errors for a missing,
damaged or newer file."""

from __future__ import annotations

import os
import sqlite3
from pathlib import Path

import pytest

from modbot.errors import StoreError
from modbot.storage import BENCH_LOG_NAME, BenchLog, has_bench_log, read_measurements


def test_plays_and_their_trials_round_trip(tmp_path: Path) -> None:
    robot = {"format": "modbot-robot", "joints": [1, 2]}
    with BenchLog.open(tmp_path, create=True) as log:
        first = log.add((3, 2), 1.25, [0.41, 0.43, 0.40], robot, servo_profile='{"actuator": {}}', note="lab floor",
                        recorded=1000.0)  # fmt: skip
        second = log.add((1, 0), None, [0.0], {"x": 1}, recorded=2000.0)
    assert (first, second) == (1, 2) and has_bench_log(tmp_path) and (tmp_path / BENCH_LOG_NAME).is_file()
    a, b = read_measurements(tmp_path)
    assert a.cell == (3, 2) and a.simulated == 1.25 and a.distances == (0.41, 0.43, 0.40) and a.recorded == 1000.0
    assert a.robot == robot and a.servo_profile == '{"actuator": {}}' and a.note == "lab floor"
    assert b.cell == (1, 0) and b.simulated is None and b.distances == (0.0,) and b.servo_profile is None
    with BenchLog.open(tmp_path, create=True) as log, pytest.raises(ValueError, match="finite and >= 0"):
        log.add((1, 0), 1.0, [float("nan")], {})
    with BenchLog.open(tmp_path, create=True) as log, pytest.raises(ValueError, match="at least one"):
        log.add((1, 0), 1.0, [], {})
    assert len(read_measurements(tmp_path)) == 2  # nothing half-written


def test_reading_never_creates_or_writes_a_log(tmp_path: Path) -> None:
    assert read_measurements(tmp_path) == [] and not has_bench_log(tmp_path)
    with pytest.raises(StoreError, match="no bench log yet") as info:
        BenchLog.open(tmp_path)
    assert "\n" not in str(info.value) and not (tmp_path / BENCH_LOG_NAME).exists()
    with BenchLog.open(tmp_path, create=True) as log:
        log.add((2, 1), 0.5, [0.3], {})
    with BenchLog.open(tmp_path) as log, pytest.raises(sqlite3.OperationalError, match="readonly"):
        log._conn.execute("DELETE FROM plays")


def test_a_damaged_or_newer_log_is_one_line(tmp_path: Path) -> None:
    (tmp_path / BENCH_LOG_NAME).write_bytes(b"not a database at all" * 20)
    with pytest.raises(StoreError) as info:
        read_measurements(tmp_path)
    assert "cannot open the bench log" in str(info.value) and "\n" not in str(info.value)
    other = tmp_path / "other"
    other.mkdir()
    with BenchLog.open(other, create=True):
        pass
    c = sqlite3.connect(other / BENCH_LOG_NAME)
    with c:
        c.execute("UPDATE meta SET value = '99' WHERE key = 'version'")
    c.close()
    with pytest.raises(StoreError, match="bench log version 99 is newer than this modbot reads"):
        read_measurements(other)
    foreign = tmp_path / "foreign"
    foreign.mkdir()
    c = sqlite3.connect(foreign / BENCH_LOG_NAME)
    with c:
        c.execute("CREATE TABLE meta (key TEXT PRIMARY KEY, value TEXT NOT NULL)")
        c.execute("INSERT INTO meta VALUES ('format', 'something else')")
    c.close()
    with pytest.raises(StoreError, match="not a modbot bench log"):
        read_measurements(foreign)


def test_a_version_1_log_reads_as_tape_and_is_upgraded_when_written(tmp_path: Path) -> None:
    """Version 2 adds how a distance was measured; a log written by an older modbot keeps its
    plays (measured with a tape) and gains the column on the next write."""
    conn = sqlite3.connect(tmp_path / BENCH_LOG_NAME)
    conn.executescript(
        "CREATE TABLE meta (key TEXT PRIMARY KEY, value TEXT NOT NULL);"
        "CREATE TABLE plays (id INTEGER PRIMARY KEY, m INTEGER NOT NULL, j INTEGER NOT NULL, simulated REAL,"
        " recorded REAL NOT NULL, robot TEXT NOT NULL, servo_profile TEXT, note TEXT NOT NULL);"
        "CREATE TABLE trials (play INTEGER NOT NULL REFERENCES plays(id), k INTEGER NOT NULL,"
        " distance REAL NOT NULL, PRIMARY KEY (play, k)) WITHOUT ROWID;"
        "INSERT INTO meta VALUES ('format', 'modbot-bench-log'), ('version', '1');"
        "INSERT INTO plays VALUES (1, 3, 2, 1.0, 1000.0, '{}', NULL, 'old');"
        "INSERT INTO trials VALUES (1, 0, 0.4);"
    )
    conn.commit()
    conn.close()
    (old,) = read_measurements(tmp_path)
    assert old.source == "tape" and old.distances == (0.4,)
    with BenchLog.open(tmp_path) as log:
        assert log.version == 1  # reading never writes
    with BenchLog.open(tmp_path, create=True) as log:
        assert log.version == 2
        log.add((3, 2), 1.0, [0.45], {}, source="camera")
        with pytest.raises(ValueError, match="source must be one of"):
            log.add((3, 2), 1.0, [0.45], {}, source="guess")
    assert [m.source for m in read_measurements(tmp_path)] == ["tape", "camera"]
    from modbot.analysis.transfer import cell_gaps

    (gap,) = cell_gaps(read_measurements(tmp_path))
    assert gap.trials == 2 and gap.source == "camera+tape"


#: A value edited into a bench log behind modbot's back, and what the one error line says.
DAMAGE = {
    "recorded-huge": ("UPDATE plays SET recorded = 1e300", "recorded is 1e+300, expected a number in 0..1e+10"),
    "recorded-text": ("UPDATE plays SET recorded = 'nan'", "recorded is 'nan', expected a number"),
    "recorded-null-nan": ("UPDATE plays SET simulated = 'x'", "simulated is 'x', expected a number"),
    "distance-infinite": ("UPDATE trials SET distance = 1e999", "distance is inf, expected a number in 0..1e+06"),
    "distance-negative": ("UPDATE trials SET distance = -0.5", "distance is -0.5"),
    "robot-a-list": ("UPDATE plays SET robot = '[]'", "robot is '[]', expected a robot file's mapping"),
    "robot-not-json": ("UPDATE plays SET robot = '{oops'", "robot is '{oops'"),
    "m-negative": ("UPDATE plays SET m = -5", "m is -5, expected an integer in 0..999999"),
    "j-fractional": ("UPDATE plays SET j = 1.5", "j is 1.5, expected an integer"),
    "note-a-blob": ("UPDATE plays SET note = x'00'", "note is b'\\x00', expected text"),
    "no-trial": ("DELETE FROM trials", "the play has no trial"),
    "trial-of-no-play": ("UPDATE trials SET play = 'one'", "play is 'one', expected an integer"),
    "source-unknown": ("UPDATE plays SET source = 'guess'", "source is 'guess', expected one of tape, camera"),
}


@pytest.mark.parametrize("case", sorted(DAMAGE))
def test_a_damaged_log_is_read_value_by_value_and_is_one_line(tmp_path: Path, case: str) -> None:
    from helpers import assert_one_line_error, run_main
    from helpers.store import write_store

    sql, words = DAMAGE[case]
    run = write_store(tmp_path / "run")
    with BenchLog.open(run, create=True) as log:
        log.add((2, 1), 0.5, [0.3, 0.31], {"format": "modbot-robot"}, recorded=1000.0)
    c = sqlite3.connect(run / BENCH_LOG_NAME)
    with c:
        c.execute(sql)
    c.close()
    before = (run / BENCH_LOG_NAME).read_bytes()
    with pytest.raises(StoreError) as info:
        read_measurements(run)
    assert f"{run / BENCH_LOG_NAME}: bench log is damaged" in str(info.value) and words in str(info.value)
    commands = [("gap", "--run", run)]
    if case == "recorded-huge":  # the report reads the log through the same reader: once is enough
        commands.append(("report", run, "--out", tmp_path / "rep", "--no-gifs"))
    for argv in commands:
        result = run_main(*argv)
        assert result.returncode == 2
        assert_one_line_error(result, "bench log is damaged", words)
    assert (run / BENCH_LOG_NAME).read_bytes() == before
    assert sorted(p.name for p in run.iterdir()) == [BENCH_LOG_NAME, "run.sqlite"] and not (tmp_path / "rep").exists()


def test_a_fifo_or_a_link_in_place_of_the_bench_log_is_refused_without_blocking(tmp_path: Path) -> None:
    """Issue 18: reading never opens a FIFO (SQLite would block on it); appending never goes
    through a link (it pointed at another run's log)."""
    run = tmp_path / "run"
    run.mkdir()
    os.mkfifo(run / "bench.sqlite")
    for create in (False, True):
        with pytest.raises(StoreError, match="not a regular file"):
            BenchLog.open(run, create=create)
    (run / "bench.sqlite").unlink()
    other = tmp_path / "other.sqlite"
    other.write_bytes(b"")
    (run / "bench.sqlite").symlink_to(other)
    with pytest.raises(StoreError, match="symbolic link"):
        BenchLog.open(run, create=True)
    assert other.read_bytes() == b""
