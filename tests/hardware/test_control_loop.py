"""The control loop object: per-servo failure limit, torque words at every ending, read-time
stamps and the ramp's own duration. All on an emulated bench with a virtual clock."""

from __future__ import annotations

import numpy as np
import pytest

from helpers.hardware import timed_bench
from modbot.control.wave import WaveController
from modbot.hardware.errors import CommError
from modbot.hardware.playback.failures import MAX_FAILED_READS
from modbot.hardware.playback.loop import ControlLoop, PlayOptions, play

IDS = [1, 2, 3, 4]


def _wave(n: int) -> WaveController:
    return WaveController(np.array([[0.3, 2.0, 0.0, 0.0]] * n))


def _reads_of(servo_reads: list[int], servo_id: int) -> int:
    return sum(1 for s in servo_reads if s == servo_id)


def test_one_dead_servo_among_answering_ones_ends_the_play_within_its_failure_limit() -> None:
    """With one joint read per tick, a dead servo is read every fourth tick: counted per
    servo, it ends the play at its (MAX_FAILED_READS + 1)-th failed read, named, while the
    others ramp down and are released."""
    emulated, bus, _ = timed_bench(IDS, latency_s=0.001, retries=2)
    dead = emulated.servo(3)
    read_back: list[int] = []

    def note(t: float, commanded: np.ndarray, state: object) -> None:
        if t > 0.5 and dead.faults.silent == 0:
            dead.faults.silent = -1  # dies for good half a second into the wave

    def gap(t: float, commanded: np.ndarray) -> None:
        read_back.append(3)

    with pytest.raises(CommError) as info, bus:
        play(bus, _wave(4), PlayOptions(duration=20.0, ramp_speed=50.0, reads_per_tick=1, on_tick=note, on_gap=gap))
    message = str(info.value)
    assert info.value.servo_id == 3 and f"ID 3 failed {MAX_FAILED_READS + 1} reads in a row" in message
    assert _reads_of(read_back, 3) == MAX_FAILED_READS + 1  # every gap was servo 3's, and no more than the limit
    assert "servo 3 may still hold torque" in message and "switch its power off" in message
    assert message.startswith("servo 3 may still hold torque")  # first: a line the command line cuts keeps it
    assert message.endswith("the others ramped down and released")
    assert bus.torque_maybe_on() == (3,)  # its torque-off went unacknowledged (a silent servo may still obey it)
    assert not any(emulated.servo(i).torque_enabled for i in (1, 2, 4))
    # ramped down: the torque limit faded to 0 before the release (and is not given back
    # while a servo may still hold torque)
    assert all(emulated.servo(i).get("torque_limit") == 0 for i in IDS)


def test_corrupted_replies_from_one_servo_end_the_play_the_same_way() -> None:
    emulated, bus, _ = timed_bench(IDS, latency_s=0.001, retries=2)
    noisy = emulated.servo(2)

    def corrupt(t: float, commanded: np.ndarray, state: object) -> None:
        if t > 0.3:
            noisy.faults.corrupt = -1

    with pytest.raises(CommError) as info, bus:
        play(bus, _wave(4), PlayOptions(duration=20.0, ramp_speed=50.0, reads_per_tick=2, on_tick=corrupt))
    message = str(info.value)
    assert info.value.servo_id == 2 and "ID 2 failed" in message and "corrupt" in message
    # a corrupted servo still hears the torque-off and acknowledges it (with a broken reply):
    # whatever was confirmed, the message says exactly which servos may still hold torque
    held = bus.torque_maybe_on()
    assert ("may still hold torque" in message) == bool(held)
    assert all(not emulated.servo(i).torque_enabled for i in (1, 3, 4))


def test_every_servo_silent_says_all_may_still_hold_torque() -> None:
    emulated, bus, _ = timed_bench(IDS, latency_s=0.001, retries=2)

    def silence(t: float, commanded: np.ndarray, state: object) -> None:
        for servo in emulated.servos:
            servo.faults.silent = -1

    with pytest.raises(CommError) as info, bus:
        play(bus, _wave(4), PlayOptions(duration=5.0, ramp_speed=50.0, reads_per_tick=1, on_tick=silence))
    message = str(info.value)
    assert f"after {MAX_FAILED_READS + 1} failed ticks in a row" in message
    assert message.startswith("servos 1, 2, 3, 4 may still hold torque") and "switch their power off" in message
    assert info.value.exit_code == 3


def test_a_clean_end_says_nothing_about_torque_and_a_failed_release_names_the_servos() -> None:
    emulated, bus, _ = timed_bench([1, 2], latency_s=0.001, retries=2)
    with bus:
        log = play(bus, _wave(2), PlayOptions(duration=0.5, ramp_speed=50.0))
    assert log.completed and bus.torque_maybe_on() == ()
    assert all(s.get("torque_limit") == s.model.torque_default for s in emulated.servos)  # no fade at a clean end

    emulated, bus, _ = timed_bench([1, 2], latency_s=0.001, retries=2)
    seen: list[float] = []

    def last_tick_silences_2(t: float, commanded: np.ndarray, state: object) -> None:
        seen.append(t)
        if len(seen) == 25:
            emulated.servo(2).faults.silent = -1

    with pytest.raises(CommError) as info, bus:
        play(bus, _wave(2), PlayOptions(duration=0.5, ramp_speed=50.0, on_tick=last_tick_silences_2))
    assert "could not release torque" in str(info.value) and "servo 2 may still hold torque" in str(info.value)


def test_measured_angles_are_stamped_when_read_and_a_retry_gets_the_retrys_time() -> None:
    """Protocol 1.0 reads servo after servo: each stamp is when its instruction went out, so
    later servos are stamped later; a read that needed a second try is stamped with it."""
    emulated, bus, _ = timed_bench([1, 2, 3], latency_s=0.002, retries=3)
    stamps: list[np.ndarray] = []
    once = {"done": False}

    def tick(t: float, commanded: np.ndarray, state: object) -> None:
        stamps.append(np.asarray(state.sampled, dtype=float))  # type: ignore[attr-defined]
        if len(stamps) == 10 and not once["done"]:
            emulated.servo(2).faults.silent = 1  # the next read of servo 2 needs a second try
            once["done"] = True

    with bus:
        log = play(bus, _wave(3), PlayOptions(duration=0.6, control_rate_hz=20.0, ramp_speed=50.0, on_tick=tick))
    assert log.sampled is not None and log.sent is not None
    assert np.array_equal(np.vstack(stamps), log.sampled)  # on_tick sees the log's stamps, in wave time
    ok = ~log.failed if log.failed is not None else np.ones(len(log.times), bool)
    s = log.sampled[ok]
    assert (s[:, 0] > log.sent[ok]).all() and (np.diff(s, axis=1) > 0).all()  # read after the goals, in order
    normal = np.median(s[:, 2] - s[:, 1])
    # tick 11: servo 2's first try timed out; it is stamped with the retry that answered,
    # a timeout after servo 1, and servo 3 follows it as usual
    assert log.sampled[10, 1] - log.sampled[10, 0] > normal + 0.002
    assert log.sampled[10, 2] - log.sampled[10, 1] == pytest.approx(normal, abs=1e-4)


def test_the_printed_ramp_time_is_the_ramp_alone_not_the_set_up() -> None:
    """A slow set-up (a long reply window, a retry per servo) must not count as ramp time."""
    emulated, bus, clock = timed_bench([1, 2], latency_s=0.001)
    for servo in emulated.servos:
        servo.faults.silent = 1  # each servo misses its first instruction of the set-up: a retry
    with bus:
        opened = clock()
        log = play(bus, WaveController(np.array([[0.0, 2.0, 0.0, 0.6]] * 2)), PlayOptions(duration=0.1, ramp_speed=1.0))
        total = clock() - opened
    # 0.6 rad at 1 rad/s: 0.6 s of ramp (whole 20 ms periods), whatever the set-up took
    assert log.ramp_duration == pytest.approx(0.6, abs=0.021)
    assert total > log.ramp_duration + 0.1 + 0.01  # the set-up did take time


def test_the_loop_object_runs_its_phases_through_start_update_stop() -> None:
    emulated, bus, _ = timed_bench([1], latency_s=0.001)
    loop = ControlLoop(bus, WaveController(np.array([[0.0, 2.0, 0.0, 0.4]])), PlayOptions(duration=0.2))
    with bus:
        loop.start()
        phases = [loop.phase]
        while loop.update(loop.now(), loop.period):
            phases.append(loop.phase)
        loop.stop()
    assert phases[0] == "ramp" and "wave" in phases and loop.phase == "stopped"
    assert loop.completed and loop.log().commanded.shape == (10, 1)
    assert not emulated.servo(1).torque_enabled


def test_an_error_ending_fades_the_torque_and_gives_the_limit_back_once_torque_is_off() -> None:
    emulated, bus, _ = timed_bench([1, 2], latency_s=0.001)

    def explode(t: float, commanded: np.ndarray, state: object) -> None:
        raise ValueError("logger broke")

    with pytest.raises(ValueError, match="logger broke"), bus:
        play(bus, _wave(2), PlayOptions(duration=1.0, ramp_speed=50.0, on_tick=explode))
    assert bus.torque_maybe_on() == () and not any(s.torque_enabled for s in emulated.servos)
    assert all(s.get("torque_limit") == 1023 for s in emulated.servos)  # the next play is not limp
