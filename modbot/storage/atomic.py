"""Creating a store file atomically: complete, or absent.

A new store is built in a temporary file in the run folder (``.run.sqlite.<random>.tmp``),
closed, and then hard-linked to its name, which fails when the name already exists: so a
kill at any instant leaves the name either absent or naming a complete store, and of two
processes creating the same store at once exactly one wins. A builder holds an exclusive
flock on its temporary file while it works, so the next creation in that folder removes
the temporary files of builders that were killed (their lock died with them) and leaves
the ones still being built alone.

A temporary file is created and locked, and the leftovers are swept, under a short flock
of the folder itself: a sweeper that found a builder's file in the instant between its
creation and its lock would take it for a leftover and delete it (and its -wal) under the
builder, whose SQLite then fails with "disk I/O error". A file is removed only while its
name still names the file whose lock the sweeper holds.
"""

from __future__ import annotations

import contextlib
import os
import secrets
import sqlite3
from collections.abc import Callable, Iterator
from pathlib import Path

from modbot.errors import StoreError
from modbot.storage.schema import is_blank

#: SQLite's side files of a database (removed with a temporary store).
_SIDE_FILES = ("-wal", "-shm", "-journal")


def already_a_run(run_dir: Path) -> StoreError:
    """The error for creating a store where there is one."""
    return StoreError(f"{run_dir} already holds a run; use --resume to continue it or choose another --out")


def _flock(fd: int) -> bool:
    """Take an exclusive flock without waiting; True when taken (always where there is none)."""
    try:
        import fcntl
    except ImportError:  # pragma: no cover - not POSIX
        return True
    try:
        fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
    except OSError:
        return False
    return True


def _remove(path: Path) -> None:
    for name in (path, *(path.with_name(path.name + side) for side in _SIDE_FILES)):
        with contextlib.suppress(FileNotFoundError):
            name.unlink()


def temp_names(path: Path) -> list[Path]:
    """The temporary files of stores being built (or left by killed builders) for `path`."""
    return sorted(path.parent.glob(f".{path.name}.*.tmp"))


@contextlib.contextmanager
def _folder_locked(folder: Path) -> Iterator[None]:
    """An exclusive flock of the folder for a few system calls (none where a folder cannot be
    locked: not POSIX, or a network file system that locks only files open for writing)."""
    try:
        import fcntl

        fd = os.open(folder, os.O_RDONLY | os.O_DIRECTORY)
    except (ImportError, OSError):  # pragma: no cover - not POSIX, or an unreadable folder
        yield
        return
    try:
        with contextlib.suppress(OSError):  # a file system without flock on folders
            fcntl.flock(fd, fcntl.LOCK_EX)
        yield
    finally:
        os.close(fd)  # drops the lock


def _same_file(fd: int, name: Path) -> bool:
    try:
        a, b = os.fstat(fd), os.stat(name, follow_symlinks=False)
    except OSError:
        return False
    return (a.st_dev, a.st_ino) == (b.st_dev, b.st_ino)


def sweep_stale(path: Path) -> None:
    """Remove the temporary files that killed builders of `path` left (no one holds their
    lock). Call it with the folder locked (`_folder_locked`)."""
    for tmp in temp_names(path):
        try:
            fd = os.open(tmp, os.O_RDONLY | os.O_NOFOLLOW)
        except OSError:
            continue
        try:
            if _flock(fd) and _same_file(fd, tmp):
                _remove(tmp)
        finally:
            os.close(fd)


def _new_locked_temp(path: Path) -> tuple[Path, int]:
    """A fresh temporary file for building `path`, locked by this builder before any sweeper
    can see it; the leftovers of killed builders are swept on the way."""
    tmp = path.with_name(f".{path.name}.{secrets.token_hex(6)}.tmp")
    with _folder_locked(path.parent):
        sweep_stale(path)
        try:
            fd = os.open(tmp, os.O_RDWR | os.O_CREAT | os.O_EXCL | os.O_NOFOLLOW, 0o644)
        except OSError as exc:
            raise StoreError(f"cannot create a run store in {path.parent}: {exc.strerror or exc}") from None
        if not _flock(fd):  # pragma: no cover - a fresh file no one else can have locked
            os.close(fd)
            raise StoreError(f"cannot create a run store in {path.parent}: cannot lock {tmp.name}")
    return tmp, fd


def build_atomically(path: Path, fill: Callable[[sqlite3.Connection], None], *, exist_ok: bool = False) -> None:
    """Build the SQLite database `path` with `fill` and put it in place, complete.

    StoreError "already holds a run" when `path` exists (unless it is a blank file that an
    older modbot killed while creating it: that one is replaced; or `exist_ok`: then the
    one that is there, made by someone else meanwhile, is kept), or when the folder cannot
    be written.
    """
    tmp, fd = _new_locked_temp(path)
    try:
        try:
            conn = sqlite3.connect(tmp, timeout=30)
            try:
                fill(conn)
            finally:
                conn.close()
        except sqlite3.Error as exc:
            raise StoreError(f"cannot create a run store in {path.parent}: {exc}") from None
        try:
            _publish(tmp, path)
        except StoreError:
            if not (exist_ok and path.exists()):
                raise
    finally:
        _remove(tmp)
        os.close(fd)


def _publish(tmp: Path, path: Path) -> None:
    """Give the finished `tmp` its name `path`, never replacing a store someone else made."""
    try:
        os.link(tmp, path)
        return
    except FileExistsError:
        if not is_blank(path):
            raise already_a_run(path.parent) from None
    except OSError:  # a file system without hard links: a rename that checks first
        if path.exists() and not is_blank(path):
            raise already_a_run(path.parent) from None
    try:
        os.replace(tmp, path)
    except OSError as exc:
        raise StoreError(f"cannot create a run store in {path.parent}: {exc.strerror or exc}") from None
