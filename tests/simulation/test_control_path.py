"""The control path (issue 22): the paper's per-step setpoints are untouched (bitwise), a
hold at a bench's rate changes the setpoints only on its control instants, a dead time
shifts them, and a perturbation is the same rollout in any process."""

from __future__ import annotations

import dataclasses

import mujoco
import numpy as np
import pytest
from mujoco import rollout

from modbot.control.wave import wave_setpoints
from modbot.genome.tree import Genome, rect, servo
from modbot.search.reuse import canonical_settings
from modbot.simulation.builder import build_model
from modbot.simulation.control_path import ControlPath, Perturbation, control_sequence, limit_torque, slew
from modbot.simulation.evaluate import EvalSettings, evaluate, root_trajectory
from modbot.simulation.phenotype import realise
from modbot.simulation.physics import default_physics

DT = 0.005
PARAMS = np.array([[1.0, 2.0, 0.0, 0.1], [0.7, 3.1, 1.5, -0.2]])
TIMES = np.arange(800) * DT
SHORT = EvalSettings(warmup=0.5, duration=1.5)


def walker() -> Genome:
    return Genome(
        rect(
            **{
                "+x": servo((1.2, 1.5, 0, 0), orientation=1, **{"+x": rect()}),
                "-x": servo((1.2, 1.5, 1.57, 0), orientation=1, **{"+x": rect()}),
            }
        )
    )


def _old_trajectory(settings: EvalSettings) -> np.ndarray:
    """The rollout as evaluate did it before control paths existed (per-step setpoints)."""
    robot = build_model(realise(walker()), settings.resolved_physics())
    model, data = robot.model, mujoco.MjData(robot.model)
    nstep = int(round(settings.total / model.opt.timestep))
    mujoco.mj_forward(model, data)
    state0 = np.empty(mujoco.mj_stateSize(model, mujoco.mjtState.mjSTATE_FULLPHYSICS))
    mujoco.mj_getState(model, data, state0, mujoco.mjtState.mjSTATE_FULLPHYSICS)
    control = wave_setpoints(robot.phenotype.wave_params(), np.arange(nstep) * model.opt.timestep)[None]
    state = np.empty((1, nstep, state0.size))
    rollout.rollout(model, data, state0[None], control, nstep=nstep, state=state)
    return state[0, :, 1:4]


@pytest.mark.parametrize("path", [None, ControlPath()])
def test_the_per_step_default_is_bitwise_what_it_was(path: ControlPath | None) -> None:
    np.testing.assert_array_equal(control_sequence(PARAMS, TIMES, path), wave_setpoints(PARAMS, TIMES))
    settings = dataclasses.replace(SHORT, control=path)
    robot = build_model(realise(walker()), settings.resolved_physics())
    _, xyz, _ = root_trajectory(robot, settings)
    np.testing.assert_array_equal(xyz, _old_trajectory(settings))


def test_a_default_control_path_leaves_the_result_keys_as_they_were() -> None:
    text = canonical_settings(EvalSettings())
    assert "control" not in text and "perturbation" not in text
    assert canonical_settings(EvalSettings(control=ControlPath(50.0))) != text


def test_a_50_hz_hold_changes_setpoints_only_at_20_ms_boundaries() -> None:
    held = control_sequence(PARAMS, TIMES, ControlPath(50.0))
    changes = np.flatnonzero(np.any(np.diff(held, axis=0) != 0, axis=1)) + 1
    assert changes.size > 0 and np.all(changes % 4 == 0)  # 20 ms = 4 steps of 5 ms
    on = np.arange(0, TIMES.size, 4)
    np.testing.assert_allclose(held[on], wave_setpoints(PARAMS, TIMES[on]), rtol=0, atol=1e-12)
    np.testing.assert_array_equal(held[1::4], held[0::4][: held[1::4].shape[0]])


def test_a_dead_time_shifts_the_setpoints() -> None:
    late = control_sequence(PARAMS, TIMES, ControlPath(None, 0.02))
    np.testing.assert_allclose(late[4:], wave_setpoints(PARAMS, TIMES[:-4]), rtol=0, atol=1e-12)
    np.testing.assert_array_equal(late[:4], np.repeat(wave_setpoints(PARAMS, 0.0)[None], 4, axis=0))
    both = control_sequence(PARAMS, TIMES, ControlPath(50.0, 0.02))
    np.testing.assert_allclose(both[4:], control_sequence(PARAMS, TIMES, ControlPath(50.0))[:-4], atol=1e-12)


def test_the_bench_path_changes_a_walkers_fitness() -> None:
    nominal = evaluate(walker(), SHORT)
    bench = evaluate(walker(), dataclasses.replace(SHORT, control=ControlPath(10.0, 0.1)))
    assert nominal.valid and bench.valid
    assert bench.fitness != nominal.fitness


def test_a_perturbation_is_seeded_and_changes_the_world() -> None:
    noisy = Perturbation(noise_rad=0.005, noise_seed=3)
    a = control_sequence(PARAMS, TIMES, ControlPath(50.0), noisy)
    b = control_sequence(PARAMS, TIMES, ControlPath(50.0), noisy)
    c = control_sequence(PARAMS, TIMES, ControlPath(50.0), dataclasses.replace(noisy, noise_seed=4))
    np.testing.assert_array_equal(a, b)
    assert not np.array_equal(a, c)
    held = np.flatnonzero(np.any(np.diff(a, axis=0) != 0, axis=1)) + 1
    assert np.all(held % 4 == 0)  # the noise is drawn per control update, held with it
    robot = build_model(realise(walker()), default_physics())
    mass, friction = robot.model.body_mass.sum(), robot.model.geom_friction[:, 0].copy()
    Perturbation(friction=1.25, mass=1.1).apply(robot.model)
    assert robot.model.body_mass.sum() == pytest.approx(1.1 * mass)
    np.testing.assert_allclose(robot.model.geom_friction[:, 0], 1.25 * friction)


def test_a_speed_limit_slews_the_setpoints_from_the_start_pose() -> None:
    free = control_sequence(PARAMS, TIMES, ControlPath(50.0))
    limited = control_sequence(PARAMS, TIMES, ControlPath(50.0, speed_limit=2.0))
    steps = np.abs(np.diff(limited, axis=0))
    assert steps.max() <= 2.0 * DT + 1e-12 and np.abs(np.diff(free, axis=0)).max() > 2.0 * DT
    np.testing.assert_array_equal(limited[0], free[0])
    # each step moves toward that step's goal by the limit, or reaches it
    reached = np.isclose(limited[1:], free[1:], atol=1e-12)
    full = np.isclose(steps, 2.0 * DT, atol=1e-12)
    assert np.all(reached | full)
    assert np.all(np.sign(limited[1:] - limited[:-1])[~reached] == np.sign(free[1:] - limited[:-1])[~reached])
    slow = np.array([[0.0], [0.001], [0.002]])
    assert slew(slow, 2.0, DT) is slow  # goals that never move faster come back as they are


def test_a_torque_limit_scales_the_force_range_and_changes_the_fitness() -> None:
    robot = build_model(realise(walker()), default_physics())
    before = robot.model.actuator_forcerange.copy()
    limit_torque(robot.model, 0.5)
    np.testing.assert_allclose(robot.model.actuator_forcerange, 0.5 * before)
    limit_torque(robot.model, None)
    np.testing.assert_allclose(robot.model.actuator_forcerange, 0.5 * before)
    nominal = evaluate(walker(), SHORT)
    weak = evaluate(walker(), dataclasses.replace(SHORT, control=ControlPath(torque_limit=0.2)))
    capped = evaluate(walker(), dataclasses.replace(SHORT, control=ControlPath(speed_limit=0.5)))
    assert nominal.valid and weak.valid and capped.valid
    assert weak.fitness != nominal.fitness and capped.fitness != nominal.fitness


def test_the_register_limits_enter_the_result_keys_only_when_set() -> None:
    assert not ControlPath(torque_limit=0.8).per_step and ControlPath().per_step
    plain = canonical_settings(EvalSettings(control=ControlPath(50.0, 0.02)))
    assert "speed_limit" not in plain and "torque_limit" not in plain  # stored runs keep their keys
    limited = canonical_settings(EvalSettings(control=ControlPath(50.0, 0.02, 6.0, 0.8)))
    assert limited != plain and '"speed_limit":6.0' in limited
    assert ControlPath(44.6, 0.0179, 6.0, 0.8).describe() == "44.6 Hz, 17.9 ms late, speed 6 rad/s, torque x0.8"


@pytest.mark.parametrize(
    "bad",
    [
        lambda: ControlPath(speed_limit=0.0),
        lambda: ControlPath(speed_limit=float("inf")),
        lambda: ControlPath(torque_limit=1.5),
        lambda: ControlPath(torque_limit=0.0),
        lambda: ControlPath(0.0),
        lambda: ControlPath(float("nan")),
        lambda: ControlPath(50.0, -0.001),
        lambda: ControlPath(50.0, 1.5),
        lambda: Perturbation(friction=0.0),
        lambda: Perturbation(noise_rad=float("inf")),
    ],
)
def test_a_bad_control_path_or_perturbation_is_refused(bad: object) -> None:
    with pytest.raises(ValueError):
        bad()  # type: ignore[operator]
