"""Servo profiles (issue 12 item 4): the file `modbot calibrate` writes, its validation
(one line: file, key, problem), the median of several, and its place in a run's config,
whose stored form keeps the whole profile, not only its path."""

from __future__ import annotations

import dataclasses
from pathlib import Path

import pytest
import yaml

from helpers.servo import SLOW_SERVO, profile_file
from modbot.config import resolve_config
from modbot.config.servo_profile import (
    ServoProfile,
    ServoProfileError,
    load_servo_profile,
    median_profile,
    parse_servo_profile,
)
from modbot.errors import ConfigError
from modbot.simulation.servo import ACTUATOR_KEYS, shipped_servo


def test_a_written_profile_reads_back_with_the_schema_of_the_modules_yaml_servo(tmp_path: Path) -> None:
    path = profile_file(tmp_path / "p.yaml")
    text = path.read_text()
    assert text.startswith("# modbot servo profile")
    raw = yaml.safe_load(text)
    assert tuple(raw["actuator"]) == ACTUATOR_KEYS  # the keys of sim_models/modules.yaml's servo
    profile = load_servo_profile(path)
    assert profile.actuator == SLOW_SERVO and profile.source == str(path)
    assert profile.fit == {"servos": [1], "rms_before": 0.2, "rms_after": 0.01}
    assert profile.label() == f"calibrated profile {path} of servo 1; fit RMS 0.2000 -> 0.0100 rad"
    again = parse_servo_profile(profile.to_dict(), "stored")
    assert again == profile  # its source is kept in the mapping


@pytest.mark.parametrize(
    "change,words",
    [
        ({"format": "something"}, "format: expected 'modbot-servo-profile'"),
        ({"actuator": {"model": "AX-18A", "stall_torque": 1.8}}, "'no_load_speed' is missing"),
        ({"actuator": {**SLOW_SERVO.to_dict(), "armature": -1.0}}, "actuator.armature: -1.0 is outside"),
        ({"actuator": {**SLOW_SERVO.to_dict(), "delay": float("nan")}}, "actuator.delay"),
        ({"actuator": {**SLOW_SERVO.to_dict(), "kp": 3.0}}, "kp"),
        ({"version": 9}, "version"),
        ({"fit": {"servos": [300]}}, "fit.servos"),
        ({"extra": 1}, "extra"),
    ],
)
def test_a_bad_profile_is_one_line_naming_the_file_and_key(
    tmp_path: Path, change: dict[str, object], words: str
) -> None:
    doc = {**ServoProfile(SLOW_SERVO).to_dict(), **change}
    path = tmp_path / "bad.yaml"
    path.write_text(yaml.safe_dump(doc))
    with pytest.raises(ServoProfileError) as info:
        load_servo_profile(path)
    text = str(info.value)
    assert "\n" not in text and text.startswith(str(path)) and words in text
    assert info.value.exit_code == 2


def test_a_missing_or_unparsable_profile_is_one_line(tmp_path: Path) -> None:
    with pytest.raises(ServoProfileError, match="servo profile") as info:
        load_servo_profile(tmp_path / "nope.yaml")
    assert "\n" not in str(info.value)
    (tmp_path / "broken.yaml").write_text("actuator: [1, 2\n")
    with pytest.raises(ServoProfileError) as info:
        load_servo_profile(tmp_path / "broken.yaml")
    assert "broken.yaml" in str(info.value) and "\n" not in str(info.value)


def test_several_servos_combine_as_the_median_of_every_parameter() -> None:
    base = shipped_servo()
    servos = [dataclasses.replace(base, no_load_speed=s, delay=d) for s, d in ((3.0, 0.01), (5.0, 0.03), (4.0, 0.1))]
    profiles = [ServoProfile(s, {"servos": [i], "rms_before": 0.1, "rms_after": 0.01}) for i, s in enumerate(servos, 1)]
    combined = median_profile(profiles)
    assert combined.actuator == dataclasses.replace(base, no_load_speed=4.0, delay=0.03)
    assert combined.fit["servos"] == [1, 2, 3]
    assert [e["id"] for e in combined.fit["per_servo"]] == [1, 2, 3]
    assert combined.fit["per_servo"][0]["actuator"]["no_load_speed"] == 3.0
    # a combined profile combines again (its per-servo entries are kept)
    twice = median_profile([combined, ServoProfile(dataclasses.replace(base, no_load_speed=9.0), {"servos": [4]})])
    assert [e["id"] for e in twice.fit["per_servo"]] == [1, 2, 3, 4]
    assert parse_servo_profile(twice.to_dict(), "x").fit == twice.fit  # and it is a valid file
    with pytest.raises(ServoProfileError, match="different servo models"):
        median_profile([profiles[0], ServoProfile(dataclasses.replace(base, model="XL430-W250"))])
    with pytest.raises(ServoProfileError, match="no servo profiles"):
        median_profile([])


def test_a_run_config_keeps_the_whole_profile_and_simulates_with_it(tmp_path: Path) -> None:
    path = profile_file(tmp_path / "p.yaml")
    config = resolve_config("ea", {"evaluation": {"servo_profile": str(path)}})
    assert config.eval_settings.servo == SLOW_SERVO
    stored = config.to_dict()
    assert stored["evaluation"]["servo_profile"]["actuator"] == SLOW_SERVO.to_dict()
    assert stored["evaluation"]["servo_profile"]["source"] == str(path)
    path.unlink()  # the file may change or go: the stored config is enough
    back = resolve_config("ea", stored)
    assert back == config and back.eval_settings.servo == SLOW_SERVO
    assert resolve_config("ea").eval_settings.servo is None
    assert "servo_profile" not in resolve_config("ea").to_dict()["evaluation"]
    with pytest.raises(ConfigError) as info:
        resolve_config("ea", {"evaluation": {"servo_profile": 3}}, source="run.yaml")
    assert "run.yaml: 'evaluation.servo_profile' must be" in str(info.value) and "servo profile file" in str(info.value)
    with pytest.raises(ConfigError, match=r"nope\.yaml"):
        resolve_config("ea", {"evaluation": {"servo_profile": str(tmp_path / "nope.yaml")}})
