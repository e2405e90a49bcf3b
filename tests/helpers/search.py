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


def tiny_run(base: Path, algorithm: str = "map-elites", seed: int = 1) -> Path:
    """A real run of TINY (60 evaluations, about 2 s) in base/run; returns the run folder."""
    from helpers.cli import run_main

    out = base / "run"
    result = run_main(
        "evolve", "--algorithm", algorithm, "--config", write_config(base / "tiny.yaml"), "--seed", str(seed),
        "--out", out, "--workers", "1", "--quiet",
    )  # fmt: skip
    assert result.returncode == 0, result.stderr
    return out
