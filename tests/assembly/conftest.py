"""Fixtures: a hand-built robot with a known guide, and one tiny real run per session."""

from __future__ import annotations

from pathlib import Path

import pytest

from helpers import run_main
from modbot.genome.tree import Genome, rect, servo

TINY = "evaluations: 60\ninitial_population: 40\nbatch_size: 20\nevaluation: {warmup: 0.2, duration: 0.5}\n"


def hand_built() -> Genome:
    """Root Rect; a servo on +x turned 90° carrying a Rect on its far end; a servo on +z."""
    return Genome(
        rect(
            0,
            **{
                "+x": servo((0.5, 1.0, 0.0, 0.1), 1, **{"+x": rect()}),
                "+z": servo((-0.3, 1.5, 0.2, 0.0), 0),
            },
        )
    )


@pytest.fixture
def genome() -> Genome:
    return hand_built()


@pytest.fixture(scope="session")
def tiny_run(tmp_path_factory: pytest.TempPathFactory) -> Path:
    """A real MAP-Elites run of 60 evaluations (about 2 s), shared by the CLI tests."""
    base = tmp_path_factory.mktemp("tiny")
    cfg = base / "tiny.yaml"
    cfg.write_text(TINY)
    out = base / "run"
    r = run_main(
        "evolve", "--algorithm", "map-elites", "--config", cfg, "--seed", "1", "--out", out, "--workers", "1", "--quiet"
    )
    assert r.returncode == 0, r.stderr
    return out
