"""The evaluation's world keys of a run config: `world` (one world file) and `worlds` (a world
distribution) with how a robust run draws and scores its worlds (`robust`, `worlds_seed`,
`statistic`, `redraw`, `prune`, `sampling`) and rechecks its best (`recheck`, `recheck_elites`), each refused with
one line naming the key when it is not one or does not go with the others."""

from __future__ import annotations

from typing import TYPE_CHECKING, Any

from modbot.errors import ConfigError
from modbot.validation import Section, Value

if TYPE_CHECKING:  # the simulation (MuJoCo) is imported only when a run needs it
    from modbot.simulation.world import World
    from modbot.simulation.world_distribution import WorldDistribution

#: Worlds a robot is evaluated in when a config gives `worlds` but no `robust` count: 2 (the
#: lower half is then the worse of the two). With the bench's start in the evaluation it met
#: benchmarks/transfer.py's figures 1 and 2 as 3 did, and its best walked x0.87 of the nominal
#: best's distance in the two seeds where K = 3's walked x0.68 and x0.48 (docs/transfer.md).
DEFAULT_ROBUST = 2
#: Most worlds a config may ask each robot to be simulated in.
MAX_ROBUST = 64
#: How many of the map's best a run rechecks when its config gives `recheck` but no
#: `recheck_elites`: twice the 10 a builder picks from, so that elites the search's K worlds
#: flattered make room for those next in line (docs/transfer.md measured it).
DEFAULT_RECHECK_ELITES = 20
#: Most elites a config may ask to recheck.
MAX_RECHECK_ELITES = 1000
#: How a run draws its K worlds (and its recheck's M): `independent` (the default: each world
#: on its own) or `latin`, a Latin hypercube (K worlds span each range,
#: simulation/world_distribution.py; benchmarks/transfer.py measured it no better at K = 2).
SAMPLINGS = ("latin", "independent")
#: The statistics under which a robot's fitness is bounded by some of its worlds, so that a
#: MAP-Elites run can prune (search/pruning.py).
PRUNABLE_STATISTICS = ("lower-half", "worst")


def world_key(value: Value) -> World | None:
    """`world:` is a world file's path (read now, relative to the current folder) or, in a
    stored config, the world's content; null or absent: the shipped physics and servo."""
    if value.is_null:
        return None
    from modbot.simulation.world import load_world, parse_world

    where = f"{value.source}: {value.path}"
    if isinstance(value.raw, str):
        return load_world(value.string(nonempty=True))  # the message names the file
    if isinstance(value.raw, dict):
        return parse_world(value.raw, where)
    raise value.fail(f"must be a world file (docs/twin.md) or its content, got {type(value.raw).__name__}")


def robust_keys(s: Section) -> dict[str, Any]:
    """worlds, robust, worlds_seed, statistic, redraw, prune, sampling and the recheck (each only with `worlds`)."""
    worlds = worlds_key(s.get("worlds"))
    if worlds is None:
        for key in ("robust", "worlds_seed", "statistic", "redraw", "recheck", "recheck_elites", "prune", "sampling"):
            if key in s and not s[key].is_null:
                raise s[key].fail("goes with 'worlds' (a world distribution, docs/transfer.md)")
        return {"worlds": None}
    if "world" in s and not s["world"].is_null:
        raise s["world"].fail(
            "and 'worlds' both given: a run simulates one world or a distribution of them (a world "
            "file is a distribution without spread: give it as 'worlds')"
        )
    from modbot.simulation.robust import STATISTICS

    robust, seed, statistic = s.get("robust"), s.get("worlds_seed"), s.get("statistic")
    redraw, recheck, elites, prune = s.get("redraw"), s.get("recheck"), s.get("recheck_elites"), s.get("prune")
    sampling = s.get("sampling")
    if not elites.is_null and (recheck.is_null or recheck.raw == 0):
        raise elites.fail("goes with 'recheck' (how many unseen worlds the best are rechecked in)")
    return {
        "worlds": worlds,
        "robust": None if robust.is_null else robust.integer(lo=1, hi=MAX_ROBUST),
        "worlds_seed": None if seed.is_null else seed.integer(lo=0, hi=2**32 - 1),
        "statistic": None if statistic.is_null else statistic.choice(tuple(STATISTICS)),
        "redraw": False if redraw.is_null else redraw.boolean(),
        "recheck": 0 if recheck.is_null else recheck.integer(lo=0, hi=MAX_ROBUST),
        "recheck_elites": DEFAULT_RECHECK_ELITES if elites.is_null else elites.integer(lo=1, hi=MAX_RECHECK_ELITES),
        "prune": False if prune.is_null else prune.boolean(),
        "sampling": "independent" if sampling.is_null else sampling.choice(SAMPLINGS),
    }


def worlds_key(value: Value) -> WorldDistribution | None:
    """`worlds:` is a world distribution file's path (read now) or, in a stored config, its content."""
    if value.is_null:
        return None
    from modbot.simulation.world_distribution import load_world_distribution, parse_world_distribution

    if isinstance(value.raw, str):
        return load_world_distribution(value.string(nonempty=True))
    if isinstance(value.raw, dict):
        return parse_world_distribution(value.raw, f"{value.source}: {value.path}")
    raise value.fail(
        f"must be a world distribution file (docs/transfer.md) or its content, got {type(value.raw).__name__}"
    )


def pruning_by_default(algorithm: str, config: dict[str, Any]) -> dict[str, Any]:
    """A new robust MAP-Elites run under lower-half or worst prunes unless it says `prune: false`
    (search/pruning.py: the same run, fewer simulations; a stored config without the key keeps none)."""
    ev = config.get("evaluation")
    if algorithm != "map-elites" or not isinstance(ev, dict) or ev.get("worlds") is None or "prune" in ev:
        return config
    if (ev.get("statistic") or "lower-half") not in PRUNABLE_STATISTICS:
        return config
    return {**config, "evaluation": {**ev, "prune": True}}


def check_prune(algorithm: str, prune: bool, statistic: str | None, source: str) -> None:
    """`prune` is exact only where a robot's fitness can be bounded from some of its worlds and
    a robot that cannot beat its cell's elite is thrown away: MAP-Elites under `worst` or
    `lower-half` (search/pruning.py)."""
    if not prune:
        return
    statistic = statistic or "lower-half"
    if algorithm != "map-elites" or statistic not in PRUNABLE_STATISTICS:
        raise ConfigError(
            f"{source}: 'evaluation.prune' applies to MAP-Elites under the lower-half or worst statistic "
            f"(this run is {algorithm} under {statistic}): only there can a robot's other worlds "
            "be skipped without changing the run"
        )
