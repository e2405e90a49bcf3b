"""A servo's own alarm during a play: the play's last line says which servo, when, what the
play measured and what to change (issue 31, item 3), and torque is released."""

from __future__ import annotations

import re

import numpy as np
import pytest

from helpers.hardware import timed_bench
from modbot.control.wave import WaveController
from modbot.errors import MAX_LINE
from modbot.hardware.emulator.fault_spec import apply_fault
from modbot.hardware.errors import CommError, ServoFaultError
from modbot.hardware.playback.fault_advice import IN_THE_RAMP, WAVE_AT, fault_advice
from modbot.hardware.playback.log import LogRows
from modbot.hardware.playback.loop import PlayOptions, play


def _hold(n: int) -> WaveController:
    """A gait that holds its servos near 0.5 rad (an outside load pushing them down stalls them)."""
    return WaveController(np.array([[0.02, 1.0, 0.0, 0.5]] * n))


def _play_with(fault: str, at: float, duration: float = 3.0) -> str:
    """Play two AX-18A servos on an emulated bench with real bus timing (a virtual clock); at
    wave time `at` the fault `fault` befalls servo 1; the line the play ends with."""
    emulated, bus, clock = timed_bench([1, 2], latency_s=0.001)
    done: list[bool] = []

    def befall(t: float, commanded: np.ndarray, state: object) -> None:
        if t >= at and not done:
            done.append(True)
            apply_fault(emulated, fault, clock())

    with pytest.raises(ServoFaultError) as stopped, bus:
        play(bus, _hold(2), PlayOptions(duration=duration, ramp_speed=50.0, on_tick=befall))
    assert emulated.torque_states() == {1: False, 2: False}
    words = str(stopped.value)
    assert "\n" not in words
    return words


def test_a_stall_in_the_wave_says_when_what_was_read_and_what_to_change() -> None:
    """An outside load servo 1 cannot move holds it at its output limit until its firmware's
    overload alarm cuts its torque: the line says when, its last load and how far its horn
    was from its goal, and what to change."""
    words = _play_with("1:load=-1.0", at=0.4)
    assert words.startswith("bench0: ID 1 reports overload (")
    at = float(words.split("at t = ")[1].split(" s of the wave")[0])
    assert 0.4 < at < 3.0  # after the stall began, before the wave's end
    assert "s of the wave: its firmware cut its torque after a load past its torque limit it could not move" in words
    read = words.split("(last read, t = ")[1].split(")")[0]
    t, rest = read.split(" s: ")
    assert 0.4 < float(t) <= at
    load = float(rest.split("% load")[0])
    off = float(rest.split("horn ")[1].split(" rad from its goal")[0])
    assert load >= 95 and 0.0 < off < 0.1  # pushing with all it has, held just short of its goal
    assert "raise the config's torque_limit" in words and "`modbot cells --risk`" in words
    assert words.endswith("`modbot servos reboot` clears it")
    worst = re.sub(r"t = [\d.]+ s", "t = 1000.00 s", words.replace("bench0: ID 1 ", "/dev/ttyUSB0: ID 253 "))
    assert len(f"modbot: error: {worst}") <= MAX_LINE  # what to change is not the part the command line cuts


def test_an_overheated_servo_says_its_last_temperature() -> None:
    words = _play_with("1:error=overheating", at=0.3, duration=1.0)
    assert "ID 1 reports overheating" in words and " s of the wave: it passed its own Temperature Limit" in words
    assert "°C" in words.split("(last read, t = ")[1] and "let it cool" in words


def test_only_a_servo_alarm_with_torque_on_gets_advice() -> None:
    rows = LogRows(2)
    other = CommError("fake0: no status from ID 1", 1)
    assert (
        fault_advice(other, WAVE_AT.format(1.0), rows, [1, 2]) is other and str(other) == "fake0: no status from ID 1"
    )
    setup = ServoFaultError("fake0: ID 1 reports overload (read x)", 1, ["overload"])
    assert str(fault_advice(setup, "during set-up", rows, [1, 2])) == "fake0: ID 1 reports overload (read x)"
    ramp = fault_advice(
        ServoFaultError("fake0: ID 1 reports overload (write y)", 1, ["overload"]), IN_THE_RAMP, rows, [1, 2]
    )
    assert "during the ramp to the start pose: it pushed at its torque limit without reaching its pose" in str(ramp)
    worst = str(ramp).replace("fake0: ID 1 ", "/dev/ttyUSB0: ID 253 ").replace("(write y)", "(write moving_speed)")
    assert len(f"modbot: error: {worst}") <= MAX_LINE
    unread = fault_advice(
        ServoFaultError("f: ID 1 reports overload (z)", 1, ["overload"]), WAVE_AT.format(0.5), rows, [1, 2]
    )
    assert "at t = 0.50 s of the wave: its firmware cut its torque" in str(unread) and "last read" not in str(unread)
    range_error = ServoFaultError("f: ID 1 reports range error (z)", 1, ["range error"])
    assert str(fault_advice(range_error, WAVE_AT.format(0.5), rows, [1, 2])) == "f: ID 1 reports range error (z)"


def test_a_voltage_alarm_says_the_supply_it_read() -> None:
    words = _play_with("1:error=voltage", at=0.3, duration=1.0)
    assert "ID 1 reports input voltage error" in words and "s of the wave: its supply left its voltage limits" in words
    assert " V)" in words.split("(last read, t = ")[1] and "thicken its cable" in words
