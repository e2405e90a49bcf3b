"""World distributions: a world file whose values may be ranges or distributions, and seeded draws.

Any number of a world file (docs/twin.md) may be given as one of

    {range: [lo, hi]}            uniform in [lo, hi]
    {normal: [mean, sd]}         normal, truncated at mean +- 2 sd
    {lognormal: [median, s]}     log-normal (a factor: median x e^(s z)), truncated at z = +-2

e.g. `floor: {friction_scale: {range: [0.6, 1.4]}}` or `servo: {actuator: {delay: {normal:
[0.02, 0.005]}}}`; every other value is fixed. A draw replaces each distribution by one value
and reads the result as a world file (every drawn world is checked as one: the distribution is
refused unless its lowest and highest values all make valid worlds). Its centre (each range's
middle, each normal's mean, each log-normal's median) is its nominal world; a plain world file
is a distribution without spread. Draws are seeded: `draw(seed, k)` is the same k worlds
wherever and whenever it runs (numpy's PCG64 from the seed and a stream of its own, the keys
drawn in their sorted order). `draw(seed, k, latin=True)` draws the k worlds as a Latin hypercube
(McKay, Beckman and Conover 1979): each value's distribution cut into k slices of equal
probability, one draw in each, the slices shuffled apart for every value, so that k worlds span
each range from its low end to its high end where k independent draws may all fall on one side
of it (two worlds both slippery, both weak): with few worlds, a statistic of their distances
then varies less from one seed's draw to another's.
"""

from __future__ import annotations

import copy
import math
from collections.abc import Callable, Iterator
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from modbot.simulation.world import World, WorldError, parse_world
from modbot.userfiles import parse_json, parse_yaml, read_user_file

#: The distribution kinds a value may take (module docstring).
KINDS = ("range", "normal", "lognormal")
#: Truncation of normal and log-normal draws (standard deviations either side).
TRUNCATE_SD = 2.0
#: The stream of the seed the draws use (apart from a run's own RNG, so they change nothing else).
_STREAM = 0x5D15
#: ... and the stream of a generation's draw (another set of worlds than the run's own draw).
_GENERATIONS = 0x6E4
#: ... and the stream of a run's recheck (search/recheck.py: worlds its search never drew).
_RECHECK = 0x7EC


@dataclass(frozen=True)
class Spread:
    """One value's distribution: kind and its two numbers (module docstring)."""

    kind: str
    a: float
    b: float

    @property
    def low(self) -> float:
        if self.kind == "range":
            return self.a
        if self.kind == "normal":
            return self.a - TRUNCATE_SD * self.b
        return self.a * math.exp(-TRUNCATE_SD * self.b)

    @property
    def high(self) -> float:
        if self.kind == "range":
            return self.b
        if self.kind == "normal":
            return self.a + TRUNCATE_SD * self.b
        return self.a * math.exp(TRUNCATE_SD * self.b)

    @property
    def centre(self) -> float:
        return (self.a + self.b) / 2.0 if self.kind == "range" else self.a

    def quantile(self, u: float) -> float:
        """The value below which a share `u` (0..1) of this distribution's draws lie."""
        if self.kind == "range":
            return self.a + (self.b - self.a) * u
        from scipy.special import ndtr, ndtri

        lo, hi = ndtr(-TRUNCATE_SD), ndtr(TRUNCATE_SD)
        z = float(ndtri(lo + (hi - lo) * u))
        return float(self.a + self.b * z) if self.kind == "normal" else float(self.a * math.exp(self.b * z))

    def sample(self, rng: np.random.Generator) -> float:
        if self.kind == "range":
            return float(rng.uniform(self.a, self.b))
        return self.quantile(float(rng.random()))  # the draws of releases before, to the bit (one uniform each)

    def to_value(self) -> dict[str, list[float]]:
        return {self.kind: [self.a, self.b]}

    def words(self) -> str:
        if self.kind == "range":
            return f"{self.a:g}..{self.b:g}"
        return f"{self.a:g} {'+-' if self.kind == 'normal' else 'x/ e^'}{self.b:g} ({self.low:.3g}..{self.high:.3g})"


Path_ = tuple[Any, ...]


def _spread(value: Any, where: str) -> Spread | None:
    """The Spread a mapping like {range: [lo, hi]} names, None for anything else."""
    if not (isinstance(value, dict) and len(value) == 1 and next(iter(value)) in KINDS):
        return None
    kind, pair = next(iter(value.items()))
    numbers = pair if isinstance(pair, list) and len(pair) == 2 else None
    if numbers is None or not all(isinstance(v, int | float) and not isinstance(v, bool) for v in numbers):
        raise WorldError(f"{where}: {kind} takes two numbers, [{_PARAMS[kind]}], got {str(pair)[:60]}")
    a, b = (float(v) for v in numbers)
    if not (math.isfinite(a) and math.isfinite(b)):
        raise WorldError(f"{where}: {kind} [{a}, {b}] must be finite")
    if kind == "range" and not a < b:
        raise WorldError(f"{where}: range [{a:g}, {b:g}] must go from low to high (for a fixed value give the number)")
    if kind != "range" and not b > 0:
        raise WorldError(f"{where}: {kind} [{a:g}, {b:g}] needs a spread > 0 (for a fixed value give the number)")
    if kind == "lognormal" and not a > 0:
        raise WorldError(f"{where}: lognormal [{a:g}, {b:g}] needs a median > 0")
    return Spread(kind, a, b)


_PARAMS = {"range": "low, high", "normal": "mean, sd", "lognormal": "median, s"}


def _leaves(data: Any, path: Path_, source: str) -> Iterator[tuple[Path_, Spread]]:
    """Every distribution in a parsed world document, with its path (keys and list indices)."""
    where = f"{source}: {'.'.join(str(p) for p in path)}" if path else source
    spread = _spread(data, where)
    if spread is not None:
        yield path, spread
    elif isinstance(data, dict):
        for key, value in data.items():
            yield from _leaves(value, (*path, key), source)
    elif isinstance(data, list):
        for i, value in enumerate(data):
            yield from _leaves(value, (*path, i), source)


def _put(doc: Any, path: Path_, value: float) -> None:
    for key in path[:-1]:
        doc = doc[key]
    doc[path[-1]] = value


@dataclass(frozen=True)
class WorldDistribution:
    """A world file with distributions among its values (module docstring)."""

    document: dict[str, Any]
    spreads: tuple[tuple[Path_, Spread], ...]
    source: str = ""

    def _world(self, values: list[float], label: str) -> World:
        doc = copy.deepcopy(self.document)
        for (path, _), v in zip(self.spreads, values, strict=True):
            _put(doc, path, v)
        return parse_world(doc, label)

    def centre(self) -> World:
        """The nominal world: every range's middle, normal's mean, log-normal's median."""
        return self._world([s.centre for _, s in self.spreads], self.source)

    def sample(self, rng: np.random.Generator, label: str = "") -> World:
        """One world drawn from the distribution (its keys in sorted order)."""
        return self._world([s.sample(rng) for _, s in self.spreads], label or f"{self.source} (drawn)")

    def _draws(self, rng: np.random.Generator, k: int, latin: bool, label: Callable[[int], str]) -> tuple[World, ...]:
        """k worlds from `rng`: independent, or a Latin hypercube (module docstring); `label`
        names the i-th (from 1)."""
        if not latin:
            return tuple(self.sample(rng, label(i + 1)) for i in range(k))
        shares = [(rng.permutation(k) + rng.uniform(size=k)) / k for _ in self.spreads]
        rows = [[s.quantile(float(u[i])) for (_, s), u in zip(self.spreads, shares, strict=True)] for i in range(k)]
        return tuple(self._world(values, label(i + 1)) for i, values in enumerate(rows))

    def draw(self, seed: int, k: int, *, latin: bool = False) -> tuple[World, ...]:
        """The k worlds of this seed: the same wherever and whenever it runs."""
        rng = np.random.default_rng([int(seed), _STREAM])
        return self._draws(rng, k, latin, lambda i: f"{self.source} (draw {i} of seed {seed})")

    def draw_generation(self, seed: int, generation: int, k: int, *, latin: bool = False) -> tuple[World, ...]:
        """The k worlds of one generation of a run of this seed (a run that draws afresh every
        generation): the same wherever and whenever it runs, another set every generation."""
        rng = np.random.default_rng([int(seed), _STREAM, _GENERATIONS, int(generation)])
        return self._draws(rng, k, latin, lambda i: f"{self.source} (draw {i} of seed {seed}, generation {generation})")

    def draw_recheck(self, seed: int, k: int, *, latin: bool = False) -> tuple[World, ...]:
        """The k worlds a run of this seed rechecks its best in (search/recheck.py): the same
        wherever and whenever it runs, drawn apart from every world its search draws."""
        rng = np.random.default_rng([int(seed), _STREAM, _RECHECK])
        return self._draws(rng, k, latin, lambda i: f"{self.source} (recheck {i} of seed {seed})")

    def content(self) -> dict[str, Any]:
        """What the distribution is, without `format` and `source` (the resume check and the
        result-reuse key compare it; a stored run keeps it)."""
        return {k: v for k, v in self.document.items() if k not in ("format", "source")}

    def to_dict(self) -> dict[str, Any]:
        """The distribution as a file holds it (`parse_world_distribution` reads it back)."""
        return {"format": "modbot-twin-world", **({"source": self.source} if self.source else {}), **self.content()}

    def varied(self) -> list[str]:
        """The dotted names of the values that vary."""
        return [".".join(str(p) for p in path) for path, _ in self.spreads]

    def describe(self) -> str:
        """One line: the values that vary and how."""
        if not self.spreads:
            return "no spread (one world)"
        return ", ".join(f"{k} {s.words()}" for k, (_, s) in zip(self.varied(), self.spreads))

    def label(self) -> str:
        return f"worlds {self.source or 'inline distribution'}"


def parse_world_distribution(data: Any, source: str) -> WorldDistribution:
    """Validate a parsed world document with distributions (None or empty: the shipped world)."""
    if data is None:
        data = {}
    if not isinstance(data, dict):
        parse_world(data, source)  # the one error of a world file that is not a mapping
    doc = copy.deepcopy(data)
    if "source" in doc and isinstance(doc["source"], str):  # a stored distribution names its file
        source = doc["source"]
    spreads = tuple(sorted(_leaves(doc, (), source), key=lambda item: [str(p) for p in item[0]]))
    dist = WorldDistribution(doc, spreads, source)
    for label, pick in (("lowest", "low"), ("highest", "high")):
        values = [getattr(s, pick) for _, s in spreads]
        try:
            dist._world(values, source)
        except WorldError as exc:
            raise WorldError(f"{exc} (with every distribution at its {label} value)") from None
    dist.centre()
    return dist


def load_world_distribution(path: str | Path) -> WorldDistribution:
    """Read and validate a world distribution file (.yaml/.yml or .json), or a shipped one by
    its bare name (`bench-spread`: sim_models/worlds/bench-spread.yaml, from a wheel too)."""
    from modbot.simulation.shipped import world_source

    with world_source(path, "world distribution", WorldError) as (p, named):
        text = read_user_file(p, "world distribution", WorldError)
        where = named(p)
        data = (
            parse_json(text, where, WorldError) if p.suffix.lower() == ".json" else parse_yaml(text, where, WorldError)
        )
        return parse_world_distribution(data, where)
