"""How modbot opens an SQLite file of a run folder: for reading without writing anything,
or for writing under an exclusive lock.

A reader in a folder it may write opens the file normally with writes refused (``query_only``):
SQLite then removes the side files it made (``-wal``, ``-shm``) when it closes, so reading a
run leaves its folder as it was. A reader that may not write the file or its folder (a
read-only file system or permissions: a copied archive, a shared disk) opens it read-only,
and immutable when no ``-shm`` exists, so nothing at all is created; the only store it
cannot read is one whose write-ahead log still holds changes (a run killed mid-write) where
no ``-shm`` can be made: it is told to copy the folder somewhere writable.
"""

from __future__ import annotations

import os
import sqlite3
from pathlib import Path

from modbot.errors import StoreError

#: How long a connection waits for another one's lock (s).
TIMEOUT = 30


def side_file(path: Path, suffix: str) -> Path:
    """One of SQLite's side files of ``path`` (``-wal``, ``-shm``, ``-journal``)."""
    return path.with_name(path.name + suffix)


def writable(path: Path) -> bool:
    """True when this process may write ``path`` (or create it) and create files beside it
    (False on a read-only file system even for root, whom permissions do not stop)."""
    return (not path.exists() or os.access(path, os.W_OK)) and os.access(path.parent, os.W_OK)


def _hot_wal(path: Path) -> bool:
    try:
        return side_file(path, "-wal").stat().st_size > 0
    except OSError:
        return False


def connect_immutable(path: Path) -> sqlite3.Connection | None:
    """A connection that reads ``path`` as it is on disk and creates no file (SQLite's
    ``immutable``); None when its write-ahead log holds changes this would not see."""
    if _hot_wal(path):
        return None
    return sqlite3.connect(f"{path.resolve().as_uri()}?mode=ro&immutable=1", uri=True, timeout=TIMEOUT)


def connect_for_reading(path: Path, what: str = "run store") -> sqlite3.Connection:
    """A connection that refuses every write and leaves the folder as it found it.

    (A normal reader that closes last folds a write-ahead log a killed writer left into the
    file, which only restores its last committed state.)
    """
    if writable(path):
        conn = sqlite3.connect(path, timeout=TIMEOUT)
        conn.execute("PRAGMA query_only = ON")
        return conn
    if side_file(path, "-shm").exists():  # a writer's shared memory: SQLite reads it read-only
        return sqlite3.connect(f"{path.resolve().as_uri()}?mode=ro", uri=True, timeout=TIMEOUT)
    frozen = connect_immutable(path)
    if frozen is None:
        raise StoreError(
            f"{path}: cannot read this {what} where it is: its folder is read-only and its write-ahead "
            f"log ({path.name}-wal) holds changes; copy the folder somewhere writable and read the copy"
        )
    return frozen


def refuse_read_only(path: Path, what: str) -> None:
    """StoreError when ``path`` cannot be written here (it can still be read)."""
    if not writable(path):
        raise StoreError(
            f"{path} is read-only here (a read-only file system or permissions): it can be read "
            f"but not {what}; copy the run folder somewhere writable"
        )


def lock_for_writing(path: Path) -> int | None:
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
