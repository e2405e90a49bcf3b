"""The fit of the simulated servo: it recovers known parameters from a bench record that
MuJoCo itself made (loaded: the stall torque too), never returns something worse than its
start, and a record survives its JSON file."""

from __future__ import annotations

from dataclasses import replace
from pathlib import Path

import numpy as np
import pytest

from modbot.calibration.excitation import excitation
from modbot.calibration.fit import fit_servo, rms, top_speed
from modbot.calibration.record import BenchRecord, data_path, load_records, save_records
from modbot.errors import ModbotError
from modbot.simulation.servo import ServoParams, shipped_servo
from modbot.simulation.servo_bench import Load, bench_model, simulate_bench

RAD_PER_TICK = np.radians(300) / 1023  # an AX servo's resolution


def synthetic_record(servo: ServoParams, load: Load | None, seconds: float = 10.0, rate: float = 50.0) -> BenchRecord:
    """What a bench would measure on a servo that is exactly `servo`: goals at the ticks,
    angles sampled 4 ms later, rounded to whole ticks."""
    motion = excitation((-1.2, 1.2), 3.0, seconds)
    send = np.arange(0.0, motion.duration, 1.0 / rate)
    goals = motion.setpoints(send)[:, 0]
    sampled = send + 0.004
    angles = simulate_bench([bench_model(servo, load, max_delay=servo.delay)], send, goals, sampled, 0.0)[0]
    measured = np.round(angles / RAD_PER_TICK) * RAD_PER_TICK
    return BenchRecord(1, servo.model, send, goals, sampled, measured, load)


def test_a_loaded_fit_recovers_a_known_servo_stall_torque_included() -> None:
    truth = ServoParams(
        model="AX-18A",
        stall_torque=1.2,
        no_load_speed=4.0,
        compliance_slope=0.25,
        armature=0.01,
        delay=0.03,
    )
    load = Load(0.4, 0.12)
    record = synthetic_record(truth, load)
    result = fit_servo([record], shipped_servo(), max_evaluations=30)
    assert result.rms_before > 0.1  # the shipped servo is far off
    assert result.rms_after < 0.005  # within a tick (0.005 rad) of the record
    fitted = result.params
    assert fitted.stall_torque == pytest.approx(truth.stall_torque, rel=0.1)
    assert fitted.no_load_speed == pytest.approx(truth.no_load_speed, rel=0.1)
    assert fitted.delay == pytest.approx(truth.delay, abs=0.01)
    assert fitted.kp == pytest.approx(truth.kp, rel=0.25)
    assert result.evaluations > 30 and result.seconds >= 0


def test_unloaded_the_stall_torque_is_not_fitted_and_the_start_is_never_made_worse() -> None:
    start = shipped_servo()
    record = synthetic_record(replace(start, no_load_speed=3.0, delay=0.02), None, seconds=8.0)
    result = fit_servo([record], start, max_evaluations=15)
    assert result.params.stall_torque == start.stall_torque
    assert result.rms_after < result.rms_before / 5
    assert result.params.no_load_speed == pytest.approx(3.0, rel=0.15)
    assert result.params.delay == pytest.approx(0.02, abs=0.003)
    # a record the start already matches to the tick: nothing worse comes back
    exact = synthetic_record(start, None, seconds=6.0)
    again = fit_servo([exact], start, max_evaluations=3)
    assert again.rms_after <= again.rms_before < 0.005


def test_the_measured_top_speed_ignores_a_glitch() -> None:
    t = np.arange(0.0, 8.0, 0.02)
    angle = np.clip(2.0 * (t - 1.0), 0.0, 1.0)  # at rest, 2 rad/s up to 1 rad, at rest
    angle[300] += 0.5  # one corrupted sample
    record = BenchRecord(1, "AX-18A", t, np.ones_like(t), t, angle)
    assert top_speed([record]) == pytest.approx(2.0, rel=0.05)


def test_a_fit_needs_data() -> None:
    t = np.arange(5) * 0.02
    with pytest.raises(ValueError, match="at least 10"):
        fit_servo([BenchRecord(1, "AX-18A", t, t, t, t)], shipped_servo())
    assert np.isnan(rms(np.array([])))


def test_records_survive_their_json_file_and_a_bad_file_is_one_line(tmp_path: Path) -> None:
    record = synthetic_record(shipped_servo(), Load(0.2, 0.1), seconds=6.0)
    other = replace(record, servo_id=2, load=None)
    path = save_records([record, other], data_path(tmp_path / "servo-profile.yaml"))
    assert path == tmp_path / "servo-profile.data.json"
    back = load_records(path)
    assert [r.servo_id for r in back] == [1, 2] and back[0].load == Load(0.2, 0.1) and back[1].load is None
    for a, b in zip(back, [record, other]):
        for field in ("send_times", "goals", "sample_times", "measured"):
            assert np.array_equal(getattr(a, field), getattr(b, field))
    (tmp_path / "bad.json").write_text('{"format": "something else"}')
    with pytest.raises(ModbotError, match=r"bad\.json: cannot read calibration data") as info:
        load_records(tmp_path / "bad.json")
    assert "\n" not in str(info.value)
    (tmp_path / "broken.json").write_text("{")
    with pytest.raises(ModbotError, match=r"broken\.json"):
        load_records(tmp_path / "broken.json")
