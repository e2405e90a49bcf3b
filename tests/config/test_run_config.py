"""RunConfig: typed, frozen, keyword-only; it serialises to the dict run stores keep and back."""

from __future__ import annotations

import dataclasses
import json
import math
from pathlib import Path
from typing import Any

import pytest

from modbot.config import (
    ALGORITHMS,
    EvaluationConfig,
    RunConfig,
    default_config,
    resolve_config,
)
from modbot.errors import ConfigError
from modbot.genome.operators import Limits
from modbot.storage.run_store import RunStore


@pytest.mark.parametrize("algorithm", ALGORITHMS)
def test_defaults_are_typed_and_to_dict_is_the_shipped_file(algorithm: str) -> None:
    cfg = resolve_config(algorithm)
    assert cfg.to_dict() == default_config(algorithm)
    assert list(cfg.to_dict()) == list(default_config(algorithm))  # same keys, same order
    assert isinstance(cfg.evaluations, int) and isinstance(cfg.crossover, float)
    assert cfg.evaluation == EvaluationConfig(warmup=2.0, duration=20.0, timestep=0.005)
    assert cfg.limits == Limits(max_modules=20, max_depth=4)
    assert (cfg.tournament_size is None) == (algorithm == "map-elites")
    assert cfg.eval_settings.total == 22.0 and cfg.eval_settings.resolved_physics().timestep == 0.005


def test_frozen_and_keyword_only() -> None:
    cfg = resolve_config("ea")
    frozen: Any = cfg
    with pytest.raises(dataclasses.FrozenInstanceError):
        frozen.batch_size = 3
    with pytest.raises(TypeError):
        positional: Any = RunConfig
        positional("ea", 10)


def test_ints_become_floats_and_overrides_win() -> None:
    cfg = resolve_config("nsga2", {"crossover": 0, "evaluation": {"duration": 5}}, {"evaluations": 40})
    assert cfg.crossover == 0.0 and type(cfg.to_dict()["crossover"]) is float
    assert cfg.evaluation.duration == 5.0 and cfg.evaluations == 40


@pytest.mark.parametrize("algorithm", ALGORITHMS)
def test_store_round_trip_gives_the_same_config(algorithm: str, tmp_path: Path) -> None:
    """What `evolve` stores, `--resume` resolves back to the very same RunConfig."""
    cfg = resolve_config(
        algorithm,
        {"initial_population": 8, "batch_size": 8, "controller_sigma": 0.01, "limits": {"max_modules": 6}},
        {"evaluations": 16},
    )
    with RunStore.create(tmp_path / "run", algorithm=cfg.algorithm, seed=3, config=cfg.to_dict()) as store:
        stored = store.config()
    assert stored == cfg.to_dict()
    assert resolve_config(algorithm, stored) == cfg
    assert RunConfig.from_mapping(json.loads(json.dumps(cfg.to_dict()))) == cfg


def test_from_mapping_needs_every_key() -> None:
    data = default_config("ea")
    del data["limits"]["max_depth"]
    with pytest.raises(ConfigError, match=r"^stored: 'limits\.max_depth' is missing$"):
        RunConfig.from_mapping(data, "stored")


@pytest.mark.parametrize(
    "user, fragment",
    [
        ({"crossover": math.nan}, "'crossover' must be a finite float, got nan"),
        ({"evaluation": {"warmup": math.inf}}, "'evaluation.warmup' must be a finite float, got inf"),
        ({"evaluations": 2**60}, "'evaluations' = 1152921504606846976 is out of range"),
        ({"evaluations": 100.0}, "'evaluations' must be int, got 100.0"),
        ({"limits": {"max_modules": True}}, "'limits.max_modules' must be int, got True"),
        ({"evaluation": None}, "'evaluation' must be a mapping, got null"),
    ],
)
def test_more_bad_values(user: dict[str, Any], fragment: str) -> None:
    with pytest.raises(ConfigError) as info:
        resolve_config("ea", user, source="c.yaml")
    assert str(info.value).startswith("c.yaml: ") and fragment in str(info.value)


def test_long_values_are_not_echoed() -> None:
    for user in ({"x" * 1000: 1}, {"algorithm": "y" * 1000}, {"crossover": "z" * 1000}):
        with pytest.raises(ConfigError) as info:
            resolve_config("ea", user)
        assert len(str(info.value)) < 300
