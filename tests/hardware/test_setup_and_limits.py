"""Servo set-up before the first move, the start pose, and the limits that stop a play
(issue 11 items 3-5), against the emulator on a virtual clock."""

from __future__ import annotations

import math
import re
from dataclasses import replace
from pathlib import Path

import numpy as np
import pytest

from helpers.hardware import timed_bench
from modbot.control.wave import WaveController
from modbot.errors import MAX_LINE
from modbot.hardware.channels import ServoChannel
from modbot.hardware.config import parse_hardware_config
from modbot.hardware.control_tables import AX_18A, XL430_W250, get_model
from modbot.hardware.errors import HardwareConfigError, LimitExceededError, ServoSetupError
from modbot.hardware.playback.clipping import gait_clipping
from modbot.hardware.playback.limits import SafetyLimits
from modbot.hardware.playback.loop import PlayOptions, play
from modbot.hardware.thermal import BENCH_START_C, ThermalModel, thermal_model_for

AX_LIMITS = SafetyLimits.for_model(AX_18A)


def wave(n: int, amplitude: float = 0.5, offset: float = 0.0) -> WaveController:
    return WaveController(np.array([[amplitude, 2.0, 0.0, offset]] * n))


def test_set_up_writes_what_the_config_says_reads_it_back_and_spares_the_eeprom() -> None:
    emulated, bus, _ = timed_bench([1, 2], "XL430-W250", latency_s=0.001, return_delay_us=0)
    emulated.servo(1).set_register("status_return_level", 1)  # would leave writes unacknowledged
    emulated.servo(2).set_register("operating_mode", 1)  # velocity mode
    emulated.servo(2).set_register("drive_mode", 1)  # reversed
    infos: list[str] = []
    with bus:
        play(bus, wave(2), PlayOptions(duration=0.1, ramp_speed=50.0, on_info=infos.append))
    for servo in emulated.servos:
        assert servo.get("return_delay_time") == 0 and servo.get("status_return_level") == 2
        assert servo.get("operating_mode") == 3 and servo.get("drive_mode") == 0
    text = " | ".join(infos)
    assert "ID 1: Status Return Level 1 -> 2" in text and "ID 2: Operating Mode 1 -> 3" in text
    assert "ID 2: Drive Mode 1 -> 0" in text and "Return Delay Time (x 2 us) 250 -> 0" in text
    again: list[str] = []
    with bus:
        play(bus, wave(2), PlayOptions(duration=0.1, ramp_speed=50.0, on_info=again.append))
    assert again == []  # nothing differs: nothing is written to EEPROM again


def test_wheel_mode_and_cut_limits_are_refused_with_the_fix_and_nothing_moves() -> None:
    emulated, bus, _ = timed_bench([1, 2, 3], latency_s=0.001)
    emulated.servo(1).set_register("ccw_angle_limit", 0)  # CW = CCW = 0: wheel mode
    emulated.servo(3).set_register("ccw_angle_limit", 700)  # cuts +1.57 rad (needs 819)
    with pytest.raises(ServoSetupError) as info, bus:
        play(bus, wave(3), PlayOptions(duration=1.0, ramp_speed=50.0))
    msg = str(info.value)
    assert "\n" not in msg and "ID 1 is in wheel mode" in msg and "modbot servos joint-mode --port bench0 --id 1" in msg
    assert "ID 3's CW/CCW Angle Limit 0..700 ticks cut its joint range (it needs 205..819)" in msg
    assert "narrow this joint's limits in the hardware config" in msg
    assert not any(on for s in emulated.servos for _, on in s.torque_log)  # torque never came on


def test_x_series_position_limits_are_checked_too() -> None:
    emulated, bus, _ = timed_bench([1], "XL430-W250", latency_s=0.001)
    emulated.servo(1).set_register("min_position_limit", 2000)
    with pytest.raises(ServoSetupError, match=r"ID 1's Min/Max Position Limit 2000\.\.4095 ticks cut"), bus:
        play(bus, wave(1), PlayOptions(duration=1.0))


@pytest.mark.parametrize(
    "setting,words",
    [
        (("set_temperature", 72), "ID 2 is at 72 °C (limit 70 °C)"),
        (("set_voltage", 8.0), "ID 2 is supplied 8.0 V (minimum 9 V)"),
    ],
)
def test_a_hot_or_under_voltage_servo_is_refused_before_start(setting, words) -> None:  # type: ignore[no-untyped-def]
    emulated, bus, _ = timed_bench([1, 2], latency_s=0.001)
    getattr(emulated.servo(2), setting[0])(setting[1])
    with pytest.raises(LimitExceededError, match="refusing to start") as info, bus:
        play(bus, wave(2), PlayOptions(duration=1.0, limits=AX_LIMITS))
    assert words in str(info.value) and info.value.servo_id == 2
    assert not any(on for s in emulated.servos for _, on in s.torque_log)


def test_a_supply_that_sags_during_a_play_stops_it_with_what_to_change() -> None:
    """The sag under load, unlike a wrong supply before the start, says what draws the current
    and what to change (issue 31: which servo, what it measured, what to change)."""
    from modbot.hardware.bus import JointState
    from modbot.hardware.playback.limits import LimitGuard

    guard = LimitGuard(AX_LIMITS, [1, 2, 3])
    t = 1.0
    ok = JointState(np.zeros(3), np.array([0.2, -0.3, 0.1]), np.full(3, 11.4), np.full(3, 35.0), t)
    for _ in range(50):  # a second at rest
        assert guard.check(ok, t) is None
        t += 0.02
    sagged = JointState(np.zeros(3), np.array([0.6, -0.9, 0.5]), np.array([9.1, 8.8, 9.0]), np.full(3, 35.0), t)
    for _ in range(15):  # a 0.3 s stance dips the supply: no harm, no stop
        assert guard.check(sagged, t) is None
        t += 0.02
    # the sag held: ID 2's mean over its last second falls under 9 V
    found = [(k, b) for k in range(50) if (b := guard.check(sagged, t + 0.02 * k)) is not None]
    k, breach = found[0]
    assert breach.servo_id == 2 and breach.quantity == "voltage" and 20 < k < 40
    assert breach.message().startswith("ID 2 is supplied 8.96 V on average over 1 s (minimum 9 V): the supply sags")
    assert (
        "(3 servos at 2.0 of full load together" in breach.message() and "`supply:` simulates yours" in breach.message()
    )
    from modbot.hardware.playback.limits import supply_advice

    rotating = JointState(np.zeros(3), np.array([np.nan, 0.6, np.nan]), np.full(3, 8.9), np.full(3, 35.0), t)
    assert supply_advice(rotating).startswith("the supply sags under the servos' current (1 of 3 servos read this")
    many = JointState(np.zeros(12), np.r_[np.full(11, np.nan), 0.6], np.full(12, 8.9), np.full(12, 35.0), t)
    words = breach.message().replace("ID 2 ", "ID 253 ").split(": the supply")[0] + ": " + supply_advice(many)
    line = f"modbot: error: stopped at t = 1000.00 s: {words}; ramped down, torque released"
    assert len(line) <= MAX_LINE, line  # what to change is not the part the command line cuts
    assert supply_advice(JointState.unmeasured(3)).startswith("the supply sags under the servos' current: use a")
    dip = JointState(np.zeros(3), np.zeros(3), np.array([11.4, 5.8, 11.4]), np.full(3, 35.0), t)
    fresh = LimitGuard(AX_LIMITS, [1, 2, 3])
    assert fresh.check(ok, 0.0) is None
    once = fresh.check(dip, 0.02)  # a read under the AX's own 6.0 V alarm stops it at once
    assert once is not None and once.message().startswith("ID 2 is supplied 5.8 V, below its own input-voltage alarm")


def test_heating_during_a_play_ramps_down_releases_torque_and_names_the_servo() -> None:
    emulated, bus, _clock = timed_bench([1, 2], latency_s=0.001, torque_limit=1.0)
    hot = emulated.servo(2)
    hot.set_temperature(60)
    hot.dynamics = replace(hot.dynamics, external_load=0.7, heating_c=40.0, thermal_time_s=3.0, ambient_c=60.0)
    with pytest.raises(LimitExceededError) as info, bus:
        play(bus, wave(2, amplitude=0.0), PlayOptions(duration=30.0, limits=AX_LIMITS, ramp_speed=50.0))
    assert info.value.servo_id == 2 and info.value.quantity == "temperature" and info.value.value >= 70
    msg = str(info.value)
    assert "ID 2 is at 70 °C (limit 70 °C): the gait holds this joint near its torque limit" in msg
    assert "lower its amplitude" in msg and msg.endswith("ramped down, torque released") and "\n" not in msg
    assert emulated.torque_states() == {1: False, 2: False}
    # ramped down: the torque limit was faded in steps before the release
    assert hot.get("torque_limit") == 0


#: The bench's thermal law at a 100x shorter time constant, so a test covers minutes in seconds.
FAST = replace(AX_LIMITS, thermal=ThermalModel(rise_c=AX_LIMITS.thermal.rise_c, time_s=5.0))


def test_a_stalled_servo_is_stopped_by_its_estimated_heat_before_its_sensor_shows_it() -> None:
    """A servo held at stall (an outside load it cannot move) heats: the estimate from its load
    stops it while it still reads cool (its sensor is the emulator's slow one); which servo,
    what it measured and what to change are in the one line."""
    emulated, bus, _ = timed_bench([1, 2], latency_s=0.001)
    emulated.servo(1).dynamics = replace(emulated.servo(1).dynamics, external_load=0.95)
    with pytest.raises(LimitExceededError) as info, bus:
        play(bus, wave(2, amplitude=0.0), PlayOptions(duration=60.0, limits=FAST, ramp_speed=50.0))
    err = info.value
    assert err.servo_id == 1 and err.quantity == "temperature" and 70.0 <= err.value < 71.0
    msg = str(err)
    assert "ID 1 is estimated at 70." in msg and "from its load (limit 70 °C; it reads 3" in msg
    assert "RMS load 8" in msg or "RMS load 9" in msg
    assert "lower its amplitude or its load" in msg and "limits.thermal" in msg
    worst = re.sub(r"t = [\d.]+ s: ID \d+ ", "t = 1000.00 s: ID 253 ", msg)
    worst = re.sub(r"it reads \d+ °C", "not read this tick", worst)
    assert worst != msg and len(f"modbot: error: {worst}") <= MAX_LINE  # what to change is not the part cut off
    t_stop = float(msg.split("stopped at t = ")[1].split(" s")[0])
    expected = FAST.thermal.time_to(70.0, 32.0, 32.0, 0.8)  # the load a Torque Limit of 0.8 lets it hold
    assert 0.5 * expected < t_stop < 1.5 * FAST.thermal.time_to(70.0, 32.0, 32.0, 0.95)
    assert emulated.torque_states() == {1: False, 2: False}


def test_a_walking_duty_runs_to_its_end() -> None:
    """The same fast law, a gait's duty (RMS load about 0.35): it settles well below the stop."""
    emulated, bus, _ = timed_bench([1, 2], latency_s=0.001)
    for servo in emulated.servos:
        servo.dynamics = replace(servo.dynamics, external_load=0.3)
    with bus:
        log = play(bus, wave(2, amplitude=0.4), PlayOptions(duration=15.0, limits=FAST, ramp_speed=50.0))
    assert log.completed


def test_the_thermal_model_takes_minutes_at_stall_and_never_trips_at_a_gaits_duty() -> None:
    for name in ("AX-18A", "XL430-W250"):
        spec = get_model(name)
        model = thermal_model_for(name)
        stop = spec.temperature_limit_c - 5
        stall = model.time_to(stop, BENCH_START_C, BENCH_START_C, 1.0)
        assert 60.0 < stall < 300.0, (name, stall)  # a stalled servo: one to five minutes
        assert model.time_to(spec.temperature_limit_c, BENCH_START_C, BENCH_START_C, 1.0) > stall
        assert model.time_to(stop, BENCH_START_C, BENCH_START_C, 0.35) == math.inf  # a gait's duty
        assert model.steady(25.0, 0.2) < 40.0  # the e-Manual's "1/5 of the stall torque": cool
    # the protection's trace is the same law as one step at a time
    m = thermal_model_for("AX-18A")
    loads = np.array([[0.2, 1.0]] * 50 + [[0.9, 0.0]] * 50)
    trace = m.trace(30.0, 25.0, loads, 0.5)
    temp = np.array([30.0, 30.0])
    for row in loads:
        temp = m.step(temp, 25.0, row, 0.5)
    assert np.allclose(trace[-1], temp, rtol=0, atol=1e-9)


def test_the_load_window_keys_are_refused_with_the_way_forward(tmp_path: Path) -> None:
    doc = {"port": "x", "model": "AX-18A", "servos": [{"id": 1}], "limits": {"max_load": 0.8}}
    with pytest.raises(HardwareConfigError) as info:
        parse_hardware_config(doc, "bench.yaml")
    msg = str(info.value)
    assert msg.startswith("bench.yaml: limits.max_load: is gone") and "limits.thermal" in msg and "\n" not in msg
    good = {**doc, "limits": {"thermal": {"rise_c": 150, "time_s": 300}, "max_temperature_c": 68}}
    limits = parse_hardware_config(good, "bench.yaml").safety_limits
    assert limits.thermal == ThermalModel(rise_c=150.0, time_s=300.0) and limits.max_temperature_c == 68.0
    with pytest.raises(HardwareConfigError, match="below the AX-18A's own Temperature Limit"):
        parse_hardware_config({**doc, "limits": {"max_temperature_c": 80}}, "bench.yaml")


def test_a_servo_outside_its_range_is_brought_in_at_the_ramp_speed_never_stepped() -> None:
    emulated, bus, _clock = timed_bench([1], latency_s=0.001)
    servo = emulated.servo(1)
    servo.turn_by_hand(0)  # to the end stop: -2.62 rad, past the joint limit -1.57
    warnings: list[str] = []
    speeds: list[int] = []
    speed_writes: list[int] = []
    order: list[str] = []
    write = servo.write

    def spy(address: int, data: bytes) -> None:
        if address == AX_18A.field("moving_speed")[0]:
            speed_writes.append(int.from_bytes(data[:2], "little"))
            order.append(f"speed {speed_writes[-1]}")
        if address == AX_18A.field("torque_enable")[0]:
            order.append(f"torque {data[0]}")
        write(address, data)

    servo.write = spy  # type: ignore[method-assign]
    with bus:
        log = play(
            bus,
            wave(1, amplitude=0.0, offset=0.0),
            PlayOptions(
                duration=0.1,
                ramp_speed=0.5,
                on_warning=warnings.append,
                on_tick=lambda t, c, s: speeds.append(servo.get("moving_speed")),
            ),
        )
    assert any("outside the joint limits at start: ID 1 at -2.62 rad" in w for w in warnings)
    assert log.ramp_duration == pytest.approx(2.62 / 0.5, abs=0.05)  # the whole way at 0.5 rad/s
    goals = np.array([v for name, v in servo.writes if name == "goal_position"])
    # goal := present kept inside the limit at torque-on (the limit's tick, 205), never past it
    assert goals[0] == 205 and goals.min() >= 205
    ramp_units = round(0.5 * 60 / (2 * math.pi) / 0.111)
    # the servo was held to the ramp speed from before torque-on while it came in, then
    # released to its own speed
    assert set(speed_writes[:-1]) == {ramp_units} and speed_writes[-1] == 0
    assert order.index(f"speed {ramp_units}") < order.index("torque 1")
    assert servo.get("moving_speed") == 0 and speeds and ramp_units not in speeds
    assert abs(log.measured[-1, 0]) < 0.05


def test_an_offset_into_the_end_stop_is_reported_with_the_share_clipped() -> None:
    controller = WaveController(np.array([[1.0, 2.0, 0.0, 0.0], [1.0, 2.0, 0.0, 0.0], [0.3, 2.0, 0.0, 0.0]]))
    channels = [
        ServoChannel(1, AX_18A, offset=2.0),  # +2 rad offset: the servo's end stop is at +0.62 rad of the joint
        ServoChannel(2, AX_18A, limits=(-0.5, 0.5)),
        ServoChannel(3, XL430_W250),
    ]
    found = {c.servo_id: c for c in gait_clipping(channels, controller, 10.0)}
    assert set(found) == {1, 2}
    assert 0.25 < found[1].share < 0.45 and "end stop" in found[1].cause and "offset +2.00" in found[1].cause
    assert 0.6 < found[2].share < 0.7 and "joint limits [-0.50, +0.50]" in found[2].cause
    assert found[2].message().startswith("ID 2: 6") and "% of the gait would be clipped" in found[2].message()
