"""The bench excitation: holds, steps and chirps that stay inside the joint's limits and the
configured speed limit, start and end at rest at the centre, and last what was asked."""

from __future__ import annotations

import numpy as np
import pytest

from modbot.calibration.excitation import MARGIN, MIN_SECONDS, excitation


@pytest.mark.parametrize(
    "limits,speed,seconds", [((-1.57, 1.57), 4.0, 30.0), ((-0.4, 1.0), 1.5, 12.0), ((-1.0, 1.0), 6.0, MIN_SECONDS)]
)
def test_the_excitation_stays_inside_the_limits_and_the_speed_limit(
    limits: tuple[float, float], speed: float, seconds: float
) -> None:
    motion = excitation(limits, speed, seconds)
    assert motion.duration == pytest.approx(seconds)
    t = np.arange(0.0, motion.duration, 0.001)
    goals = motion.setpoints(t)[:, 0]
    lo, hi = limits
    centre, free = (lo + hi) / 2, MARGIN * (hi - lo) / 2
    assert goals.min() >= lo + free - 1e-9 and goals.max() <= hi - free + 1e-9
    # it uses most of the range (the big steps), both ways
    assert goals.max() - centre > 0.8 * (hi - free - centre) and centre - goals.min() > 0.8 * (centre - lo - free)
    # the chirps: a moving goal never faster than the speed limit; everything else is a hold
    chirps = [s for s in motion.segments if s.amplitude > 0]
    assert len(chirps) == 2 and motion.max_speed() <= speed
    for s in chirps:
        inside = (t >= s.start) & (t < s.start + s.length)
        assert np.abs(np.diff(goals[inside]) / 0.001).max() <= speed
        end = s.at(np.array([s.start + s.length]))[0]
        assert end == pytest.approx(centre, abs=1e-6)  # whole cycles: no jump at its end
    holds = [s for s in motion.segments if s.amplitude == 0]
    assert len({round(s.level, 6) for s in holds}) >= 8  # steps of many sizes, both ways
    # at rest at the centre at both ends
    assert motion.start_pose() == pytest.approx([centre])
    assert motion.setpoints(motion.duration - 1e-6) == pytest.approx([centre])
    assert motion.n_joints == 1 and motion.setpoints(0.5).shape == (1,)


def test_bad_excitations_are_refused() -> None:
    with pytest.raises(ValueError, match="increasing"):
        excitation((1.0, -1.0), 2.0)
    with pytest.raises(ValueError, match="speed limit"):
        excitation((-1.0, 1.0), 0.0)
    with pytest.raises(ValueError, match="at least"):
        excitation((-1.0, 1.0), 2.0, MIN_SECONDS - 1)
    with pytest.raises(ValueError, match="finite"):
        excitation((-1.0, float("nan")), 2.0)
