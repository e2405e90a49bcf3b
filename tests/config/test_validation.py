"""The validation layer every user-file loader uses: paths, checks, wordings, short messages."""

from __future__ import annotations

import math
from typing import Any

import pytest
from hypothesis import given
from hypothesis import strategies as st

from modbot.errors import ConfigError, GenomeError, ModbotError
from modbot.validation import (
    EXCERPT,
    MAX_SAFE_INT,
    Value,
    Wording,
    bounds_text,
    excerpt,
)


class _Error(ModbotError):
    """A loader's own error class, to show the layer raises what it is given."""


def value(raw: Any, **kw: Any) -> Value:
    return Value(raw, error=_Error, source="f.yaml", **kw)


def message(check: Any) -> str:
    with pytest.raises(_Error) as info:
        check()
    text = str(info.value)
    assert "\n" not in text
    return text


# ---- paths and sources -------------------------------------------------------------
def test_messages_name_file_and_path() -> None:
    top = value({"servos": [{"id": 1}, {"id": "two"}]}).mapping()
    second = top["servos"].items()[1].mapping()
    assert second["id"].path == "servos[1].id"
    assert message(lambda: second["id"].integer()) == "f.yaml: servos[1].id: expected an integer, got 'two'"


def test_top_level_has_a_name_and_no_source_means_no_prefix() -> None:
    assert message(lambda: value([1]).mapping()) == "f.yaml: top level: expected a mapping, got list"
    bare = Value(3, error=_Error, wording=Wording(top=""))
    assert message(bare.string) == "expected a string, got 3"


def test_bracketed_entries_and_the_error_class_is_the_callers() -> None:
    sockets = Value({"+x": {}}, error=GenomeError, path="robot.children").mapping()
    [(key, child)] = sockets.entries()
    assert key == "+x" and child.path == "robot.children[+x]"
    with pytest.raises(GenomeError, match=r"^robot\.children\[\+x\]: expected a string"):
        child.string()
    with pytest.raises(ConfigError):
        Value("x", error=ConfigError).integer()


# ---- mappings ----------------------------------------------------------------------
def test_unknown_keys_list_the_allowed_ones_and_missing_keys_are_named() -> None:
    data = {"port": "/dev/x", "colour": "red"}
    assert (
        message(lambda: value(data).mapping(allowed=("port", "model")))
        == "f.yaml: colour: unknown key (allowed: port, model)"
    )
    assert (
        message(lambda: value({"port": "p"}).mapping(required=("port", "model")))
        == "f.yaml: model: required key is missing"
    )
    section = value({"a": {"b": 1}}).mapping()["a"].mapping()
    assert message(lambda: section["c"]) == "f.yaml: a.c: required key is missing"


def test_first_unknown_key_in_file_order() -> None:
    text = message(lambda: value({"zz": 1, "aa": 2}).mapping(allowed=("x",)))
    assert "zz: unknown key" in text


def test_get_checks_defaults_like_given_values() -> None:
    section = value({}).mapping()
    assert section.get("rate", 50.0).number(lo=0, hi=100) == 50.0
    assert section.get("speed").is_null
    assert message(lambda: section.get("retries", 0).integer(lo=1)) == "f.yaml: retries: 0 is outside >= 1"


# ---- scalars -----------------------------------------------------------------------
@pytest.mark.parametrize("raw", [True, 1.0, 2.5, "3", None, [1]])
def test_integer_refuses_bools_floats_and_the_rest(raw: Any) -> None:
    assert "expected an integer" in message(lambda: value(raw).integer())


def test_integer_bounds_and_safe_range() -> None:
    assert value(253).integer(lo=0, hi=253) == 253
    assert message(lambda: value(254).integer(lo=0, hi=253)) == "f.yaml: top level: 254 is outside 0..253"
    assert value(MAX_SAFE_INT).integer() == MAX_SAFE_INT
    huge = message(lambda: value(MAX_SAFE_INT + 1).integer(lo=1))
    assert "is outside [-2**53, 2**53]" in huge
    assert message(lambda: value(4).integer(lo=0, hi=3, expected="an integer 0..3")).endswith(
        "expected an integer 0..3, got 4"
    )


@pytest.mark.parametrize("raw", [math.nan, math.inf, -math.inf, 10**400])
def test_number_must_be_finite(raw: Any) -> None:
    assert "expected a finite number" in message(lambda: value(raw).number())


def test_number_takes_ints_and_open_or_closed_bounds() -> None:
    assert value(0).number(lo=0.0) == 0.0 and isinstance(value(0).number(), float)
    assert message(lambda: value(0).number(lo=0.0, hi=1000.0, lo_open=True)).endswith("0 is outside (0, 1000]")
    assert value(1000).number(lo=0.0, hi=1000.0, lo_open=True) == 1000.0
    assert message(lambda: value(1.0).number(hi=1.0, hi_open=True)).endswith("1.0 is outside < 1")
    assert "expected a number, got True" in message(lambda: value(True).number())


def test_boolean_string_and_choice() -> None:
    assert value(False).boolean() is False
    assert message(lambda: value("yes").boolean()).endswith("expected true or false, got 'yes'")
    assert message(lambda: value(0).boolean()).endswith("expected true or false, got 0")
    assert value("p").string(nonempty=True) == "p"
    assert "expected a string" in message(lambda: value("").string(nonempty=True))
    assert value("servo").choice(("rect", "servo")) == "servo"
    assert message(lambda: value("wheel").choice(("rect", "servo"))).endswith(
        "expected one of rect, servo, got 'wheel'"
    )
    assert "expected one of" in message(lambda: value(["rect"]).choice(("rect",)))


# ---- lists -------------------------------------------------------------------------
def test_lists_with_lengths() -> None:
    items = value([1, 2]).items(min_len=2, max_len=2)
    assert [i.path for i in items] == ["[0]", "[1]"] and [i.integer() for i in items] == [1, 2]
    assert message(lambda: value([1]).items(min_len=2, max_len=2)).endswith("expected a list of exactly 2 items, got 1")
    assert message(lambda: value([]).items(min_len=1)).endswith("expected a list of at least 1 items, got 0")
    assert message(lambda: value({"a": 1}).items()).endswith("expected a list, got dict")
    assert message(lambda: value([2]).items(min_len=2, max_len=2, expected="[m, j]")).endswith(
        "expected [m, j], got [2]"
    )


# ---- wording -----------------------------------------------------------------------
def test_a_loader_can_keep_its_own_phrasing() -> None:
    quoted = Wording(
        wrong_type="'{path}' must be {expected}, got {got}",
        unknown_key="unknown key '{key_path}' (allowed: {allowed})",
        number="float",
    )
    section = value({"evaluation": {"lenght": 3, "warmup": "x"}}, wording=quoted).mapping()["evaluation"]
    assert (
        message(lambda: section.mapping(allowed=("warmup",)))
        == "f.yaml: unknown key 'evaluation.lenght' (allowed: warmup)"
    )
    assert message(lambda: section.mapping()["warmup"].number()) == "f.yaml: 'evaluation.warmup' must be float, got 'x'"
    params = value({"gain": 1}, path="controller").reworded(unknown_key="{at}unknown parameter {key}")
    assert message(lambda: params.mapping(allowed=("phase",))) == "f.yaml: controller: unknown parameter 'gain'"


def test_bounds_text() -> None:
    assert bounds_text(0, 253, integer=True) == "0..253"
    assert bounds_text(0.2, 2.0) == "[0.2, 2]"
    assert bounds_text(0.0, 1.0, lo_open=True) == "(0, 1]"
    assert bounds_text(1, None, integer=True) == ">= 1"
    assert bounds_text(None, 5.0, hi_open=True) == "< 5"


# ---- messages stay short -----------------------------------------------------------
def test_long_values_and_keys_are_cut() -> None:
    long = "x" * 5000
    for check in (
        lambda: value(long).integer(),
        lambda: value(long).choice(("a",)),
        lambda: value({long: 1}).mapping(allowed=("a",)),
        lambda: value(10**4000).number(),
        lambda: value(10**4000).integer(lo=0, hi=1),
    ):
        assert len(message(check)) < 200


@given(
    st.one_of(st.text(), st.integers(), st.floats(), st.lists(st.integers()), st.dictionaries(st.text(), st.integers()))
)
def test_excerpt_is_never_long(raw: Any) -> None:
    text = excerpt(raw)
    assert len(text) <= EXCERPT
    if len(repr(raw)) <= EXCERPT:
        assert text == repr(raw)


@given(
    st.integers(min_value=-MAX_SAFE_INT, max_value=MAX_SAFE_INT),
    st.integers(min_value=-(10**6), max_value=10**6),
    st.integers(min_value=0, max_value=10**6),
)
def test_integer_accepts_exactly_its_range(v: int, lo: int, width: int) -> None:
    hi = lo + width
    if lo <= v <= hi:
        assert value(v).integer(lo=lo, hi=hi) == v
    else:
        with pytest.raises(_Error):
            value(v).integer(lo=lo, hi=hi)
