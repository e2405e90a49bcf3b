"""The repertoire sits low and the store's SQL stays in storage (read from the source)."""

from __future__ import annotations

import ast
from pathlib import Path

import modbot

ROOT = Path(modbot.__file__).parent


def _imports(path: Path) -> set[str]:
    tree = ast.parse(path.read_text(encoding="utf-8"))
    out: set[str] = set()
    for node in ast.walk(tree):
        if isinstance(node, ast.Import):
            out |= {a.name for a in node.names}
        elif isinstance(node, ast.ImportFrom) and node.module and node.level == 0:
            out.add(node.module)
    return out


def _package_imports(package: str) -> dict[Path, set[str]]:
    return {p: {m for m in _imports(p) if m.startswith("modbot")} for p in (ROOT / package).rglob("*.py")}


def test_repertoire_imports_only_genome_and_errors() -> None:
    for path, mods in _package_imports("repertoire").items():
        outside = {m for m in mods if not m.startswith(("modbot.repertoire", "modbot.genome", "modbot.errors"))}
        assert not outside, f"{path.name} imports {outside}"


def test_analysis_and_storage_do_not_import_search() -> None:
    for package in ("analysis", "storage", "repertoire"):
        for path, mods in _package_imports(package).items():
            assert not any(m.startswith("modbot.search") for m in mods), f"{path} imports search"


def test_only_storage_touches_sqlite() -> None:
    for path in ROOT.rglob("*.py"):
        if (ROOT / "storage") in path.parents:
            continue
        text = path.read_text(encoding="utf-8")
        assert "sqlite3" not in _imports(path) and ".conn." not in text and "store.conn" not in text, path
