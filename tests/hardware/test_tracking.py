"""Tracking after a hardware play (issue 12 item 1): per joint, measured against commanded
angle, RMS and max error, and the lag by cross-correlation; failed ticks and the joints a
rotating read-back skipped do not count. On the emulator, a servo's dead time shows up as
its lag; on protocol 1.0 each servo is sampled when its own READ is answered."""

from __future__ import annotations

import dataclasses
import json

import numpy as np
import pytest

from helpers.hardware import timed_bench
from modbot.control.wave import WaveController
from modbot.hardware.playback.loop import PlaybackLog, PlayOptions, play
from modbot.hardware.playback.tracking import errors, lag_by_correlation, track
from modbot.hardware.verify import VerifyReport


def log_of(times: np.ndarray, commanded: np.ndarray, measured: np.ndarray, **extra: object) -> PlaybackLog:
    nan = np.full_like(measured, np.nan)
    report = VerifyReport(expected={})
    return PlaybackLog(times, commanded, measured, nan, nan, nan, report, 0.0, 0, True, **extra)  # type: ignore[arg-type]


def test_a_delayed_servo_has_that_lag_and_its_error_statistics() -> None:
    t = np.arange(0.0, 10.0, 0.02)
    wave = lambda s: 0.5 * np.sin(2 * np.pi * 0.5 * s)  # noqa: E731
    commanded = np.column_stack([wave(t), wave(t)])
    measured = np.column_stack([wave(t - 0.063), wave(t) + 0.01])  # a lag of 63 ms; an offset, no lag
    (late, offset) = track(log_of(t, commanded, measured), [4, 7])
    assert late.servo_id == 4 and late.samples == t.size
    assert late.lag == pytest.approx(0.063, abs=0.002)  # finer than a 20 ms tick
    expected = measured[:, 0] - commanded[:, 0]
    assert late.rms == pytest.approx(np.sqrt(np.mean(expected**2))) and late.max == pytest.approx(
        np.abs(expected).max()
    )
    assert offset.lag == pytest.approx(0.0, abs=0.002) and offset.rms == pytest.approx(0.01)
    assert (
        late.text() == f"ID 4: RMS {late.rms:.3f} rad, max {late.max:.3f} rad, lag 63 ms (500 samples)"
        and "lag 63 ms" in late.text()
    )
    doc = json.loads(json.dumps(late.to_dict()))
    assert doc["id"] == 4 and doc["lag_s"] == pytest.approx(late.lag)


def test_failed_ticks_and_unread_joints_do_not_count_and_a_still_goal_has_no_lag() -> None:
    t = np.arange(0.0, 4.0, 0.02)
    commanded = np.column_stack([0.3 * np.sin(t * 3), np.full(t.size, 0.2), 0.3 * np.sin(t * 3)])
    measured = commanded + 0.02
    measured[::2, 0] = np.nan  # a rotating read-back reads joint 0 every other tick
    failed = np.zeros(t.size, dtype=bool)
    failed[10:15] = True
    measured[10:15] = 5.0  # whatever a failed tick left in the row must not count
    measured[:, 2] = np.nan  # never read
    rotating, still, unread = track(log_of(t, commanded, measured, failed=failed), [1, 2, 3])
    assert rotating.samples == np.count_nonzero(~np.isnan(measured[:, 0]) & ~failed)
    assert rotating.rms == pytest.approx(0.02) and rotating.max == pytest.approx(0.02)
    assert still.lag is None and still.rms == pytest.approx(0.02) and "lag -" in still.text()
    assert unread.samples == 0 and unread.lag is None and unread.text() == "ID 3: not measured"
    assert unread.to_dict()["rms_rad"] is None
    assert np.isnan(errors(log_of(t, commanded, measured, failed=failed))[10:15]).all()
    assert lag_by_correlation(t[:2], commanded[:2, 0], t[:2], measured[:2, 0], step=0.01) is None


def test_on_the_emulator_a_dead_time_is_measured_as_lag_and_protocol_1_samples_servo_after_servo() -> None:
    emulated, bus, _ = timed_bench([1, 2, 3], latency_s=0.004)
    slow = emulated.servo(2)
    slow.dynamics = dataclasses.replace(slow.dynamics, dead_time_s=0.08)
    controller = WaveController(np.array([[0.4, 2.0, 0.0, 0.0]] * 3))
    with bus:
        log = play(bus, controller, PlayOptions(duration=6.0, control_rate_hz=20.0, ramp_speed=50.0))
    assert log.sampled is not None and log.sent is not None
    # one READ after another: each servo's sample is later than the one before it in the tick
    assert np.all(np.diff(log.sampled, axis=1) > 0.003)
    assert np.all(log.sampled[:, 0] >= log.sent) and np.all(log.sent >= log.times)
    first, delayed, third = track(log, [1, 2, 3])
    assert first.lag is not None and delayed.lag is not None and third.lag is not None
    assert delayed.lag - first.lag == pytest.approx(0.08, abs=0.015)
    assert abs(third.lag - first.lag) < 0.015
    assert delayed.rms > 2 * first.rms


def test_protocol_2_samples_every_servo_at_the_sync_read() -> None:
    _, bus, _ = timed_bench([1, 2, 3], "XL430-W250", latency_s=0.004)
    with bus:
        log = play(
            bus,
            WaveController(np.array([[0.4, 2.0, 0.0, 0.0]] * 3)),
            PlayOptions(duration=1.0, control_rate_hz=20.0, ramp_speed=50.0),
        )
    assert log.sampled is not None
    assert np.all(log.sampled == log.sampled[:, :1])
