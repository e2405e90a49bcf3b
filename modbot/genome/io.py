"""Genome files: a versioned, human-readable JSON format for one robot, strictly validated.

    {"format": "modbot-genome", "version": 1,
     "robot": {"type": "rect", "orientation": 0, "children": {
         "+x": {"type": "servo", "orientation": 1,
                "controller": {"amplitude": 0.8, "frequency": 1.2, "phase": 0.0, "offset": 0.0},
                "children": {}}}}}

The same dictionaries (`genome_to_dict`/`genome_from_dict`) are how run stores keep robots.
"""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any

import numpy as np

from modbot.control.wave import PARAM_NAMES, PARAM_RANGES
from modbot.errors import GenomeError
from modbot.genome.library import MAX_DEPTH, MAX_MODULES, MODULE_TYPES, RECT, SERVO, sockets_of
from modbot.genome.tree import Genome, ModuleNode
from modbot.userfiles import parse_json, read_user_file, write_output
from modbot.validation import Value, Wording, excerpt

FORMAT = "modbot-genome"
VERSION = 1


def _node_to_dict(node: ModuleNode) -> dict[str, Any]:
    d: dict[str, Any] = {"type": node.type, "orientation": node.orientation}
    if node.wave is not None:
        d["controller"] = {n: float(v) for n, v in zip(PARAM_NAMES, node.wave)}
    d["children"] = {s: _node_to_dict(c) for s, c in node.children.items()}
    return d


def genome_to_dict(genome: Genome) -> dict[str, Any]:
    """The file representation of a genome (with format and version)."""
    return {"format": FORMAT, "version": VERSION, "robot": _node_to_dict(genome.root)}


def genome_to_json(genome: Genome) -> str:
    """Compact JSON of a genome, as stored in run stores."""
    return json.dumps(genome_to_dict(genome), separators=(",", ":"))


#: Genome messages: ``robot.children[+x].controller.phase: 7.0 is outside [-6.28319, 6.28319]``;
#: the robot file, which holds a genome, words its own problems the same way.
WORDING = Wording(
    top="",
    unknown_key="{at}unknown key {key} (allowed: {allowed})",
    missing_key="{at}missing {key}",
    mapping="an object",
    number="a finite number",
)
_MODULE_KEYS = ("children", "controller", "orientation", "type")


def _node_from_dict(value: Value, depth: int, counter: list[int]) -> ModuleNode:
    d = value.mapping(allowed=_MODULE_KEYS, expected="a module object")
    kind = d.get("type").choice(MODULE_TYPES)
    if depth == 0 and kind != RECT:
        raise d["type"].fail(f"the root module must be a {RECT!r}, got {kind!r}")
    orientation = d.get("orientation", 0).integer(lo=0, hi=3, expected="an integer 0..3")
    if depth > MAX_DEPTH:
        raise value.fail(f"module deeper than the depth limit {MAX_DEPTH}")
    counter[0] += 1
    if counter[0] > MAX_MODULES:
        raise value.fail(f"robot has more than {MAX_MODULES} modules")
    wave = None
    if kind == SERVO:
        wave = _wave_from_dict(d.get("controller"))
    elif "controller" in d:
        raise d["controller"].fail(f"a {kind!r} module has no joint to control")
    sockets = d.get("children", {}).mapping(expected="an object of socket: module")
    valid = sockets_of(kind)
    children = {}
    for sock, child in sockets.entries():
        if sock not in valid:
            raise sockets.fail(f"{kind!r} has no socket {excerpt(sock)} (sockets: {', '.join(valid)})")
        children[sock] = _node_from_dict(child, depth + 1, counter)
    return ModuleNode(kind, orientation, children, wave)


def _wave_from_dict(value: Value) -> np.ndarray:
    if not isinstance(value.raw, dict):
        raise value.fail("a servo module needs a controller object with " + ", ".join(PARAM_NAMES))
    params = value.reworded(
        unknown_key="{at}unknown parameter {key} (parameters: {allowed})", missing_key="{at}missing parameter {key}"
    ).mapping(allowed=PARAM_NAMES)
    values = []
    for name in PARAM_NAMES:
        lo, hi = PARAM_RANGES[name]
        values.append(params[name].number(lo=lo, hi=hi))
    return np.array(values)


def genome_from_dict(d: Any) -> Genome:
    """Validate a genome dictionary (file format) and build the Genome; GenomeError if bad."""
    top = Value(d, error=GenomeError, wording=WORDING).mapping(expected="a JSON object at the top")
    if top.get("format").raw != FORMAT:
        raise GenomeError(f"not a modbot genome (format is {excerpt(top.get('format').raw)}, expected {FORMAT!r})")
    version = top.get("version").integer()
    if version > VERSION:
        raise GenomeError(
            f"genome format version {version} is newer than this modbot reads ({VERSION}); upgrade modbot"
        )
    if version < 1:
        raise top["version"].fail(f"unknown genome format version {version}")
    top.value.reworded(unknown_key="{at}unknown top-level key {key}").mapping(
        allowed=("format", "version", "robot", "meta")
    )
    return Genome(_node_from_dict(top["robot"], 0, [0]))


def genome_from_json(text: str) -> Genome:
    """A genome from JSON text (within the user-file limits); GenomeError if bad."""
    return genome_from_dict(parse_json(text, None, GenomeError))


def load_genome(path: str | Path) -> Genome:
    """Read and validate a genome file; every problem is a one-line GenomeError naming the file."""
    p = Path(path)
    text = read_user_file(p, "genome file", GenomeError)
    try:
        return genome_from_json(text)
    except GenomeError as exc:
        raise GenomeError(f"{p}: {exc}") from None


def save_genome(
    genome: Genome, path: str | Path, meta: dict[str, Any] | None = None, *, stdout_ok: bool = False
) -> None:
    """Write a genome file (pretty JSON); `meta` is free-form provenance (seed, fitness, run);
    ``-`` is standard output where `stdout_ok`."""
    d = genome_to_dict(genome)
    if meta:
        d["meta"] = meta
    write_output(path, json.dumps(d, indent=2) + "\n", "genome file", GenomeError, stdout_ok=stdout_ok)
