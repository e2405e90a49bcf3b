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
