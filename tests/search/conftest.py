"""Fixtures of the search tests."""

from __future__ import annotations

from pathlib import Path

import pytest

from helpers.search import evolve_args, write_config


@pytest.fixture
def tiny_config(tmp_path: Path) -> Path:
    return write_config(tmp_path / "tiny.yaml")


@pytest.fixture
def finished_run(tmp_path: Path, tiny_config: Path) -> Path:
    """A finished ea run of the tiny config, seed 1, in tmp_path/run (a subprocess, as a user runs it)."""
    from helpers import run_cli

    out = tmp_path / "run"
    result = run_cli(*evolve_args(tiny_config, out))
    assert result.returncode == 0, result.stderr
    return out
