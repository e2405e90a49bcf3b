"""Timestep convergence (issue: "show in a test that the fitness of a few reference robots
changes by less than 5 % when the timestep is halved"). The reference robots really
locomote (> 0.2 m in 20 s) by rocking/undulating on their edges. Robots that move only by
stick-slip of flat feet are much less converged; docs/simulation.md gives the numbers."""

from __future__ import annotations

import pytest

from modbot.genome.tree import Genome, rect, servo
from modbot.simulation.evaluate import EvalSettings, evaluate
from modbot.simulation.physics import default_physics

REFERENCE = {
    # three pitching joints in a travelling wave
    "snake": lambda: rect(
        **{
            "+x": servo(
                (1.0, 2.0, 0, 0),
                orientation=1,
                **{"+x": servo((1.0, 2.0, 1.5, 0), orientation=1, **{"+x": servo((1.0, 2.0, 3.0, 0), orientation=1)})},
            )
        }
    ),
    # two pitching legs with a cube foot each, a quarter period apart
    "two-legged walker": lambda: rect(
        **{
            "+x": servo((1.2, 1.5, 0, 0), orientation=1, **{"+x": rect()}),
            "-x": servo((1.2, 1.5, 1.57, 0), orientation=1, **{"+x": rect()}),
        }
    ),
    # two pitching joints dragging a cube tail
    "inchworm": lambda: rect(
        **{
            "+x": servo(
                (1.0, 2.0, 0, 0), orientation=1, **{"+x": servo((1.0, 2.0, 1.57, 0), orientation=1, **{"+x": rect()})}
            )
        }
    ),
    # pitch - yaw - pitch: mixed joint axes
    "sidewinder": lambda: rect(
        **{
            "+x": servo(
                (1.0, 2.0, 0, 0),
                orientation=1,
                **{
                    "+x": servo((1.0, 2.0, 1.57, 0), orientation=0, **{"+x": servo((1.0, 2.0, 3.14, 0), orientation=1)})
                },
            )
        }
    ),
}


@pytest.mark.parametrize("name", sorted(REFERENCE))
def test_fitness_converged_when_timestep_is_halved(name: str) -> None:
    genome = Genome(REFERENCE[name]())
    base = default_physics()
    assert base.timestep == 0.005
    coarse = evaluate(genome, EvalSettings(physics=base))
    fine = evaluate(genome, EvalSettings(physics=base.with_timestep(base.timestep / 2)))
    assert coarse.valid and fine.valid, (coarse.reason, fine.reason)
    assert coarse.fitness > 0.2 and fine.fitness > 0.2  # it really locomotes
    assert abs(coarse.fitness - fine.fitness) < 0.05 * fine.fitness, (coarse.fitness, fine.fitness)
