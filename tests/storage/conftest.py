"""Fixtures of the storage tests: a store with known contents, and damaging it."""

from __future__ import annotations

from collections.abc import Callable
from pathlib import Path
from typing import Any

import pytest

from helpers.store import edit, write_store


@pytest.fixture
def store_dir(tmp_path: Path) -> Path:
    return write_store(tmp_path / "run")


@pytest.fixture
def damage(store_dir: Path) -> Callable[..., Path]:
    """``damage(sql, params=())``: one statement on `store_dir` behind modbot's back, as a user
    with sqlite3 can; returns the run folder."""

    def apply(sql: str, params: tuple[Any, ...] = ()) -> Path:
        with edit(store_dir) as conn:
            conn.execute(sql, params)
        return store_dir

    return apply
