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


HARDWARE = PACKAGE / "hardware"


def _hardware_parts() -> dict[str, set[str]]:
    """part of hardware/ -> the other parts it may import (the page's second table)."""
    table: dict[str, set[str]] = {}
    for line in DOC.read_text(encoding="utf-8").splitlines():
        match = re.match(r"^\| `hardware/([^`]+)` \| .* \| (.*) \|$", line)
        if match:
            may = match.group(2).strip()
            table[match.group(1)] = set() if may == "—" else {p.strip() for p in may.split(",")}
    return table


def _part_of(name: str) -> str:
    """The part of hardware/ a dotted module name (or a file's path parts) belongs to."""
    parts = name.split(".")[2:]
    return parts[0] if parts and (HARDWARE / parts[0]).is_dir() else "*.py"


def _module_name(path: Path) -> str:
    parts = list(path.relative_to(PACKAGE.parent).with_suffix("").parts)
    return ".".join(parts[:-1] if parts[-1] == "__init__" else parts)


def _imported_modules(path: Path, known: set[str]) -> set[str]:
    """Every modbot module `path` imports, at the top, inside functions or for type checking only."""
    out: set[str] = set()
    for node in ast.walk(ast.parse(path.read_text(encoding="utf-8"))):
        if isinstance(node, ast.Import):
            out |= {a.name for a in node.names if a.name in known}
        elif isinstance(node, ast.ImportFrom) and node.module and node.level == 0 and node.module in known:
            for alias in node.names:
                sub = f"{node.module}.{alias.name}"
                out.add(sub if sub in known else node.module)
    return out


def _import_graph() -> dict[str, set[str]]:
    paths = {_module_name(p): p for p in PACKAGE.rglob("*.py")}
    known = set(paths)
    return {name: _imported_modules(path, known) - {name} for name, path in paths.items()}


def _cycles(graph: dict[str, set[str]]) -> list[list[str]]:
    """The strongly connected components with more than one module (Tarjan, iteratively)."""
    index: dict[str, int] = {}
    low: dict[str, int] = {}
    stack: list[str] = []
    on_stack: set[str] = set()
    found: list[list[str]] = []
    for root in sorted(graph):
        if root in index:
            continue
        work = [(root, iter(sorted(graph[root])))]
        index[root] = low[root] = len(index)
        stack.append(root)
        on_stack.add(root)
        while work:
            node, edges = work[-1]
            for nxt in edges:
                if nxt not in index:
                    index[nxt] = low[nxt] = len(index)
                    stack.append(nxt)
                    on_stack.add(nxt)
                    work.append((nxt, iter(sorted(graph.get(nxt, ())))))
                    break
                if nxt in on_stack:
                    low[node] = min(low[node], index[nxt])
            else:
                work.pop()
                if work:
                    low[work[-1][0]] = min(low[work[-1][0]], low[node])
                if low[node] == index[node]:
                    component = []
                    while True:
                        member = stack.pop()
                        on_stack.discard(member)
                        component.append(member)
                        if member == node:
                            break
                    if len(component) > 1:
                        found.append(sorted(component))
    return found


def test_the_hardware_table_names_every_part() -> None:
    table = _hardware_parts()
    parts = {p.name for p in HARDWARE.iterdir() if p.is_dir() and (p / "__init__.py").exists()} | {"*.py"}
    assert parts == set(table), f"docs/architecture.md's hardware table: {sorted(parts ^ set(table))}"
    assert table["*.py"] == set(), "the interface imports no part below it"


def test_every_hardware_import_is_allowed_by_its_part() -> None:
    table = _hardware_parts()
    wrong = []
    graph = _import_graph()
    for name, imported in graph.items():
        if not name.startswith("modbot.hardware"):
            continue
        part = _part_of(name)
        extra = {_part_of(m) for m in imported if m.startswith("modbot.hardware")} - table[part] - {part}
        if extra:
            wrong.append(f"{name} ({part}) imports {sorted(extra)}")
    assert not wrong, "; ".join(wrong)


def test_no_import_cycle_anywhere_in_modbot() -> None:
    cycles = _cycles(_import_graph())
    assert not cycles, "import cycles: " + "; ".join(" <-> ".join(c) for c in cycles)


def test_the_cycle_check_finds_a_cycle() -> None:
    """The check itself can fail: a made-up graph with a cycle of three is reported, a tree is not."""
    assert _cycles({"a": {"b"}, "b": {"c"}, "c": {"a"}, "d": {"a"}}) == [["a", "b", "c"]]
    assert _cycles({"a": {"b", "c"}, "b": {"c"}, "c": set()}) == []
