"""Fixtures of the search tests."""

from __future__ import annotations

from pathlib import Path

import pytest

from helpers.search import write_config


@pytest.fixture
def tiny_config(tmp_path: Path) -> Path:
    return write_config(tmp_path / "tiny.yaml")
