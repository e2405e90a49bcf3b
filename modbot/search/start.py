"""Starting a new run: its configuration, seed and folder, all checked before anything is
created; then its store. `modbot evolve` and `modbot.evolve` both start runs through here,
so a run started from Python is the run the command would have started."""

from __future__ import annotations

import datetime as dt
import os
from collections.abc import Mapping
from dataclasses import dataclass, replace
from pathlib import Path
from typing import Any

from modbot.config.schema import RunConfig, read_config_file, resolve_config
from modbot.errors import ConfigError
from modbot.search.request import EvolveRequest, check_seed
from modbot.storage import RunStore, is_blank, store_path
from modbot.storage.atomic import already_a_run
from modbot.userfiles import Inputs, check_output_path


@dataclass(frozen=True)
class NewRun:
    """What a new run will be: its validated configuration, its seed and its folder."""

    config: RunConfig
    seed: int
    out: Path


def default_run_dir(algorithm: str, seed: int, root: Path = Path("runs")) -> Path:
    """A new folder under root named after the algorithm, the time and the seed."""
    stamp = dt.datetime.now().strftime("%Y%m%d-%H%M%S")
    base = root / f"{algorithm}-{stamp}-seed{seed}"
    out, k = base, 1
    while out.exists():
        k += 1
        out = base.with_name(f"{base.name}-{k}")
    return out


def check_run_folder(out: Path, inputs: Inputs = ()) -> None:
    """Refuse a run folder that cannot become one (a file, or under one, or not writable, or
    its store one of the run's `inputs`)."""
    if out.exists() and not out.is_dir():
        raise ConfigError(f"--out {out} is a file, not a run folder")
    check_output_path(out / "run.sqlite", "run store", ConfigError, inputs=inputs)


def plan_run(request: EvolveRequest) -> NewRun:
    """The algorithm's defaults <- ``config`` (a YAML file or a mapping) <- ``evaluations``,
    ``servo_profile``, ``world`` (a world file), ``worlds`` (a world distribution) and
    ``robust`` (its count of worlds), validated; the seed (drawn when None), from which a
    distribution's worlds are drawn unless the config names `worlds_seed`; the folder (a new
    one under ./runs/ when None), which must not hold a run. Nothing is created yet. A new run
    has the bench's thermal protection unless its config says `protection: false`."""
    import numpy as np

    algorithm, config = request.algorithm, request.config
    if not algorithm and config is None:
        raise ConfigError("choose --algorithm (ea, nsga2 or map-elites) or give a --config with an 'algorithm' key")
    seed = request.seed
    if seed is None:
        seed = int(np.random.SeedSequence().generate_state(1)[0] % (2**31))
    seed = check_seed(seed)
    resolved = resolve_config(algorithm, *_user_config(request), source=_source(config), new_run=True)
    resolved = with_worlds_seed(resolved, seed)
    folder = request.out if request.out is not None else default_run_dir(resolved.algorithm, seed)
    files = [f if isinstance(f, Path) else None for f in (config, request.servo_profile, request.world, request.worlds)]
    check_run_folder(folder, files)
    path = store_path(folder)
    if path.exists() and not is_blank(path):
        raise already_a_run(folder)
    return NewRun(resolved, seed, folder)


def _source(config: Path | Mapping[str, Any] | None) -> str:
    if config is None:
        return "command line"
    return "config mapping" if isinstance(config, Mapping) else os.fspath(config)


def _user_config(request: EvolveRequest) -> tuple[dict[str, Any], dict[str, object]]:
    """The user's mapping (a file read, a mapping copied) and the overrides on top of it."""
    config = request.config
    user = {} if config is None else dict(config) if isinstance(config, Mapping) else read_config_file(config)
    overrides: dict[str, object] = {"evaluations": request.evaluations}
    evaluation: dict[str, object] = {}
    for key in ("servo_profile", "world", "worlds"):
        value = getattr(request, key)
        if value is not None:
            evaluation[key] = dict(value) if isinstance(value, Mapping) else os.fspath(value)
    for key in ("robust", "recheck", "prune"):
        if getattr(request, key) is not None:
            evaluation[key] = getattr(request, key)
    if evaluation:
        overrides["evaluation"] = evaluation
    return user, overrides


def with_worlds_seed(config: RunConfig, seed: int) -> RunConfig:
    """`config` with its world distribution drawn from `seed` unless it names its own worlds_seed."""
    ev = config.evaluation
    if ev.worlds is None or ev.worlds_seed is not None:
        return config
    return replace(config, evaluation=replace(ev, worlds_seed=seed))


def resume_conflict(
    config: RunConfig,
    worlds: str | os.PathLike[str] | Mapping[str, Any] | None,
    robust: int | None,
    recheck: int | None = None,
    prune: bool | None = None,
) -> str | None:
    """Why a stored run cannot be resumed with this world distribution (a file or its content),
    count, recheck and pruning (None: it can: not given, or the same content and counts)."""
    from modbot.simulation.world_distribution import load_world_distribution, parse_world_distribution

    ev = config.evaluation
    kept = "one world" if ev.worlds is None else f"{ev.worlds.label()} ({ev.robust_count} a robot)"
    if worlds is not None:
        if isinstance(worlds, Mapping):
            given = parse_world_distribution(dict(worlds), "worlds mapping")
        else:
            given = load_world_distribution(Path(worlds))
        if ev.worlds is None or given.content() != ev.worlds.content():
            return f"simulates {kept}; --worlds cannot change a run being resumed"
    if robust is not None and robust != ev.robust_count:
        return f"simulates {kept}; --robust cannot change a run being resumed"
    if recheck is not None and recheck != ev.recheck:
        return f"rechecks its best in {ev.recheck} unseen worlds; --recheck cannot change a run being resumed"
    if prune is not None and prune != ev.prune:
        option = "--prune" if prune else "--no-prune"
        return f"was started {'with' if ev.prune else 'without'} pruning; {option} cannot change a run being resumed"
    return None


def create_store(run: NewRun) -> RunStore:
    """The new run's store, created atomically (complete or absent, one winner of a race)."""
    return RunStore.create(run.out, algorithm=run.config.algorithm, seed=run.seed, config=run.config.to_dict())
