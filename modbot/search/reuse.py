"""Results are reused, never re-simulated: a robot identical to one already evaluated takes
its result.

Identity is decided on a canonical form, not on objects: the genome's dictionary as JSON
with sorted keys (floats written as Python's shortest round-trip repr, so every bit of a
controller parameter counts) together with the evaluation settings (durations, every
physics setting, the simulated servo when a calibrated profile replaces the shipped
one, the world's content when the run has one, the content of each of the K worlds drawn
from its world distribution and their statistic, the thermal protection). A run that draws
its K worlds afresh every generation keys its robots by its own draw (the distribution, its
seed and K) and says it redraws: a child identical to a robot simulated in an earlier
generation takes that result, as in every run, and is not simulated again. The simulation is deterministic, so
an identical robot would get the identical result; simulating it again would only spend
budget. The cache of one run is rebuilt from its store's ``results`` table on resume, so
a resumed run reuses exactly what an uninterrupted one would.
"""

from __future__ import annotations

import dataclasses
import hashlib
import json
from collections.abc import Iterable, Sequence
from dataclasses import dataclass

from modbot.genome.io import genome_to_dict
from modbot.genome.tree import Genome
from modbot.simulation.evaluate import EvalSettings, EvaluationResult
from modbot.storage import ResultRow

#: Bytes of the BLAKE2b digest used as key (128 bits: no collision among billions of robots).
KEY_BYTES = 16


def canonical_settings(settings: EvalSettings, *, redraw: bool = False) -> str:
    """The evaluation settings as canonical JSON (the physics resolved to its values; the
    servo's parameters when a calibrated profile replaces the shipped one, nothing for the
    shipped servo, so the keys of runs stored before servo profiles stay what they were);
    `redraw`: the run draws its worlds afresh every generation (said in the key)."""
    plain = dataclasses.replace(settings, physics=settings.resolved_physics(), world=None, worlds=())
    full = dataclasses.asdict(plain)
    if settings.world is not None:  # what it changes, not the file it was read from
        full["world"] = settings.world.content()
    if settings.protection is not None:  # its numbers (a stored run's keys as they were before the voltage)
        full["protection"] = settings.protection.canonical()
    if settings.worlds:  # every drawn world's content, and how their distances combine
        full["worlds"] = [w.content() for w in settings.worlds]
    else:
        del full["worlds"], full["statistic"]
    if full["control"] is not None:  # the register limits only when set: stored keys stay
        full["control"] = {k: v for k, v in full["control"].items() if v is not None or k == "rate_hz"}
    for key in ("servo", "control", "perturbation", "world", "protection", "start"):  # absent when default: keys stay
        if full[key] is None:
            del full[key]
    if not full["contacts"]:  # no duty factors measured: the plain evaluation's key
        del full["contacts"]
    if redraw:
        full["redraw"] = True
    return json.dumps(full, sort_keys=True, separators=(",", ":"))


def canonical_genome(genome: Genome) -> str:
    """The genome as canonical JSON: sorted keys, floats as repr (json's float format)."""
    return json.dumps(genome_to_dict(genome), sort_keys=True, separators=(",", ":"), allow_nan=False)


def result_key(genome: Genome, settings_text: str) -> bytes:
    """The key of a robot under settings already made canonical by `canonical_settings`."""
    h = hashlib.blake2b(digest_size=KEY_BYTES)
    h.update(settings_text.encode())
    h.update(b"\0")
    h.update(canonical_genome(genome).encode())
    return h.digest()


@dataclass(frozen=True)
class BatchPlan:
    """How a batch is evaluated: ``keys[i]`` is child i's key; ``simulate`` lists the indices
    of the children to simulate (the first occurrence of each key not seen before), in
    batch order; every other child is reused."""

    keys: list[bytes]
    simulate: list[int]

    @property
    def reused(self) -> int:
        """Children that take an existing result (from earlier or from a twin in the batch)."""
        return len(self.keys) - len(self.simulate)


class ResultCache:
    """The results of every distinct robot a run simulated, by key."""

    def __init__(self, settings: EvalSettings, enabled: bool = True, *, redraw: bool = False) -> None:
        self._settings_text = canonical_settings(settings, redraw=redraw)
        self._results: dict[bytes, EvaluationResult] = {}
        #: False only to measure the cost of simulating every child (benchmarks/search_throughput.py).
        self.enabled = enabled

    def __len__(self) -> int:
        return len(self._results)

    def key(self, genome: Genome) -> bytes:
        """The key of a genome under this run's evaluation settings."""
        return result_key(genome, self._settings_text)

    def plan(self, genomes: Sequence[Genome]) -> BatchPlan:
        """Which children of a batch must be simulated (see `BatchPlan`)."""
        keys = [self.key(g) for g in genomes]
        if not self.enabled:
            return BatchPlan(keys, list(range(len(keys))))
        fresh: set[bytes] = set()
        simulate = []
        for i, k in enumerate(keys):
            if k not in self._results and k not in fresh:
                fresh.add(k)
                simulate.append(i)
        return BatchPlan(keys, simulate)

    def complete(self, plan: BatchPlan, simulated: Sequence[EvaluationResult], gen: int) -> list[ResultRow]:
        """Take the results of ``plan.simulate`` (in that order); the rows to store for them."""
        rows = []
        for i, r in zip(plan.simulate, simulated, strict=True):
            k = plan.keys[i]
            if k not in self._results:
                rows.append(ResultRow(k, gen, r.fitness, r.m, r.j, r.size, r.reason))
            self._results[k] = r
        return rows

    def results(self, plan: BatchPlan, simulated: Sequence[EvaluationResult]) -> list[EvaluationResult]:
        """Every child's result in batch order (after `complete`)."""
        if not self.enabled:
            return list(simulated)
        return [self._results[k] for k in plan.keys]

    def load(self, rows: Iterable[ResultRow]) -> None:
        """Rebuild the cache from a store's results table."""
        for r in rows:
            self._results[r.key] = EvaluationResult(r.fitness, r.m, r.j, r.size, r.reason)
