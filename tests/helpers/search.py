"""The suite's one tiny search configuration, so every algorithm runs end to end in about a
second, and the runs made of it (the session's shared run is `tiny_run` in tests/conftest.py)."""

from __future__ import annotations

import shutil
from pathlib import Path
from typing import Any

import yaml

#: The one tiny run configuration of the suite (a test that needs another budget overrides a key).
TINY: dict[str, Any] = {
    "evaluations": 60,
    "initial_population": 20,
    "batch_size": 20,
    "evaluation": {"warmup": 0.2, "duration": 0.5},
}


#: A small world distribution (friction, mass, stall torque) for the robust searches of the suite.
SMALL_WORLDS: dict[str, Any] = {
    "floor": {"friction_scale": {"range": [0.6, 1.4]}},
    "mass": {"scale": {"range": [0.9, 1.2]}},
    "servo": {"scale": {"stall_torque": {"range": [0.7, 1.0]}}},
}


def small_worlds(folder: Path) -> Path:
    """SMALL_WORLDS as a world distribution file in `folder`."""
    path = folder / "d.yaml"
    path.write_text(yaml.safe_dump(SMALL_WORLDS))
    return path


def tiny_config(**overrides: object) -> dict[str, Any]:
    """TINY with `overrides` (top-level keys) on top."""
    return {**TINY, **overrides}


def tiny_yaml(**overrides: object) -> str:
    """TINY with `overrides`, as the text of a YAML config file."""
    return yaml.safe_dump(tiny_config(**overrides))


def write_config(path: Path, **overrides: object) -> Path:
    """TINY with `overrides` as a YAML config file at `path`."""
    path.write_text(tiny_yaml(**overrides))
    return path


def make_run(out: Path, algorithm: str = "map-elites", seed: int = 1, *, workers: int = 1, **overrides: object) -> Path:
    """A real finished run of TINY (with `overrides`) into `out`, through the library on
    `workers` local workers (as `modbot evolve --workers N` makes it); returns `out`."""
    from modbot.search.backend import Backend
    from modbot.search.evolve import evolve
    from modbot.search.request import EvolveRequest

    request = EvolveRequest(
        algorithm=algorithm, config=tiny_config(**overrides), seed=seed, out=out, backend=Backend(workers=workers)
    )
    assert evolve(request).summary.status == "finished"
    return out


def copy_run(run: Path, into: Path, name: str = "run") -> Path:
    """A copy of a run folder (the shared `tiny_run` is read, never written): into/NAME."""
    return Path(shutil.copytree(run, into / name))


def store_contents(run_dir: Path) -> dict[str, list]:
    """Every table of a run store that must not depend on how, where or in how many
    sittings it ran (wall times and the creation time left out)."""
    import sqlite3

    c = sqlite3.connect(run_dir / "run.sqlite")
    try:
        return {
            "generations": c.execute(
                "SELECT gen, evaluations, max_fitness, mean_fitness, qd_score, coverage, "
                "filled, invalid, batch, simulated, reused FROM generations ORDER BY gen"
            ).fetchall(),
            "evaluations": c.execute("SELECT * FROM evaluations ORDER BY gen, idx").fetchall(),
            "results": c.execute("SELECT * FROM results ORDER BY key").fetchall(),
            "population": c.execute("SELECT * FROM population ORDER BY gen, m, j").fetchall(),
            "elites": c.execute("SELECT * FROM elites ORDER BY m, j, gen").fetchall(),
            "checkpoint": c.execute("SELECT * FROM checkpoint").fetchall(),
            "meta": c.execute("SELECT key, value FROM meta WHERE key NOT IN ('created') ORDER BY key").fetchall(),
        }
    finally:
        c.close()


def evolve_args(
    config: Path, out: Path, *, algorithm: str = "ea", seed: int = 1, workers: int = 1, quiet: bool = True
) -> tuple[str, ...]:
    """The arguments of `modbot evolve` of ``config`` into ``out`` on local workers."""
    argv = ("evolve", "--algorithm", algorithm, "--config", str(config), "--seed", str(seed), "--out", str(out))
    return (*argv, "--workers", str(workers), *(("--quiet",) if quiet else ()))


def experiment_stores(config: Path, out: Path, *extra: str | Path) -> tuple[list[Path], object]:
    """A two-run experiment (ea and map-elites, 40 evaluations) of ``config`` into ``out``
    with ``extra`` options; the run folders, and the result of starting it again without them."""
    from helpers.cli import run_main

    argv = ("experiment", "--config", config, "--repetitions", "1", "--algorithms", "ea,map-elites")
    argv += ("--evaluations", "40", "--out", out, "--workers", "1", "--quiet")
    r = run_main(*argv, *extra)
    assert r.returncode == 0, r.stderr
    runs = sorted(p.parent for p in out.rglob("run.sqlite"))
    assert len(runs) == 2
    return runs, run_main(*argv)


def evolve_ok(*args: str | Path) -> str:
    """`modbot evolve` on one worker, quietly, that must succeed; its stderr."""
    from helpers.cli import run_main

    r = run_main("evolve", "--workers", "1", "--quiet", *args)
    assert r.returncode == 0, r.stderr
    return str(r.stderr)


def best_cell(run: Path) -> tuple[str, float]:
    """The fittest elite with a joint of a run: its cell as ROBOT ("M,J") and its fitness."""
    from modbot.storage import RunStore

    with RunStore.open(run) as store:
        (m, j), elite = max(((k, e) for k, e in store.elites().items() if k[1] >= 1), key=lambda kv: kv[1].fitness)
    return f"{m},{j}", elite.fitness


def printed_fitness(stdout: str) -> float:
    """The fitness `modbot evaluate` printed."""
    return float(stdout.split("fitness ", 1)[1].split(" m", 1)[0])
