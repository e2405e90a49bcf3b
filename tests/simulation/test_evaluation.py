"""Fitness evaluation (paper §III-A, Table III): a jointless robot stays put, a hand-built snake walks,
evaluation is deterministic, 1,000 random robots simulate without crashing, and an
unstable simulation gives an invalid result with a reason instead of an exception."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

from modbot.genome.operators import random_genome
from modbot.genome.tree import Genome, rect, servo
from modbot.simulation.builder import build_model
from modbot.simulation.evaluate import (
    EvalSettings,
    EvaluationResult,
    evaluate,
    evaluate_phenotype,
    fitness_from_trajectory,
    root_trajectory,
)
from modbot.simulation.phenotype import realise
from modbot.simulation.physics import default_physics


def snake() -> Genome:
    return Genome(
        rect(
            **{
                "+x": servo(
                    (1.0, 2.0, 0, 0),
                    orientation=1,
                    **{
                        "+x": servo(
                            (1.0, 2.0, 1.5, 0), orientation=1, **{"+x": servo((1.0, 2.0, 3.0, 0), orientation=1)}
                        )
                    },
                )
            }
        )
    )


def test_robot_without_joints_stays_put() -> None:
    g = Genome(rect(**{"+x": rect(), "-y": rect(**{"+x": rect()}), "+z": rect()}))
    r = evaluate(g)
    assert r.valid, r.reason
    assert (r.m, r.j, r.size) == (5, 0, 5)
    assert r.fitness < 1e-3


def test_lone_root_stays_put() -> None:
    r = evaluate(Genome(rect()))
    assert r.valid and r.fitness < 1e-3 and (r.m, r.j) == (1, 0)


def test_snake_walks() -> None:
    r = evaluate(snake())
    assert r.valid, r.reason
    assert (r.m, r.j, r.size) == (1, 3, 4)
    assert r.fitness > 0.1
    assert r.fitness == pytest.approx(1.56, rel=0.05)  # reference value at dt = 5 ms


def test_switched_off_snake_does_not_walk() -> None:
    """Same body, zero amplitude and offset: it must not move — motion comes from the waves."""
    still = Genome(
        rect(
            **{
                "+x": servo(
                    (0.0, 2.0, 0, 0),
                    orientation=1,
                    **{
                        "+x": servo(
                            (0.0, 2.0, 1.5, 0), orientation=1, **{"+x": servo((0.0, 2.0, 3.0, 0), orientation=1)}
                        )
                    },
                )
            }
        )
    )
    r = evaluate(still)
    assert r.valid and r.fitness < 1e-3


def test_fitness_counts_only_after_the_warmup() -> None:
    """Fitness is |xy(22 s) - xy(2 s)|, taken from the root trajectory."""
    robot = build_model(realise(snake()))
    settings = EvalSettings()
    times, xyz, warned = root_trajectory(robot, settings)
    assert not warned
    assert times.size == round(22.0 / 0.005)
    assert times[-1] == pytest.approx(22.0) and times[0] == pytest.approx(0.005)
    k2 = int(np.argmin(np.abs(times - 2.0)))
    expected = float(np.linalg.norm(xyz[-1, :2] - xyz[k2, :2]))
    assert fitness_from_trajectory(times, xyz, settings) == pytest.approx(expected, abs=1e-12)
    assert evaluate(snake()).fitness == pytest.approx(expected, abs=1e-12)
    from_origin = float(np.linalg.norm(xyz[-1, :2]))
    assert abs(from_origin - expected) > 1e-3  # the warm-up really is excluded
    np.testing.assert_allclose(xyz[0], [0, 0, 0.0325], atol=2e-3)


def test_evaluation_is_deterministic() -> None:
    a, b = evaluate(snake()), evaluate(snake())
    assert a == b
    assert np.float64(a.fitness).tobytes() == np.float64(b.fitness).tobytes()
    robot = build_model(realise(snake()))
    _, x1, _ = root_trajectory(robot, EvalSettings())
    _, x2, _ = root_trajectory(build_model(realise(snake())), EvalSettings())
    assert x1.tobytes() == x2.tobytes()


def test_evaluation_does_not_touch_the_genome() -> None:
    g = snake()
    before = [(p, n.type, n.orientation, None if n.wave is None else n.wave.tolist()) for p, n, _ in g.walk()]
    evaluate(g)
    assert [(p, n.type, n.orientation, None if n.wave is None else n.wave.tolist()) for p, n, _ in g.walk()] == before


CHUNKS = 4


@pytest.mark.parametrize("chunk", range(CHUNKS))
def test_a_thousand_random_robots_simulate(chunk: int) -> None:
    """1,000 random genomes (seeds 0..999, in 4 chunks for -n) are realised, built and
    simulated with a SHORT evaluation, EvalSettings(warmup=0.1, duration=0.2), to keep the
    test fast: building and the first steps (contacts, joint limits) are where a model
    would crash. None may raise; each gives a result, invalid ones with a reason."""
    short = EvalSettings(warmup=0.1, duration=0.2)
    for seed in range(chunk, 1000, CHUNKS):
        g = random_genome(np.random.default_rng(seed))
        r = evaluate(g, short)
        assert isinstance(r, EvaluationResult)
        assert r.valid or r.reason, seed
        assert r.m >= 1 and r.m + r.j == r.size <= 20
        if r.valid:
            assert np.isfinite(r.fitness) and r.fitness >= 0


def test_twenty_random_robots_at_full_length() -> None:
    valid = 0
    for seed in range(20):
        g = random_genome(np.random.default_rng(seed))
        r = evaluate(g)
        assert r.valid or r.reason
        if r.valid:
            valid += 1
            assert 0 <= r.fitness < 20 * 5.0  # never faster than the instability speed bound
    assert valid >= 18


@pytest.mark.parametrize("dt", [0.2, 0.05])
def test_huge_timestep_gives_an_invalid_result_not_an_exception(dt: float) -> None:
    settings = EvalSettings(physics=default_physics().with_timestep(dt))
    r = evaluate(snake(), settings)
    assert not r.valid and r.fitness is None
    assert "unstable" in r.reason
    assert (r.m, r.j, r.size) == (1, 3, 4)  # descriptors are still reported


def test_speed_rule_flags_a_robot_that_is_too_fast() -> None:
    """With a (silly) 1 cm/s speed limit the walking snake counts as unstable."""
    ph = dataclasses.replace(default_physics(), max_root_speed=0.01)
    r = evaluate(snake(), EvalSettings(physics=ph))
    assert not r.valid and "faster than 0.01 m/s" in r.reason


def test_height_rule_flags_a_robot_that_flies_off() -> None:
    ph = dataclasses.replace(default_physics(), max_root_height=0.01)
    r = evaluate(Genome(rect()), EvalSettings(physics=ph))
    assert not r.valid and "left the ground" in r.reason


def test_jump_rule_flags_a_teleporting_root() -> None:
    ph = dataclasses.replace(default_physics(), max_step_jump=1e-5)
    r = evaluate(snake(), EvalSettings(physics=ph))
    assert not r.valid and "jumped" in r.reason


def test_model_mujoco_rejects_gives_an_invalid_result() -> None:
    """A failure while building (here: an unknown integrator name) is caught, not raised."""
    ph = dataclasses.replace(default_physics(), integrator="nonsense")
    r = evaluate(snake(), EvalSettings(physics=ph))
    assert not r.valid and r.reason.startswith("simulation failed")


def test_evaluate_phenotype_matches_evaluate() -> None:
    g = snake()
    assert evaluate_phenotype(realise(g), EvalSettings(warmup=0.5, duration=1.0)) == evaluate(
        g, EvalSettings(warmup=0.5, duration=1.0)
    )
