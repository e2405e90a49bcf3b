"""A tiny real run shared by the viewing tests."""

from __future__ import annotations

from pathlib import Path

import pytest

from helpers.search import tiny_run


@pytest.fixture(scope="session")
def run_dir(tmp_path_factory: pytest.TempPathFactory) -> Path:
    return tiny_run(tmp_path_factory.mktemp("viewing-run"))
