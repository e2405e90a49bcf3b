"""What a run's recheck found: its best elites simulated again in worlds the search never saw.

A robust search ranks its robots by their fitness in its own K worlds, and the map keeps the
best it found. The best of many noisy scores is the one most flattered by them (the winner's
curse): the K worlds happened to suit it. The recheck (search/recheck.py) simulates the map's
best once more, in M worlds drawn apart from the search's, and scores them by the same
statistic: an estimate that their selection did not touch. It is the number a builder can
hold the bench to, and the order to build in. The run store keeps it beside the map; the map
itself is unchanged (the search's fitness is what the search compared).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

from modbot.repertoire._cells import Cell


@dataclass(frozen=True)
class RecheckedElite:
    """One rechecked elite: its cell, when it entered the map, its search fitness and its
    rechecked fitness (None: invalid in every recheck world) with why (stops, invalid worlds)."""

    cell: Cell
    generation: int
    fitness: float
    rechecked: float | None
    reason: str = ""

    @property
    def score(self) -> float:
        """What the recheck ranks by: its rechecked fitness, below every real one if invalid."""
        return -1.0 if self.rechecked is None else self.rechecked


@dataclass(frozen=True)
class Recheck:
    """A run's recheck: in how many worlds, after how many of the search's simulations, and
    its elites best first (by rechecked fitness, then by cell)."""

    worlds: int
    searched: int
    elites: tuple[RecheckedElite, ...]

    @property
    def simulations(self) -> int:
        """What the recheck cost: every rechecked elite in every recheck world."""
        return self.worlds * len(self.elites)

    @property
    def best(self) -> RecheckedElite | None:
        """The elite the recheck ranks first (None: nothing rechecked)."""
        return self.elites[0] if self.elites else None

    def of(self, cell: Cell) -> RecheckedElite | None:
        """The cell's rechecked elite (None: its elite was not among those rechecked)."""
        return next((e for e in self.elites if e.cell == cell), None)

    def summary(self, n: int = 3) -> str:
        """One line: what was rechecked and the first n, e.g. `the 20 best in 4 unseen worlds (80
        simulations): 3,6 0.4140 m (search 0.4084), 5,4 0.4020 m (0.3968), ...`."""
        shown = []
        for i, e in enumerate(self.elites[:n]):
            got = "invalid" if e.rechecked is None else f"{e.rechecked:.4f} m"
            shown.append(f"{e.cell[0]},{e.cell[1]} {got} ({'search ' if i == 0 else ''}{e.fitness:.4f})")
        more = ", ..." if len(self.elites) > n else ""
        return f"{self.heading}: " + (", ".join(shown) + more if shown else "no elite")

    @property
    def heading(self) -> str:
        """What was rechecked, e.g. `the 20 best in 4 unseen worlds (80 simulations)`."""
        return f"the {len(self.elites)} best in {self.worlds} unseen worlds ({self.simulations} simulations)"

    def to_dict(self) -> dict[str, Any]:
        """JSON-able form (the run store keeps it; `recheck_from_dict` reads it back)."""
        return {
            "worlds": self.worlds,
            "searched": self.searched,
            "elites": [
                {"m": e.cell[0], "j": e.cell[1], "gen": e.generation, "fitness": e.fitness,
                 "rechecked": e.rechecked, "reason": e.reason}
                for e in self.elites
            ],
        }  # fmt: skip


def ranked(elites: list[RecheckedElite]) -> tuple[RecheckedElite, ...]:
    """Best first: by rechecked fitness, then by cell (a fixed order for equal scores)."""
    return tuple(sorted(elites, key=lambda e: (-e.score, e.cell)))


def _number(d: dict[str, Any], key: str, *, optional: bool = False) -> Any:
    v = d[key]
    if v is None and optional:
        return None
    if isinstance(v, bool) or not isinstance(v, int | float) or not math.isfinite(v):
        raise ValueError(f"{key} = {v!r} is not a finite number")
    return v


def _float(v: float | None) -> float | None:
    return None if v is None else float(v)


def recheck_from_dict(data: Any) -> Recheck:
    """Read what `Recheck.to_dict` wrote; ValueError (or KeyError, TypeError) names what is wrong."""
    if not isinstance(data, dict) or not isinstance(data.get("elites"), list):
        raise ValueError("not a recheck mapping with a list of elites")
    worlds, searched = _number(data, "worlds"), _number(data, "searched")
    if int(worlds) != worlds or worlds < 1 or int(searched) != searched or searched < 0:
        raise ValueError(f"worlds = {worlds!r}, searched = {searched!r} are not counts")
    elites = []
    for d in data["elites"]:
        if not isinstance(d, dict) or not isinstance(d.get("reason"), str):
            raise ValueError(f"elite {d!r} is not a mapping with a reason")
        m, j, gen = (_number(d, k) for k in ("m", "j", "gen"))
        if any(int(v) != v or v < 0 for v in (m, j, gen)):
            raise ValueError(f"elite ({m}, {j}) of generation {gen} is not a cell of counts")
        rechecked = _number(d, "rechecked", optional=True)
        fitness = float(_number(d, "fitness"))
        elites.append(RecheckedElite((int(m), int(j)), int(gen), fitness, _float(rechecked), d["reason"]))
    return Recheck(int(worlds), int(searched), ranked(elites))
