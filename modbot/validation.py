"""Checking parsed user files (YAML or JSON mappings) value by value, with the key path.

Every loader (run configs, hardware configs, robot files, genome files) walks its parsed
document with a :class:`Value`, which knows where it is (``servos[2].offset``), which file it
came from and which error class to raise. A failed check raises that error with one line,
``source: path: problem``, so every file modbot reads reports a bad value the same way::

    root = Value(data, source="bench.yaml", error=HardwareConfigError)
    top = root.mapping(allowed=("port", "servos"), required=("port", "servos"))
    port = top["port"].string(nonempty=True)
    for servo in top["servos"].items(min_len=1):
        sid = servo.mapping(allowed=("id",))["id"].integer(lo=0, hi=253)

How a problem is phrased is a :class:`Wording` (message templates); the default is the common
form, and a loader whose messages users already know passes its own. Messages never echo a
long value: at most :data:`EXCERPT` characters of its ``repr``.
"""

from __future__ import annotations

import math
from collections.abc import Iterable, Iterator, Sequence
from dataclasses import dataclass, replace
from typing import Any

from modbot.errors import ModbotError

#: Longest piece of a user's value a message shows (the repr is cut with "...").
EXCERPT = 60
#: Largest integer magnitude accepted: beyond it JSON readers and float conversions lose digits.
MAX_SAFE_INT = 2**53

_ABSENT: Any = object()


def _short_repr(value: Any, limit: int) -> str:
    """``repr(value)`` when that is at most `limit` characters, else its first characters.

    The work is bounded by `limit`, not by the value: containers are written item by item
    and left as soon as the text is long enough (so an alias-multiplied document costs no
    more than a short one), a string is cut before it is quoted, and a huge integer is
    never converted to its digits (Python refuses beyond 4300 of them).
    """
    out: list[str] = []
    size = 0
    on_path: set[int] = set()

    def put(text: str) -> bool:
        nonlocal size
        out.append(text)
        size += len(text)
        return size <= limit

    def walk(v: Any) -> bool:
        if isinstance(v, str):
            return put(repr(v[: limit + 1]))
        if isinstance(v, int) and not isinstance(v, bool) and v.bit_length() > 4 * limit:
            return put(f"<an integer of about {int(v.bit_length() * 0.30103)} digits>")
        if isinstance(v, (list, tuple, dict, set, frozenset)) and type(v) in (list, tuple, dict, set, frozenset):
            return container(v)
        return put(repr(v))

    def container(v: Any) -> bool:
        if not v:
            return put(repr(type(v)()))
        brackets: dict[type, str] = {list: "[]", tuple: "()", dict: "{}", set: "{}", frozenset: "{}"}
        opening, closing = brackets[type(v)][0], brackets[type(v)][1]
        if id(v) in on_path:
            return put(opening + "..." + closing)
        on_path.add(id(v))
        try:
            if type(v) is frozenset and not put("frozenset("):
                return False
            if not put(opening):
                return False
            items = v.items() if isinstance(v, dict) else v
            for n, item in enumerate(items):
                if n and not put(", "):
                    return False
                if isinstance(v, dict):
                    if not (walk(item[0]) and put(": ") and walk(item[1])):
                        return False
                elif not walk(item):
                    return False
            if type(v) is tuple and len(v) == 1 and not put(","):
                return False
            return put(closing + (")" if type(v) is frozenset else ""))
        finally:
            on_path.discard(id(v))

    walk(value)
    return "".join(out)


def excerpt(value: Any, limit: int = EXCERPT) -> str:
    """``repr(value)``, cut to at most `limit` characters so a message stays one short line.

    Bounded work whatever the value (a container is looked at only a few items deep and
    wide), so a huge or alias-multiplied value costs nothing to describe.
    """
    try:
        text = _short_repr(value, limit)
    except Exception:  # noqa: BLE001 - a value whose repr fails is still described
        text = f"<{type(value).__name__}>"
    return text if len(text) <= limit else text[: limit - 3] + "..."


def _key_text(key: Any) -> str:
    text = key if isinstance(key, str) and key.isprintable() else excerpt(key)  # a line break stays escaped
    return text if len(text) <= EXCERPT else text[: EXCERPT - 3] + "..."


def type_name(value: Any) -> str:
    """The YAML/JSON-minded name of a value's type (``null`` for None)."""
    return "null" if value is None else type(value).__name__


def _bound(x: float, integer: bool) -> str:
    return str(int(x)) if integer else f"{x:.6g}"


def bounds_text(
    lo: float | None, hi: float | None, *, lo_open: bool = False, hi_open: bool = False, integer: bool = False
) -> str:
    """A range as a message shows it: ``0..253``, ``(0, 1000]``, ``>= 1``, ``< 5``."""
    if lo is not None and hi is not None:
        if integer and not lo_open and not hi_open:
            return f"{_bound(lo, True)}..{_bound(hi, True)}"
        return f"{'(' if lo_open else '['}{_bound(lo, integer)}, {_bound(hi, integer)}{')' if hi_open else ']'}"
    if lo is not None:
        return f"{'>' if lo_open else '>='} {_bound(lo, integer)}"
    if hi is not None:
        return f"{'<' if hi_open else '<='} {_bound(hi, integer)}"
    return "any value"


@dataclass(frozen=True)
class Wording:
    """Templates of the problems a check reports, and the nouns naming expected kinds.

    Placeholders: ``{at}`` is ``"path: "`` (``"top: "`` at the top, or nothing when `top` is
    empty), ``{path}`` the path itself (or `top`), ``{key_at}``/``{key_path}`` the same for the
    key a mapping problem is about, ``{key}`` that key's excerpt, ``{allowed}`` the keys a
    mapping takes, ``{expected}`` a noun below (or the check's own), ``{got}`` what was found,
    ``{value}`` an out-of-range value, ``{bounds}`` its range, ``{options}`` a choice's options,
    ``{problem}`` a loader's own words.
    """

    top: str = "top level"
    wrong_type: str = "{at}expected {expected}, got {got}"
    out_of_range: str = "{at}{value} is outside {bounds}"
    not_one_of: str = "{at}expected one of {options}, got {got}"
    unknown_key: str = "{key_at}unknown key (allowed: {allowed})"
    missing_key: str = "{key_at}required key is missing"
    problem: str = "{at}{problem}"
    boolean: str = "true or false"
    integer: str = "an integer"
    number: str = "a number"
    finite: str = "a finite number"
    string: str = "a string"
    mapping: str = "a mapping"
    sequence: str = "a list"


COMMON = Wording()


class Value:
    """One value of a parsed document, with its path, its file and the error to raise."""

    def __init__(
        self,
        raw: Any,
        *,
        error: type[ModbotError],
        source: str | None = None,
        wording: Wording = COMMON,
        path: str = "",
    ) -> None:
        self.raw = raw
        self.error = error
        self.source = source
        self.wording = wording
        self.path = path

    def __repr__(self) -> str:
        return f"Value({excerpt(self.raw)}, path={self.path!r})"

    # ---- where ----------------------------------------------------------------------
    def child(self, raw: Any, key: Any, *, bracket: bool = False) -> Value:
        """The value `raw` found under `key` (``path.key``; ``path[key]`` for list items or `bracket`)."""
        name = _key_text(key)
        if isinstance(key, int) or bracket:
            path = f"{self.path}[{name}]"
        else:
            path = f"{self.path}.{name}" if self.path else name
        return Value(raw, error=self.error, source=self.source, wording=self.wording, path=path)

    def reworded(self, **changes: str) -> Value:
        """This value under other templates (for a part of a file with its own phrasing)."""
        return Value(
            self.raw, error=self.error, source=self.source, wording=replace(self.wording, **changes), path=self.path
        )

    @property
    def is_null(self) -> bool:
        """True when the value is absent or YAML ``null`` / JSON ``null``."""
        return self.raw is None

    # ---- failing --------------------------------------------------------------------
    def _places(self) -> dict[str, str]:
        shown = self.path or self.wording.top
        return {"path": shown, "at": f"{shown}: " if shown else ""}

    def _error(self, template: str, **fields: str) -> ModbotError:
        text = template.format(**self._places(), **fields)
        return self.error(f"{self.source}: {text}" if self.source else text)

    def fail(self, problem: str) -> ModbotError:
        """The error for a problem at this value, in the loader's own words (to be raised)."""
        return self._error(self.wording.problem, problem=problem)

    def _wrong_type(self, expected: str, got: str) -> ModbotError:
        return self._error(self.wording.wrong_type, expected=expected, got=got)

    def _out_of_range(self, bounds: str) -> ModbotError:
        return self._error(self.wording.out_of_range, value=excerpt(self.raw), bounds=bounds)

    # ---- scalars --------------------------------------------------------------------
    def boolean(self) -> bool:
        """A YAML/JSON boolean (``true``/``false``; not 0, 1 or "yes")."""
        if not isinstance(self.raw, bool):
            raise self._wrong_type(self.wording.boolean, excerpt(self.raw))
        return self.raw

    def integer(self, *, lo: int | None = None, hi: int | None = None, expected: str | None = None) -> int:
        """An integer in [lo, hi] (bounds included); booleans and floats such as 1.0 are refused.

        Magnitudes beyond :data:`MAX_SAFE_INT` are refused too. With `expected`, every
        failure reads ``expected <expected>, got <value>``.
        """
        v = self.raw
        if isinstance(v, bool) or not isinstance(v, int):
            raise self._wrong_type(expected or self.wording.integer, excerpt(v))
        if (lo is not None and v < lo) or (hi is not None and v > hi):
            if expected:
                raise self._wrong_type(expected, excerpt(v))
            raise self._out_of_range(bounds_text(lo, hi, integer=True))
        if abs(v) > MAX_SAFE_INT:
            if expected:
                raise self._wrong_type(expected, excerpt(v))
            raise self._out_of_range("[-2**53, 2**53]")
        return v

    def number(
        self,
        *,
        lo: float | None = None,
        hi: float | None = None,
        lo_open: bool = False,
        hi_open: bool = False,
        expected: str | None = None,
    ) -> float:
        """A finite number (an integer is taken as a float) in the range; NaN and infinities are refused."""
        v = self.raw
        if isinstance(v, bool) or not isinstance(v, (int, float)):
            raise self._wrong_type(expected or self.wording.number, excerpt(v))
        try:
            f = float(v)
        except OverflowError:  # an integer too large for a float
            f = math.inf
        if not math.isfinite(f):
            raise self._wrong_type(expected or self.wording.finite, excerpt(v))
        below = lo is not None and (f <= lo if lo_open else f < lo)
        above = hi is not None and (f >= hi if hi_open else f > hi)
        if below or above:
            if expected:
                raise self._wrong_type(expected, excerpt(v))
            raise self._out_of_range(bounds_text(lo, hi, lo_open=lo_open, hi_open=hi_open))
        return f

    def string(self, *, nonempty: bool = False, expected: str | None = None) -> str:
        """A string (non-empty if asked)."""
        v = self.raw
        if not isinstance(v, str) or (nonempty and not v):
            raise self._wrong_type(expected or self.wording.string, excerpt(v))
        return v

    def choice(self, options: Sequence[str]) -> str:
        """One of `options` (exactly as spelled)."""
        if not isinstance(self.raw, str) or self.raw not in options:
            raise self._error(self.wording.not_one_of, options=", ".join(options), got=excerpt(self.raw))
        return self.raw

    # ---- containers -----------------------------------------------------------------
    def items(self, *, min_len: int = 0, max_len: int | None = None, expected: str | None = None) -> list[Value]:
        """The items of a list, each a Value at ``path[n]``; its length within [min_len, max_len]."""
        v = self.raw
        if not isinstance(v, list):
            raise self._wrong_type(expected or self.wording.sequence, type_name(v))
        if len(v) < min_len or (max_len is not None and len(v) > max_len):
            if expected:
                raise self._wrong_type(expected, excerpt(v))
            if max_len == min_len:
                size = f"exactly {min_len}"
            elif max_len is None:
                size = f"at least {min_len}"
            else:
                size = f"{min_len} to {max_len}"
            raise self._wrong_type(f"{self.wording.sequence} of {size} items", f"{len(v)}")
        return [self.child(item, n) for n, item in enumerate(v)]

    def mapping(
        self, *, allowed: Iterable[str] | None = None, required: Iterable[str] = (), expected: str | None = None
    ) -> Section:
        """The value as a mapping; keys outside `allowed` and absent `required` keys are errors.

        Unknown keys are reported first (the first in the file's order, with the allowed
        list), then required keys in the order given. A key read later with ``section[key]``
        is required too, so a loader may also check presence where it reads.
        """
        if not isinstance(self.raw, dict):
            raise self._wrong_type(expected or self.wording.mapping, type_name(self.raw))
        section = Section(self)
        if allowed is not None:
            section.only(allowed)
        section.require(*required)
        return section


class Section:
    """A mapping of a parsed document whose entries come out as Values at their paths."""

    def __init__(self, value: Value) -> None:
        self.value = value
        self._data: dict[Any, Any] = value.raw

    def _key_error(self, template: str, key: Any, allowed: str = "") -> ModbotError:
        v = self.value
        key_path = v.child(None, _key_text(key)).path
        text = template.format(
            key_at=f"{key_path}: ", key_path=key_path, key=excerpt(key), allowed=allowed, **v._places()
        )
        return v.error(f"{v.source}: {text}" if v.source else text)

    def only(self, allowed: Iterable[str]) -> None:
        """Refuse any key not in `allowed` (the message lists them in the order given)."""
        names = tuple(allowed)
        for key in self._data:
            if key not in names:
                raise self._key_error(self.value.wording.unknown_key, key, ", ".join(names))

    def require(self, *keys: str) -> None:
        """Refuse the mapping when one of `keys` is absent (the first missing one is named)."""
        for key in keys:
            if key not in self._data:
                raise self._key_error(self.value.wording.missing_key, key)

    def __getitem__(self, key: str) -> Value:
        """The value under a required `key`."""
        self.require(key)
        return self.value.child(self._data[key], key)

    def get(self, key: str, default: Any = None) -> Value:
        """The value under `key`, or `default` as a Value at that path (checked like a given one)."""
        return self.value.child(self._data.get(key, default), key)

    def __contains__(self, key: object) -> bool:
        return key in self._data

    def __iter__(self) -> Iterator[Any]:
        return iter(self._data)

    def __len__(self) -> int:
        return len(self._data)

    def entries(self) -> list[tuple[Any, Value]]:
        """(key, Value at ``path[key]``) for every entry, for mappings keyed by names users pick."""
        return [(k, self.value.child(v, k, bracket=True)) for k, v in self._data.items()]

    def fail(self, problem: str) -> ModbotError:
        """The error for a problem with the mapping as a whole."""
        return self.value.fail(problem)
