"""Finding runs on disk: the one place that knows what a run folder looks like.

A run is a folder holding `run.sqlite` (`modbot evolve` writes `./runs/<alg>-<time>-seed<S>/`,
`modbot experiment` writes `OUT/<alg>/rep-NN/`). `modbot cells`, `assemble` and `play` name
one run (`resolve_run`: the newest under ./runs/ when none is named, so "evolve, then
assemble" needs no path); `modbot report` collects every store under some folders
(`find_stores`).
"""

from __future__ import annotations

import os
import re
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path

from modbot.errors import StoreError, counted
from modbot.repertoire import RunArchive
from modbot.storage.run_store import RunStore
from modbot.storage.schema import STORE_NAME

#: Where `modbot evolve` puts runs by default (relative to the working directory).
DEFAULT_RUNS_ROOT = Path("runs")


class NoRunError(StoreError):
    """No run was given and none was found where runs are kept (./runs/), or the folder
    named is not a single run."""


def is_run(path: Path) -> bool:
    """True when ``path`` is a run folder (it holds a store)."""
    return (path / STORE_NAME).is_file()


def runs_under(root: Path, max_depth: int = 3) -> list[Path]:
    """Every run folder at most max_depth levels below root (an experiment nests runs 2 deep),
    sorted level by level; a run folder is not searched further."""
    found: list[Path] = []
    frontier = [root]
    for _ in range(max_depth):
        nxt: list[Path] = []
        for d in frontier:
            try:
                subs = sorted(p for p in d.iterdir() if p.is_dir())
            except OSError:
                continue
            for p in subs:
                (found if is_run(p) else nxt).append(p)
        frontier = nxt
    return found


def run_created(run_dir: Path) -> float:
    """When a run was created: the store's record, else the folder's mtime (taken before the
    store is opened, since opening a WAL store can touch the folder)."""
    mtime = run_dir.stat().st_mtime
    try:
        with RunStore.open(run_dir, check=False) as store:
            created = store.created
    except StoreError:
        created = None
    return mtime if created is None else created


def newest_run(root: Path = DEFAULT_RUNS_ROOT) -> Path:
    """The most recently created run under root; NoRunError when there is none."""
    runs = runs_under(root)
    if not runs:
        where = root if root.is_absolute() else f"./{root}"
        raise NoRunError(f"no run found under {where}/: run `modbot evolve` first or pass --run DIR")
    return max(runs, key=lambda p: (run_created(p), str(p)))


def resolve_run(run: str | os.PathLike[str] | None, root: Path = DEFAULT_RUNS_ROOT) -> Path:
    """The run folder to use: `run` itself (or the folder of a `run.sqlite`), or the newest
    under root when run is None (the command line's default for --run).

    A folder of runs (an experiment, or ./runs/ itself) is refused with the list of its runs,
    because picking one silently would hide which repetition the robot came from.
    """
    if run is None:
        return newest_run(root)
    run = Path(run)
    if run.is_file() and run.name == STORE_NAME:
        return run.parent
    if is_run(run):
        return run
    if not run.exists():
        raise NoRunError(f"{run}: no such run folder")
    inner = runs_under(run)
    if inner:
        shown = ", ".join(str(p) for p in inner[:4]) + (", ..." if len(inner) > 4 else "")
        raise NoRunError(
            f"{run} is a folder of {counted(len(inner), 'run')}, not one run; choose one with --run, e.g. {shown}"
        )
    raise NoRunError(f"{run}: no modbot run here (no {STORE_NAME})")


def run_name(run_dir: Path) -> str:
    """A short name for file names: the folder name, with the algorithm for `rep-NN` runs."""
    path = Path(os.path.abspath(run_dir))  # not resolve(): a symlinked run keeps its own name
    if re.fullmatch(r"rep-\d+", path.name):
        return f"{path.parent.name}-{path.name}"
    return path.name


def open_archive(
    run: str | os.PathLike[str] | None, root: Path = DEFAULT_RUNS_ROOT, *, newest: bool = False
) -> RunArchive:
    """A run's stored repertoire, read-only, over the run's own grid (its max_modules).

    ``run`` is a run folder (or its run.sqlite). The newest run under root is taken only
    when asked: ``run=None`` with ``newest=True`` (the command line's default for --run);
    ``run=None`` alone is an error rather than a guess, since the newest run may be another
    one, or one still running.
    """
    if run is None and not newest:
        raise NoRunError("no run named: give a run folder (or ask for the newest run under ./runs/)")
    run_dir = resolve_run(run, root)
    with RunStore.open(run_dir) as store:
        return RunArchive(
            run_dir=run_dir,
            name=run_name(run_dir),
            algorithm=store.algorithm,
            seed=store.seed,
            status=store.status,
            repertoire=store.repertoire(),
        )


# ---- collecting stores for a report ----------------------------------------------------
@dataclass(frozen=True)
class Skipped:
    """A folder or store left out of a report, and why."""

    path: Path
    reason: str


def find_stores(dirs: Sequence[str | Path]) -> tuple[list[Path], list[Skipped]]:
    """Every run.sqlite under the given folders, at any depth (a folder may be a run, an
    experiment or a folder of experiments; a file is taken as a store), each store once."""
    found: list[Path] = []
    skipped: list[Skipped] = []
    seen: set[Path] = set()
    for d in dirs:
        p = Path(d)
        if p.is_file():
            hits = [p]
        elif p.is_dir():
            hits = sorted(p.rglob(STORE_NAME))
        else:
            skipped.append(Skipped(p, "no such file or folder"))
            continue
        hits = [h for h in hits if h.is_file()]
        if not hits:
            skipped.append(Skipped(p, f"no modbot run here (no {STORE_NAME} in it or below)"))
        for h in hits:
            key = h.resolve()
            if key not in seen:
                seen.add(key)
                found.append(h)
    return found, skipped
