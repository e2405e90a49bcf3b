"""The viewer's per-step logic without a display: the evaluation's steps and fitness, the
window's phases, real-time pacing on a fake clock, pause and reset."""

from __future__ import annotations

import dataclasses

import mujoco
import numpy as np
import pytest

from helpers import VirtualClock
from modbot.control.wave import wave_setpoints
from modbot.genome.tree import Genome, rect, servo
from modbot.simulation.bench_start import BenchStart
from modbot.simulation.builder import build_model
from modbot.simulation.evaluate import EvalSettings, evaluate_phenotype
from modbot.simulation.phenotype import realise
from modbot.viewing.scene import decorate_spec
from modbot.viewing.stepping import (
    DONE,
    KEY_BACKSPACE,
    KEY_SPACE,
    MEASURING,
    WARMUP,
    LiveSession,
    RobotSim,
)

SHORT = EvalSettings(warmup=0.3, duration=0.7)


def walker() -> Genome:
    return Genome(
        rect(
            **{
                "+x": servo((1.2, 1.5, 0.0, 0.0), 1, **{"+x": rect()}),
                "-x": servo((1.2, 1.5, 1.57, 0.0), 1, **{"+x": rect()}),
            }
        )
    )


def sim(settings: EvalSettings = SHORT, decorate: bool = True) -> RobotSim:
    return RobotSim(build_model(realise(walker()), decorate=decorate_spec if decorate else None), settings)


@pytest.mark.parametrize("settings", [SHORT, EvalSettings(), dataclasses.replace(SHORT, start=BenchStart())])
def test_stepped_to_the_end_it_measures_the_evaluations_fitness(settings: EvalSettings) -> None:
    expected = evaluate_phenotype(realise(walker()), settings)
    assert expected.fitness is not None and expected.fitness > 0.01
    s = sim(settings)  # the decorated model (floor grid) simulates like the evaluation's
    s.step_to(s.end_step)
    status = s.status()
    assert status.phase == DONE and status.distance == pytest.approx(expected.fitness, rel=1e-9, abs=1e-12)


def test_the_controller_drives_the_actuators_at_each_steps_start_time() -> None:
    s = sim()
    params = realise(walker()).wave_params()
    for k in range(5):
        s.step()
        assert np.allclose(s.data.ctrl, wave_setpoints(params, k * s.dt))
    assert s.time == pytest.approx(5 * s.dt) and s.data.time == pytest.approx(s.time)


def test_the_window_goes_warm_up_measuring_done() -> None:
    s = sim()
    assert s.status().phase == WARMUP and s.status().distance is None
    assert "opens in 0.3 s" in s.status().lines()[1]
    s.step_to(s.start_step - 1)
    assert s.status().phase == WARMUP
    s.step()
    assert s.status().phase == MEASURING and s.status().distance == 0.0
    s.step_to(s.start_step + 40)
    moving = s.status()
    assert moving.phase == MEASURING and moving.distance is not None and moving.distance > 0
    assert "so far" in moving.lines()[1]
    s.step_to(s.end_step)
    done = s.status().distance
    s.step_to(s.end_step + 50)  # after the window the fitness stays what it was
    assert s.status().phase == DONE and s.status().distance == done
    assert f"fitness {done:.4f} m" in s.status().lines()[1]
    before, inside = s.path_split()
    assert len(before) >= 2 and len(inside) >= 2 and np.allclose(before[-1], inside[0])


def test_real_time_pacing_on_a_fake_clock(fake_clock: VirtualClock) -> None:
    s = sim()
    live = LiveSession(s, clock=fake_clock)
    fake_clock.advance(0.1)
    assert live.advance() == 20 and s.time == pytest.approx(0.1)  # dt = 5 ms
    fake_clock.advance(0.05)
    live.advance()
    assert s.time == pytest.approx(0.15)
    half = LiveSession(sim(), clock=fake_clock, speed=0.5)
    fake_clock.advance(0.2)
    half.advance()
    assert half.sim.time == pytest.approx(0.1)


def test_pause_takes_no_simulated_time_and_reset_goes_back_to_zero(fake_clock: VirtualClock) -> None:
    s = sim()
    live = LiveSession(s, clock=fake_clock)
    fake_clock.advance(0.1)
    live.advance()
    live.on_key(KEY_SPACE)
    live.advance()
    assert live.paused and "paused" in live.lines()[-1]
    fake_clock.advance(5.0)
    assert live.advance() == 0 and s.time == pytest.approx(0.1)
    live.on_key(KEY_SPACE)
    fake_clock.advance(0.05)
    live.advance()
    assert not live.paused and s.time == pytest.approx(0.15)  # resumed where it paused, no jump
    qpos0 = s.model.qpos0.copy()
    live.on_key(KEY_BACKSPACE)
    live.advance()
    assert s.steps == 0 and s.time == 0.0 and np.allclose(s.data.qpos, qpos0) and len(s.path) == 1
    fake_clock.advance(0.05)
    live.advance()
    assert s.time == pytest.approx(0.05)


def test_the_viewers_own_reset_is_noticed(fake_clock: VirtualClock) -> None:
    s = sim()
    live = LiveSession(s, clock=fake_clock)
    fake_clock.advance(0.5)
    live.advance()
    mujoco.mj_resetData(s.model, s.data)  # what the viewer's Backspace does to the data
    live.advance()
    assert s.steps == 0 and s.status().phase == WARMUP


def test_a_slow_frame_drops_the_backlog_instead_of_racing(fake_clock: VirtualClock) -> None:
    s = sim()
    live = LiveSession(s, clock=fake_clock, max_lag=0.25)
    fake_clock.advance(3.0)  # the window was dragged for 3 s
    live.advance()
    assert s.time == pytest.approx(0.25)
    fake_clock.advance(0.1)
    live.advance()
    assert s.time == pytest.approx(0.35)  # real time again from there


def test_speed_must_be_positive(fake_clock: VirtualClock) -> None:
    with pytest.raises(ValueError, match="speed"):
        LiveSession(sim(), clock=fake_clock, speed=0.0)
