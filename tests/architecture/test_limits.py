"""Limits that hold: no module over 500 lines and no function over 100 lines in modbot/, and
no function of the hardware package with more than 10 parameters (an options record instead).

The allow-lists below are explicit and each entry says why it may stay; an entry that is no
longer needed fails the test too, so the lists only shrink.
"""

from __future__ import annotations

import ast
from pathlib import Path

import modbot

PACKAGE = Path(modbot.__file__).parent
MAX_MODULE_LINES = 500
MAX_FUNCTION_LINES = 100
MAX_HARDWARE_PARAMETERS = 10

#: module (relative to modbot/) -> why it may be longer for now
LONG_MODULES: dict[str, str] = {}
#: "module:function" -> why it may be longer for now
LONG_FUNCTIONS: dict[str, str] = {}
#: "module:function" of hardware/ -> why it may take more parameters
MANY_PARAMETERS: dict[str, str] = {}


def _functions(path: Path) -> list[ast.FunctionDef | ast.AsyncFunctionDef]:
    tree = ast.parse(path.read_text(encoding="utf-8"))
    return [n for n in ast.walk(tree) if isinstance(n, ast.FunctionDef | ast.AsyncFunctionDef)]


def _parameters(node: ast.FunctionDef | ast.AsyncFunctionDef) -> int:
    """Parameters a caller can pass (self and cls left out)."""
    a = node.args
    names = [p.arg for p in (*a.posonlyargs, *a.args, *a.kwonlyargs)]
    if names and names[0] in ("self", "cls"):
        names = names[1:]
    return len(names) + (a.vararg is not None) + (a.kwarg is not None)


def _modules() -> list[tuple[str, Path]]:
    return sorted((p.relative_to(PACKAGE).as_posix(), p) for p in PACKAGE.rglob("*.py"))


def test_no_module_is_longer_than_500_lines() -> None:
    long = {
        rel: n for rel, p in _modules() if (n := len(p.read_text(encoding="utf-8").splitlines())) > MAX_MODULE_LINES
    }
    assert set(long) - set(LONG_MODULES) == set(), f"split these modules: {long}"
    assert set(LONG_MODULES) - set(long) == set(), (
        f"no longer long, drop from the allow-list: {set(LONG_MODULES) - set(long)}"
    )


def test_no_function_is_longer_than_100_lines() -> None:
    long = {
        f"{rel}:{f.name}": (f.end_lineno or f.lineno) - f.lineno + 1
        for rel, p in _modules()
        for f in _functions(p)
        if (f.end_lineno or f.lineno) - f.lineno + 1 > MAX_FUNCTION_LINES
    }
    assert set(long) - set(LONG_FUNCTIONS) == set(), f"split these functions: {long}"
    assert set(LONG_FUNCTIONS) - set(long) == set(), "no longer long, drop from the allow-list"


def test_no_hardware_function_takes_more_than_10_parameters() -> None:
    many = {
        f"{rel}:{f.name}": _parameters(f)
        for rel, p in _modules()
        if rel.startswith("hardware/")
        for f in _functions(p)
        if _parameters(f) > MAX_HARDWARE_PARAMETERS
    }
    assert set(many) - set(MANY_PARAMETERS) == set(), f"give these an options record: {many}"
    assert set(MANY_PARAMETERS) - set(many) == set(), "no longer needed, drop from the allow-list"


def test_the_measures_can_fail() -> None:
    """The measures see what they should: a method's self is not a parameter, *args is."""
    tree = ast.parse("class A:\n    def f(self, a, b=1, *c, d, **e):\n        pass\n")
    (f,) = [n for n in ast.walk(tree) if isinstance(n, ast.FunctionDef)]
    assert _parameters(f) == 5 and (f.end_lineno or 0) - f.lineno + 1 == 2
