"""The layering of docs/architecture.md holds in the code: each package imports only what its
row of the table allows (read from the page itself, so the page cannot drift)."""

from __future__ import annotations

import ast
import re
from pathlib import Path

import modbot

PACKAGE = Path(modbot.__file__).parent
DOC = PACKAGE.parent / "docs" / "architecture.md"


def _allowed() -> dict[str, set[str] | None]:
    """package -> the packages it may import (None: everything below it)."""
    table: dict[str, set[str] | None] = {}
    for line in DOC.read_text(encoding="utf-8").splitlines():
        match = re.match(r"^\| `(\w+)` \| .* \| (.*) \|$", line)
        if not match:
            continue
        name, may = match.group(1), match.group(2).strip()
        if may == "everything below it":
            table[name] = None
        else:
            table[name] = set() if may == "—" else {p.strip() for p in may.split(",")}
    return table


def _layer_of(path: Path) -> str:
    rel = path.relative_to(PACKAGE).parts
    return rel[0] if len(rel) > 1 else rel[0].removesuffix(".py")


def _imported_layers(path: Path) -> set[str]:
    out: set[str] = set()
    for node in ast.walk(ast.parse(path.read_text(encoding="utf-8"))):
        names: list[str] = []
        if isinstance(node, ast.Import):
            names = [a.name for a in node.names]
        elif isinstance(node, ast.ImportFrom) and node.module and node.level == 0:
            names = [node.module]
        out |= {n.split(".")[1] for n in names if n.startswith("modbot.")}
    return out


def test_the_table_names_every_package() -> None:
    table = _allowed()
    layers = {_layer_of(p) for p in PACKAGE.rglob("*.py")} - {"__init__", "__main__", "sim_models"}
    assert layers <= set(table), f"add a row to docs/architecture.md for {sorted(layers - set(table))}"
    assert table["cli"] is None and table["control"] == set()


def test_every_import_is_allowed_by_the_table() -> None:
    table = _allowed()
    wrong = []
    for path in PACKAGE.rglob("*.py"):
        layer = _layer_of(path)
        allowed = table.get(layer)
        if allowed is None:
            continue
        extra = _imported_layers(path) - allowed - {layer}
        if extra:
            wrong.append(f"{path.relative_to(PACKAGE)} imports {sorted(extra)}")
    assert not wrong, "; ".join(wrong)


def test_nothing_imports_the_command_line() -> None:
    for path in PACKAGE.rglob("*.py"):
        if _layer_of(path) not in ("cli", "__main__"):
            assert "cli" not in _imported_layers(path), path
