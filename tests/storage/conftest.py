"""Fixtures of the storage tests."""

from __future__ import annotations

from pathlib import Path

import pytest

from helpers.store import write_store


@pytest.fixture
def store_dir(tmp_path: Path) -> Path:
    return write_store(tmp_path / "run")
