"""The simulated servo as one record (issue 12): the shipped one is modules.yaml's and gives
exactly the robots it always gave; another record changes every joint the same way; the
one-servo bench behaves as physics says; goal logs replay on the physics grid."""

from __future__ import annotations

import dataclasses

import mujoco
import numpy as np
import pytest

from modbot.genome import Genome, rect, servo
from modbot.genome.library import SERVO, load_library
from modbot.simulation.builder import build_model
from modbot.simulation.evaluate import EvalSettings, evaluate_phenotype
from modbot.simulation.phenotype import realise
from modbot.simulation.replay import goal_controls, sample
from modbot.simulation.servo import ACTUATOR_KEYS, ServoParams, history_samples, shipped_servo
from modbot.simulation.servo_bench import Load, bench_model, simulate_bench

SLOW = ServoParams(
    model="AX-18A",
    stall_torque=1.2,
    no_load_speed=3.0,
    compliance_slope=0.3,
    armature=0.004,
    frictionloss=0.02,
    delay=0.03,
)


def two_joint_robot() -> Genome:
    return Genome(rect(**{"+x": servo((0.5, 1.5, 0.0, 0.0), 0), "-x": servo((0.5, 1.5, 1.0, 0.0), 0)}))


def test_the_shipped_servo_is_the_actuator_entry_of_modules_yaml() -> None:
    entry = load_library()[SERVO].actuator
    assert entry is not None and tuple(entry) == ACTUATOR_KEYS
    shipped = shipped_servo()
    assert shipped.to_dict() == entry
    assert shipped.kp == pytest.approx(1.8 / 0.162, rel=0.01) and shipped.damping == pytest.approx(0.18)
    assert ServoParams.from_dict({k: v for k, v in entry.items() if k not in ("frictionloss", "delay")}) == shipped
    with pytest.raises(ValueError, match="positive"):
        dataclasses.replace(shipped, armature=0.0)
    with pytest.raises(ValueError, match=">= 0"):
        dataclasses.replace(shipped, delay=float("nan"))


def test_no_servo_given_is_the_shipped_servo_and_another_one_changes_every_joint() -> None:
    phenotype = realise(two_joint_robot())
    default = build_model(phenotype).model
    shipped = build_model(phenotype, servo=shipped_servo()).model
    for field in ("actuator_gainprm", "actuator_biasprm", "actuator_forcerange", "dof_damping", "dof_armature"):
        assert np.array_equal(getattr(default, field), getattr(shipped, field)), field
    assert default.nu == 2 and np.all(default.actuator_history[:, 0] == 0)  # no delay: no history
    slow = build_model(phenotype, servo=SLOW).model
    dofs = slow.jnt_dofadr[slow.actuator_trnid[:, 0]]
    assert np.allclose(slow.actuator_gainprm[:, 0], SLOW.kp) and np.allclose(slow.actuator_biasprm[:, 1], -SLOW.kp)
    assert np.allclose(slow.actuator_forcerange, [[-1.2, 1.2]] * 2)
    assert np.allclose(slow.dof_damping[dofs], 0.4) and np.allclose(slow.dof_armature[dofs], 0.004)
    assert np.allclose(slow.dof_frictionloss[dofs], 0.02)
    assert np.allclose(slow.actuator_delay, 0.03) and np.all(
        slow.actuator_history[:, 0] == history_samples(0.03, 0.005)
    )


def test_an_evaluation_with_the_shipped_servo_is_the_evaluation_and_another_servo_walks_differently() -> None:
    phenotype = realise(two_joint_robot())
    short = EvalSettings(warmup=0.5, duration=2.0)
    plain = evaluate_phenotype(phenotype, short)
    same = evaluate_phenotype(phenotype, dataclasses.replace(short, servo=shipped_servo()))
    slow = evaluate_phenotype(phenotype, dataclasses.replace(short, servo=SLOW))
    assert plain.valid and slow.valid and plain.fitness == same.fitness
    assert slow.fitness != pytest.approx(plain.fitness, rel=0.05)


# ---- the one-servo bench --------------------------------------------------------------------
def _hold(model: mujoco.MjModel, goal: float, seconds: float = 1.5, start: float | None = None) -> np.ndarray:
    t = np.arange(0.0, seconds, 0.02)
    return simulate_bench([model], t, np.full(t.size, goal), t, goal if start is None else start)[0]


def test_unloaded_gravity_does_not_act_and_a_load_arm_hangs_down_and_sags() -> None:
    weak = dataclasses.replace(shipped_servo(), stall_torque=0.5)
    held = _hold(bench_model(weak), 0.8)
    assert np.abs(held - 0.8).max() < 1e-6  # horn axis vertical: the goal holds exactly
    light, heavy = (_hold(bench_model(weak, Load(mass, 0.1)), 0.8) for mass in (0.1, 0.3))
    assert 0.8 - light[-1] > 0.005 and 0.8 - heavy[-1] > 2 * (0.8 - light[-1])  # the weight pulls it back
    hanging = _hold(bench_model(weak, Load(0.3, 0.1)), 0.0)
    assert np.abs(hanging).max() < 1e-6  # at 0 the arm hangs straight down: nothing to hold
    other_side = _hold(bench_model(weak, Load(0.3, 0.1)), -0.8)
    assert other_side[-1] + 0.8 == pytest.approx(0.8 - heavy[-1], abs=1e-3)  # back toward 0 either way


def test_the_top_speed_is_the_no_load_speed_and_a_delay_shifts_the_response() -> None:
    t = np.arange(0.0, 1.5, 0.005)
    goals = np.where(t < 0.1, -1.2, 1.2)
    for speed in (10.0, 3.0):
        model = bench_model(dataclasses.replace(shipped_servo(), no_load_speed=speed))
        angle = simulate_bench([model], t, goals, t, -1.2)[0]
        top = np.abs(np.diff(angle) / 0.005).max()
        assert 0.85 * speed < top <= 1.01 * speed
    delayed = dataclasses.replace(shipped_servo(), no_load_speed=3.0, delay=0.05)
    plain = dataclasses.replace(delayed, delay=0.0)
    both = [bench_model(p, max_delay=0.15) for p in (plain, delayed)]
    a, b = simulate_bench(both, t, goals, t, -1.2)  # one batch, one size
    shift = 10  # 0.05 s of 5 ms samples
    assert np.abs(b[shift:] - a[:-shift]).max() < 0.02 and np.abs(b - a).max() > 0.1
    alone = simulate_bench([both[1]], t, goals, t, -1.2)[0]
    assert np.array_equal(alone, b)  # the batch simulates each model as on its own


def test_a_delay_acts_from_one_physics_step_up_and_is_smooth_above_it() -> None:
    """What the fit's two branches rely on (calibration/fit.py): above 0 and up to a
    timestep a delay is one step; from there on it interpolates between steps."""
    t = np.arange(0.0, 1.0, 0.005)
    goals = 0.5 * np.sin(2 * np.pi * t)

    def run(delay: float) -> np.ndarray:
        servo = dataclasses.replace(shipped_servo(), no_load_speed=3.0, delay=delay)
        return simulate_bench([bench_model(servo, max_delay=0.15)], t, goals, t, 0.0)[0]

    none, tiny, one, half_more, two = (run(d) for d in (0.0, 1e-6, 0.005, 0.0075, 0.01))
    assert np.array_equal(none, run(0.0)) and np.abs(tiny - none).max() > 1e-3
    assert np.array_equal(tiny, one)
    assert np.allclose(half_more, (one + two) / 2, atol=2e-4) and np.abs(two - one).max() > 1e-3


def test_goal_controls_hold_each_goal_from_the_step_it_was_sent_in_and_samples_interpolate() -> None:
    sent = np.array([0.0, 0.012, 0.02])
    controls = goal_controls(sent, np.array([1.0, 2.0, 3.0]), 0.005, 0.03)
    assert controls.shape == (6, 1)
    assert controls[:, 0].tolist() == [1.0, 1.0, 1.0, 2.0, 3.0, 3.0]  # 0.015 s: 2 sent at 0.012; 0.02: 3
    late = goal_controls(np.array([0.011]), np.array([5.0]), 0.005, 0.02)
    assert late[:, 0].tolist() == [5.0] * 4  # before its first goal the play holds it (the start pose)
    trajectory = np.array([[0.0, 1.0, 4.0]])
    assert sample(trajectory, 0.5, np.array([0.25, 0.75, 1.0])).tolist() == [[0.5, 2.5, 4.0]]
