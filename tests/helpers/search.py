"""Tiny search configurations so every algorithm runs end to end in about a second."""

from __future__ import annotations

from pathlib import Path

import yaml

TINY = {"evaluations": 60, "initial_population": 20, "batch_size": 20, "evaluation": {"warmup": 0.2, "duration": 0.5}}


def write_config(path: Path, **overrides: object) -> Path:
    """TINY with `overrides` as a YAML config file at `path`."""
    cfg = {**TINY, **overrides}
    path.write_text(yaml.safe_dump(cfg))
    return path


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


def tiny_run(base: Path, algorithm: str = "map-elites", seed: int = 1) -> Path:
    """A real run of TINY (60 evaluations, about 2 s) in base/run; returns the run folder."""
    from helpers.cli import run_main

    out = base / "run"
    result = run_main(*evolve_args(write_config(base / "tiny.yaml"), out, algorithm=algorithm, seed=seed))
    assert result.returncode == 0, result.stderr
    return out
