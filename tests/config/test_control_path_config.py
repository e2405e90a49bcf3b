"""The control path in the run config (issue 22): absent keys are the paper's per-step
control and stay absent from the stored config, `config show` writes them, and a bad value
is one line naming the key."""

from __future__ import annotations

from pathlib import Path

import pytest

from helpers import assert_one_line_error, run_main
from modbot.config import resolve_config
from modbot.errors import ConfigError
from modbot.simulation.control_path import ControlPath


def test_a_stored_config_without_the_keys_reads_as_per_step_control() -> None:
    stored = resolve_config("map-elites").to_dict()
    assert "control_rate_hz" not in stored["evaluation"] and "control_delay_s" not in stored["evaluation"]
    config = resolve_config("map-elites", stored)
    assert config.evaluation.control_rate_hz is None and config.evaluation.control_delay_s == 0.0
    assert config.eval_settings.control is None
    assert config.to_dict() == stored  # a resumed run's config compares equal


def test_a_bench_control_path_is_stored_and_read_back() -> None:
    config = resolve_config("ea", {"evaluation": {"control_rate_hz": 50, "control_delay_s": 0.02}})
    assert config.eval_settings.control == ControlPath(50.0, 0.02)
    stored = config.to_dict()
    assert stored["evaluation"]["control_rate_hz"] == 50.0 and stored["evaluation"]["control_delay_s"] == 0.02
    assert resolve_config("ea", stored) == config
    explicit = resolve_config("ea").to_dict(explicit=True)["evaluation"]
    assert explicit["control_rate_hz"] is None and explicit["control_delay_s"] == 0.0


def test_the_register_limits_are_stored_only_when_set() -> None:
    evaluation = {"control_rate_hz": 50, "control_delay_s": 0.02, "control_speed_limit": 6, "control_torque_limit": 0.8}
    config = resolve_config("map-elites", {"evaluation": evaluation})
    assert config.eval_settings.control == ControlPath(50.0, 0.02, 6.0, 0.8)
    stored = config.to_dict()
    assert stored["evaluation"]["control_speed_limit"] == 6.0 and resolve_config("map-elites", stored) == config
    older = resolve_config("map-elites", {"evaluation": {"control_rate_hz": 50}}).to_dict()
    assert "control_speed_limit" not in older["evaluation"] and "control_torque_limit" not in older["evaluation"]
    only = resolve_config("ea", {"evaluation": {"control_torque_limit": 0.5}})
    assert only.eval_settings.control == ControlPath(None, 0.0, None, 0.5)


def test_config_show_writes_the_control_keys(tmp_path: Path) -> None:
    result = run_main("config", "show", "ea")
    assert result.returncode == 0, result.stderr
    assert "control_rate_hz: null" in result.stdout and "control_delay_s: 0.0" in result.stdout
    assert "control_speed_limit: null" in result.stdout and "control_torque_limit: null" in result.stdout
    saved = tmp_path / "c.yaml"
    saved.write_text(result.stdout)
    assert run_main("config", "show", "--config", saved).stdout.endswith(result.stdout.split("\n", 2)[2])


@pytest.mark.parametrize(
    ("evaluation", "fragment"),
    [
        ({"control_rate_hz": 0}, "'evaluation.control_rate_hz' = 0 is out of range"),
        ({"control_rate_hz": 201}, "'evaluation.control_rate_hz' = 201 is out of range"),
        ({"control_rate_hz": 300, "timestep": 0.004}, "= 300 is out of range (0, 250]"),
        ({"control_rate_hz": float("nan")}, "'evaluation.control_rate_hz' must be a finite float"),
        ({"control_rate_hz": "fast"}, "'evaluation.control_rate_hz' must be float"),
        ({"control_delay_s": -0.01}, "'evaluation.control_delay_s' = -0.01 is out of range"),
        ({"control_delay_s": 2}, "'evaluation.control_delay_s' = 2 is out of range"),
        ({"control_delay_s": float("inf")}, "'evaluation.control_delay_s' must be a finite float"),
        ({"control_speed_limit": 0}, "'evaluation.control_speed_limit' = 0 is out of range"),
        ({"control_speed_limit": 1e9}, "'evaluation.control_speed_limit' = 1000000000.0 is out of range"),
        ({"control_torque_limit": 1.2}, "'evaluation.control_torque_limit' = 1.2 is out of range"),
        ({"control_torque_limit": "max"}, "'evaluation.control_torque_limit' must be float"),
    ],
)
def test_a_bad_control_path_is_one_line_naming_the_key(evaluation: dict[str, object], fragment: str) -> None:
    with pytest.raises(ConfigError) as err:
        resolve_config("ea", {"evaluation": evaluation}, source="c.yaml")
    assert fragment in str(err.value) and "\n" not in str(err.value)


def test_a_bad_control_path_on_the_command_line_is_exit_2(tmp_path: Path) -> None:
    bad = tmp_path / "c.yaml"
    bad.write_text("evaluation: {control_rate_hz: -5}\n")
    result = run_main("config", "show", "ea", "--config", bad)
    assert result.returncode == 2
    assert_one_line_error(result, "control_rate_hz")
