"""Configs: shipped defaults are the paper's Table III; every bad value is a one-line error."""

from __future__ import annotations

from pathlib import Path

import pytest

from helpers import assert_one_line_error, run_cli
from modbot.config import default_config, read_config_file, resolve_config
from modbot.errors import ConfigError


def test_defaults_are_table_iii() -> None:
    ea, ns, me = (default_config(a) for a in ("ea", "nsga2", "map-elites"))
    assert (ea["initial_population"], ns["initial_population"], me["initial_population"]) == (200, 200, 1000)
    assert ea["batch_size"] == ns["batch_size"] == me["batch_size"] == 200
    assert (ea["morphological_mutation"], ns["morphological_mutation"], me["morphological_mutation"]) == (
        0.2,
        0.05,
        0.2,
    )
    assert (ea["crossover"], ns["crossover"], me["crossover"]) == (0.2, 0.1, 0.2)
    assert (ea["controller_mutation"], ns["controller_mutation"], me["controller_mutation"]) == (0.2, 0.2, 0.1)
    assert (ea["controller_sigma"], ns["controller_sigma"], me["controller_sigma"]) == (0.05, 0.1, 0.1)
    assert ea["tournament_size"] == ns["tournament_size"] == 2
    for cfg in (ea, ns, me):
        assert cfg["evaluations"] == 100_000
        assert cfg["evaluation"] == {"warmup": 2.0, "duration": 20.0, "timestep": 0.005}
        assert cfg["limits"] == {"max_modules": 20, "max_depth": 4}


@pytest.mark.parametrize(
    "user, fragment",
    [
        ({"evaluationz": 5}, "unknown key 'evaluationz'"),
        ({"evaluation": {"warmup": 1.0, "lenght": 3}}, "unknown key 'evaluation.lenght'"),
        ({"crossover": "high"}, "'crossover' must be float"),
        ({"crossover": 1.5}, "'crossover' = 1.5 is out of range"),
        ({"evaluations": 0}, "'evaluations' = 0 is out of range"),
        ({"evaluations": 10.5}, "'evaluations' must be int"),
        ({"evaluations": True}, "'evaluations' must be int"),
        ({"limits": {"max_depth": 9}}, "'limits.max_depth' = 9 is out of range"),
        ({"evaluation": 3}, "'evaluation' must be a mapping"),
        ({"algorithm": "nsga2"}, "'algorithm' is 'nsga2' but --algorithm is 'ea'"),
        ({"batch_size": 10}, "'initial_population' must equal 'batch_size'"),
        ({"evaluation": {"timestep": 0.01}}, "'evaluation.timestep' = 0.01 is out of range"),
    ],
)
def test_bad_values_name_the_key(user: dict, fragment: str) -> None:
    with pytest.raises(ConfigError, match=None) as info:
        resolve_config("ea", user)
    assert fragment in str(info.value)
    assert "\n" not in str(info.value)


def test_unknown_algorithm_and_tournament_for_map_elites() -> None:
    with pytest.raises(ConfigError, match="unknown algorithm 'cma'"):
        resolve_config("cma", {})
    with pytest.raises(ConfigError, match="does not apply to map-elites"):
        resolve_config("map-elites", {"tournament_size": 3})


def test_ints_are_accepted_for_floats_and_merge_keeps_defaults() -> None:
    cfg = resolve_config("ea", {"crossover": 0, "evaluation": {"duration": 5}})
    assert cfg.crossover == 0.0 and isinstance(cfg.crossover, float)
    assert cfg.to_dict()["evaluation"] == {"warmup": 2.0, "duration": 5.0, "timestep": 0.005}
    assert cfg.eval_settings.duration == 5.0


@pytest.mark.parametrize(
    "text, fragment",
    [
        ("evaluations: [1, 2\n", "not valid YAML"),
        ("- 1\n- 2\n", "expected a mapping"),
        ("!!python/object/apply:os.system ['echo hi']\n", "not valid YAML"),
    ],
)
def test_bad_files(tmp_path: Path, text: str, fragment: str) -> None:
    p = tmp_path / "c.yaml"
    p.write_text(text)
    with pytest.raises(ConfigError, match=fragment):
        read_config_file(p)


def test_missing_file() -> None:
    with pytest.raises(ConfigError, match="no such config file"):
        read_config_file("/nonexistent/c.yaml")


def test_cli_bad_config_is_one_line(tmp_path: Path) -> None:
    p = tmp_path / "c.yaml"
    p.write_text("crossover: 7\n")
    r = run_cli("evolve", "--algorithm", "ea", "--config", str(p), "--out", str(tmp_path / "run"))
    assert_one_line_error(r, "'crossover' = 7")
    assert not (tmp_path / "run").exists()


def test_cli_bad_arguments(tmp_path: Path) -> None:
    r = run_cli("evolve", "--algorithm", "pso")
    assert r.returncode == 2 and "invalid choice" in r.stderr and "Traceback" not in r.stderr
    r = run_cli("evolve")
    assert r.returncode != 0 and "choose --algorithm" in r.stderr
    r = run_cli("evolve", "--resume")
    assert r.returncode != 0 and "--resume needs --out" in r.stderr
    r = run_cli("evolve", "--algorithm", "ea", "--workers", "0", "--evaluations", "5", "--out", str(tmp_path / "w"))
    assert r.returncode != 0 and "--workers must be at least 1" in r.stderr
