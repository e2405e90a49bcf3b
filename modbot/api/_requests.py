"""The API's keywords as the library's request records (shared by `evolve` and `Run.resume`)."""

from __future__ import annotations

import os
from collections.abc import Mapping
from typing import TYPE_CHECKING, Any, TypedDict

if TYPE_CHECKING:
    from pathlib import Path

    from modbot.search.request import EvolveRequest
    from modbot.simulation.world_distribution import WorldDistribution

PathArg = str | os.PathLike[str]


class EvolveOptions(TypedDict, total=False):
    """The keywords of `evolve` (the fields of `modbot.search.request.EvolveRequest`)."""

    evaluations: int | None
    seed: int | None
    out: PathArg | None
    workers: int | None
    config: PathArg | Mapping[str, Any] | None
    servo_profile: PathArg | None
    world: PathArg | None
    worlds: PathArg | Mapping[str, Any] | WorldDistribution | None
    robust: int | None
    recheck: int | None
    prune: bool | None
    cluster: str | None


def evolve_request(algorithm: object, options: EvolveOptions, *, resume: bool = False) -> EvolveRequest:
    """The request the API's keywords describe (paths from str or os.PathLike, each checked)."""
    from modbot.api._args import ArgumentError, as_config, as_optional_path
    from modbot.search.backend import Backend
    from modbot.search.request import EvolveRequest

    if algorithm is not None and not isinstance(algorithm, str):
        raise ArgumentError(f"algorithm must be ea, nsga2 or map-elites, got {type(algorithm).__name__}")
    backend = Backend(workers=options.get("workers"), cluster=options.get("cluster"))
    return EvolveRequest(
        algorithm=algorithm,
        config=as_config(options.get("config")),
        evaluations=options.get("evaluations"),
        seed=options.get("seed"),
        out=as_optional_path(options.get("out"), "out"),
        resume=resume,
        servo_profile=as_optional_path(options.get("servo_profile"), "servo_profile"),
        world=as_optional_path(options.get("world"), "world"),
        worlds=worlds_source(options.get("worlds")),
        robust=options.get("robust"),
        recheck=options.get("recheck"),
        prune=options.get("prune"),
        backend=backend,
    )


def worlds_source(given: object) -> Path | dict[str, Any] | None:
    """A world distribution as the request takes it: a file's path or its content."""
    from modbot.api._args import as_config
    from modbot.simulation.world_distribution import WorldDistribution

    if isinstance(given, WorldDistribution):
        return given.to_dict()
    found = as_config(given, "worlds")
    return dict(found) if isinstance(found, Mapping) else found
