"""`EvolveRequest`: everything one run of `modbot evolve` (or `modbot.evolve`, or
`Run.resume`) needs, checked where it enters; `modbot.search.evolve.evolve` runs it."""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from modbot.errors import ConfigError
from modbot.search.backend import Backend

#: Largest seed: numpy takes any, but a robot file keeps its run's seed as a JSON-safe integer.
MAX_SEED = 2**32 - 1


def check_seed(seed: object) -> int:
    """A seed is a whole number in 0..2**32-1."""
    if not isinstance(seed, int) or isinstance(seed, bool) or not 0 <= seed <= MAX_SEED:
        raise ConfigError(f"the seed must be a whole number in 0..{MAX_SEED}, got {str(seed)[:40]}")
    return seed


def check_count(value: object, what: str) -> None:
    """A count a request takes is a whole number (its range is the config's to check)."""
    if value is not None and (not isinstance(value, int) or isinstance(value, bool)):
        raise ConfigError(f"{what} must be a whole number, got {str(value)[:40]!r}")


def check_flag(value: object, what: str) -> None:
    """A switch a request takes is True, False or None (not given)."""
    if value is not None and not isinstance(value, bool):
        raise ConfigError(f"{what} must be True or False, got {str(value)[:40]!r}")


def check_config_source(config: object) -> None:
    """A run's config is a YAML file's path or a mapping over the algorithm's defaults."""
    if config is not None and not isinstance(config, (Mapping, Path)):
        raise ConfigError(f"config must be a YAML file or a mapping, got {type(config).__name__} {str(config)[:40]}")


def check_worlds_source(worlds: object) -> None:
    """A world distribution is a file's path or its content as a mapping."""
    if worlds is not None and not isinstance(worlds, (Mapping, Path)):
        raise ConfigError(f"worlds must be a world distribution file or a mapping, got {type(worlds).__name__}")


@dataclass(frozen=True, kw_only=True)
class EvolveRequest:
    """One run: a new one (the ``algorithm``'s defaults <- ``config`` <- ``evaluations``,
    ``servo_profile``, ``world``, a world distribution ``worlds`` (a file, or its content as a
    mapping) and ``robust``, the K worlds each robot is simulated in, ``recheck`` the unseen
    worlds its best are rechecked in at the end (search/recheck.py), ``prune`` whether a robot
    that cannot enter the map skips its other worlds (search/pruning.py); ``seed`` drawn when None;
    ``out`` a new folder, by default under ./runs/) or, with ``resume``, the run in ``out``
    continued (its stored config and seed win; a larger ``evaluations`` extends it; another
    world, distribution or K is refused). ``backend``: where the simulations run."""

    algorithm: str | None = None
    config: Path | Mapping[str, Any] | None = None
    evaluations: int | None = None
    seed: int | None = None
    out: Path | None = None
    resume: bool = False
    servo_profile: Path | None = None
    world: Path | None = None
    worlds: Path | Mapping[str, Any] | None = None
    robust: int | None = None
    recheck: int | None = None
    prune: bool | None = None
    backend: Backend = field(default_factory=Backend)

    def __post_init__(self) -> None:
        check_config_source(self.config)
        check_count(self.evaluations, "--evaluations")
        check_count(self.robust, "--robust")
        check_count(self.recheck, "--recheck")
        check_flag(self.prune, "--prune")
        check_worlds_source(self.worlds)
        if self.seed is not None:
            check_seed(self.seed)
        if self.resume and self.out is None:
            raise ConfigError("--resume needs --out DIR (the run to continue)")
