"""Genome files: save -> load round trip with exact floats, and a catalogue of malformed
files, each rejected with its own one-line GenomeError naming the problem — also through
the CLI (exit code != 0, one line on stderr, no traceback)."""

from __future__ import annotations

import copy
import json
from pathlib import Path
from typing import Any

import numpy as np
import pytest

from helpers import assert_one_line_error, run_cli, run_main
from modbot.errors import GenomeError
from modbot.genome.io import (
    genome_from_dict,
    genome_from_json,
    genome_to_dict,
    genome_to_json,
    load_genome,
    save_genome,
)
from modbot.genome.operators import mutate_controller, random_genome
from modbot.genome.tree import Genome, rect, servo

CTRL = {"amplitude": 0.8, "frequency": 1.2, "phase": 0.0, "offset": 0.0}


def good() -> dict[str, Any]:
    return {
        "format": "modbot-genome",
        "version": 1,
        "robot": {
            "type": "rect",
            "orientation": 0,
            "children": {
                "+x": {"type": "servo", "orientation": 1, "controller": dict(CTRL), "children": {}},
            },
        },
    }


def chain(depth: int) -> dict[str, Any]:
    node: dict[str, Any] = {"type": "rect"}
    for _ in range(depth):
        node = {"type": "rect", "children": {"+z": node}}
    return node


def edit(path: str, value: Any) -> dict[str, Any]:
    """good() with one field replaced; path is dotted, e.g. robot.children.+x.orientation."""
    d = good()
    *keys, last = path.split(".")
    target = d
    for k in keys:
        target = target[k]
    target[last] = value
    return d


def drop(path: str) -> dict[str, Any]:
    d = good()
    *keys, last = path.split(".")
    target = d
    for k in keys:
        target = target[k]
    del target[last]
    return d


SERVO = "robot.children.+x"

# name -> (file text, distinctive substring of the message)
CATALOGUE: dict[str, tuple[str, str]] = {
    "not-json": ('{"format": "modbot-genome", ', "not valid JSON"),
    "empty": ("", "not valid JSON"),
    "top-level-list": ("[1, 2]", "expected a JSON object at the top, got list"),
    "wrong-format": (json.dumps(edit("format", "robot-genome")), "not a modbot genome"),
    "no-format": (json.dumps(drop("format")), "not a modbot genome"),
    "newer-version": (json.dumps(edit("version", 2)), "version 2 is newer than this modbot reads"),
    "version-zero": (json.dumps(edit("version", 0)), "unknown genome format version 0"),
    "version-float": (json.dumps(edit("version", 1.0)), "version: expected an integer, got 1.0"),
    "version-string": (json.dumps(edit("version", "1")), "version: expected an integer, got '1'"),
    "missing-robot": (json.dumps(drop("robot")), "missing 'robot'"),
    "unknown-top-key": (json.dumps(edit("colour", "red")), "unknown top-level key 'colour'"),
    "unknown-module-key": (json.dumps(edit(f"{SERVO}.speed", 3)), "unknown key 'speed'"),
    "root-not-rect": (
        json.dumps(edit("robot", {"type": "servo", "controller": CTRL})),
        "root module must be a 'rect'",
    ),
    "bad-type": (json.dumps(edit(f"{SERVO}.type", "wheel")), "expected one of rect, servo, got 'wheel'"),
    "module-not-object": (json.dumps(edit(f"{SERVO}", [1])), "expected a module object, got list"),
    "orientation-4": (json.dumps(edit(f"{SERVO}.orientation", 4)), "orientation: expected an integer 0..3, got 4"),
    "orientation-neg": (json.dumps(edit(f"{SERVO}.orientation", -1)), "orientation: expected an integer 0..3, got -1"),
    "orientation-str": (
        json.dumps(edit(f"{SERVO}.orientation", "1")),
        "orientation: expected an integer 0..3, got '1'",
    ),
    "orientation-bool": (
        json.dumps(edit(f"{SERVO}.orientation", True)),
        "orientation: expected an integer 0..3, got True",
    ),
    "unknown-socket": (
        json.dumps(edit("robot.children.-z", {"type": "rect"})),
        "'rect' has no socket '-z'",
    ),
    "servo-socket-on-servo": (
        json.dumps(edit(f"{SERVO}.children", {"+y": {"type": "rect"}})),
        "'servo' has no socket '+y'",
    ),
    "children-not-object": (json.dumps(edit(f"{SERVO}.children", [])), "expected an object of socket: module"),
    "servo-without-controller": (json.dumps(drop(f"{SERVO}.controller")), "needs a controller"),
    "controller-out-of-range": (
        json.dumps(edit(f"{SERVO}.controller.frequency", 2.5)),
        "controller.frequency: 2.5 is outside [0.2, 2]",
    ),
    "amplitude-out-of-range": (
        json.dumps(edit(f"{SERVO}.controller.amplitude", -1.6)),
        "controller.amplitude: -1.6 is outside [-1.57, 1.57]",
    ),
    "nan": (json.dumps(edit(f"{SERVO}.controller.phase", float("nan"))), "phase: expected a finite number, got nan"),
    "infinity": (
        json.dumps(edit(f"{SERVO}.controller.offset", float("inf"))),
        "offset: expected a finite number, got inf",
    ),
    "parameter-string": (
        json.dumps(edit(f"{SERVO}.controller.offset", "0")),
        "offset: expected a finite number, got '0'",
    ),
    "missing-parameter": (json.dumps(drop(f"{SERVO}.controller.phase")), "missing parameter 'phase'"),
    "unknown-parameter": (json.dumps(edit(f"{SERVO}.controller.gain", 1)), "unknown parameter 'gain'"),
    "rect-with-controller": (
        json.dumps(edit("robot.controller", CTRL)),
        "a 'rect' module has no joint to control",
    ),
    "too-many-modules": (
        json.dumps(
            edit(
                "robot",
                {
                    "type": "rect",
                    "children": {
                        s: {"type": "rect", "children": {t: {"type": "rect"} for t in ("+x", "+y", "-x", "-y")}}
                        for s in ("+x", "+y", "-x", "-y", "+z")
                    },
                },
            )
        ),
        "robot has more than 20 modules",
    ),
    "too-deep": (json.dumps(edit("robot", chain(5))), "module deeper than the depth limit 4"),
}


# ---------------------------------------------------------------- round trip


def assert_same(a: Genome, b: Genome) -> None:
    fa = [(p, n.type, n.orientation, list(n.children)) for p, n, _ in a.walk()]
    fb = [(p, n.type, n.orientation, list(n.children)) for p, n, _ in b.walk()]
    assert fa == fb
    for (_, na, _), (_, nb, _) in zip(a.walk(), b.walk()):
        if na.wave is None:
            assert nb.wave is None
        else:
            assert nb.wave is not None and na.wave.tobytes() == nb.wave.tobytes()  # exact floats


@pytest.mark.parametrize("seed", range(25))
def test_round_trip_random_genomes(seed: int, tmp_path: Path) -> None:
    rng = np.random.default_rng(seed)
    g = mutate_controller(random_genome(rng), rng, 0.37)  # awkward, full-precision floats
    path = tmp_path / "g.json"
    save_genome(g, path, meta={"seed": seed})
    loaded = load_genome(path)
    assert_same(g, loaded)
    assert genome_to_dict(loaded) == genome_to_dict(g)
    assert_same(g, genome_from_json(genome_to_json(g)))
    # writing the loaded genome again gives the same file
    save_genome(loaded, tmp_path / "h.json", meta={"seed": seed})
    assert (tmp_path / "h.json").read_text() == path.read_text()


def test_round_trip_extreme_floats(tmp_path: Path) -> None:
    tiny = np.nextafter(0.0, 1.0)
    g = Genome(
        rect(**{"+x": servo((1.57, 0.2, -2 * np.pi, -1.57), 3, **{"-z": servo((tiny, 2.0, 2 * np.pi, 0.1 + 0.2))})})
    )
    save_genome(g, tmp_path / "g.json")
    assert_same(g, load_genome(tmp_path / "g.json"))


def test_file_is_human_readable_and_versioned(tmp_path: Path) -> None:
    save_genome(
        Genome(rect(**{"+x": servo((0.8, 1.2, 0.0, 0.0), orientation=1)})), tmp_path / "g.json", meta={"seed": 7}
    )
    text = (tmp_path / "g.json").read_text()
    assert "\n  " in text  # indented
    d = json.loads(text)
    assert d["format"] == "modbot-genome" and d["version"] == 1 and d["meta"] == {"seed": 7}
    expected = good()["robot"]
    assert d["robot"] == expected


def test_the_good_file_loads() -> None:
    g = genome_from_dict(good())
    assert g.size() == 2 and g.node_at("+x").orientation == 1
    np.testing.assert_array_equal(g.node_at("+x").wave, [0.8, 1.2, 0.0, 0.0])


def test_defaults_for_orientation_and_children() -> None:
    g = genome_from_dict({"format": "modbot-genome", "version": 1, "robot": {"type": "rect"}})
    assert g.size() == 1 and g.root.orientation == 0


def test_limits_are_inclusive() -> None:
    """Exactly 20 modules and exactly depth 4 load; the catalogue shows 21 / 5 do not."""
    twenty = {
        "type": "rect",
        "children": {
            s: {"type": "rect", "children": {t: {"type": "rect"} for t in ("+x", "+y", "-x")}}
            for s in ("+x", "+y", "-x", "-y")
        },
    }
    twenty["children"]["+z"] = {"type": "rect", "children": {"+x": {"type": "rect"}, "+y": {"type": "rect"}}}
    assert genome_from_dict(edit("robot", twenty)).size() == 20
    assert genome_from_dict(edit("robot", chain(4))).depth() == 4
    twenty["children"]["+z"]["children"]["-x"] = {"type": "rect"}
    with pytest.raises(GenomeError, match="more than 20 modules"):
        genome_from_dict(edit("robot", twenty))


# ---------------------------------------------------------------- malformed files


@pytest.mark.parametrize("name", sorted(CATALOGUE))
def test_malformed_file_is_rejected_with_its_own_message(name: str, tmp_path: Path) -> None:
    text, expected = CATALOGUE[name]
    path = tmp_path / f"{name}.json"
    path.write_text(text)
    with pytest.raises(GenomeError) as info:
        load_genome(path)
    msg = str(info.value)
    assert expected in msg
    assert "\n" not in msg
    assert msg.startswith(str(path))  # names the file


def test_every_catalogue_message_is_distinct(tmp_path: Path) -> None:
    messages = {}
    for name, (text, _) in CATALOGUE.items():
        path = tmp_path / "g.json"
        path.write_text(text)
        with pytest.raises(GenomeError) as info:
            load_genome(path)
        messages[name] = str(info.value)
    # "not-json" and "empty" share a cause but differ in position; all must differ
    assert len(set(messages.values())) == len(messages)


def test_error_names_where_in_the_tree() -> None:
    d = good()
    d["robot"]["children"]["+x"]["children"] = {"-z": {"type": "servo", "controller": dict(CTRL, phase=7.0)}}
    with pytest.raises(GenomeError, match=r"robot\.children\[\+x\]\.children\[-z\]\.controller\.phase"):
        genome_from_dict(d)


def test_missing_and_unreadable_files(tmp_path: Path) -> None:
    with pytest.raises(GenomeError, match="no such genome file"):
        load_genome(tmp_path / "nope.json")
    (tmp_path / "bin.json").write_bytes(b"\xff\xfe\x00\x81")
    with pytest.raises(GenomeError, match="cannot read genome file"):
        load_genome(tmp_path / "bin.json")
    with pytest.raises(GenomeError, match="is a folder, not a genome file"):
        load_genome(tmp_path)  # a directory


def test_loader_does_not_alter_the_dictionary() -> None:
    d = good()
    snap = copy.deepcopy(d)
    genome_from_dict(d)
    assert d == snap


@pytest.mark.parametrize("name", sorted(CATALOGUE))
def test_cli_reports_malformed_file_in_one_line(name: str, tmp_path: Path) -> None:
    """In process (fast) for the whole catalogue: exit 2, one stderr line, nothing on stdout."""
    text, expected = CATALOGUE[name]
    path = tmp_path / "bad.json"
    path.write_text(text)
    r = run_main("evaluate", path)
    assert r.returncode == 2
    assert r.stdout == ""
    assert r.stderr.count("\n") == 1
    assert_one_line_error(r, expected)


# A subprocess costs ~0.4 s (importing MuJoCo): a representative subset goes the whole way.
SUBPROCESS_CASES = [
    "not-json",
    "newer-version",
    "orientation-bool",
    "unknown-socket",
    "nan",
    "too-deep",
    "rect-with-controller",
]


@pytest.mark.parametrize("name", SUBPROCESS_CASES)
def test_cli_subprocess_no_traceback(name: str, tmp_path: Path) -> None:
    text, expected = CATALOGUE[name]
    path = tmp_path / "bad.json"
    path.write_text(text)
    proc = run_cli("evaluate", path)
    assert_one_line_error(proc, expected)
    assert proc.stdout == ""
