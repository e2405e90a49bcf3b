"""The CMA-ES proposer of `modbot tune`: inside its bounds, reproducible, resumable (issue 22)."""

from __future__ import annotations

import numpy as np
import pytest

from modbot.control.wave import PARAM_NAMES, param_bounds
from modbot.errors import ModbotError
from modbot.tuning.search import Bounds, Proposer, ResumeMismatch, wave_bounds

START = np.array([[0.9, 1.2, 0.5, 0.2], [-0.4, 0.6, -1.0, -0.3], [1.5, 1.9, 6.0, 1.5]])
LIMITS = [(-1.0, 1.2), (-1.57, 1.57), (-0.6, 0.3)]


def _distance(params: np.ndarray) -> float:
    """A smooth made-up landscape with its top away from the start."""
    target = np.array([0.5, 1.0, 0.0, 0.0])
    return float(np.exp(-np.sum((params - target) ** 2) / 4.0))


def _run(seed: int, n: int, bounds: Bounds) -> list[np.ndarray]:
    proposer = Proposer(bounds, START, seed)
    out = []
    for _ in range(n):
        _, p = proposer.next()
        out.append(p)
        np.random.seed(12345)  # whatever else the process draws from numpy's generator ...
        np.random.rand(7)
        proposer.record(_distance(p))
    return out


def test_bounds_are_the_genome_ranges_narrowed_by_the_joint_limits() -> None:
    bounds = wave_bounds(LIMITS)
    low, high = param_bounds()
    a, f, ph, o = (PARAM_NAMES.index(n) for n in ("amplitude", "frequency", "phase", "offset"))
    assert np.all(bounds.low >= low) and np.all(bounds.high <= high)
    for j, (lo, hi) in enumerate(LIMITS):
        assert bounds.low[j, o] == pytest.approx(max(lo, -1.57)) and bounds.high[j, o] == pytest.approx(min(hi, 1.57))
        assert bounds.high[j, a] == pytest.approx(min(1.57, (hi - lo) / 2)) and bounds.low[j, a] == -bounds.high[j, a]
        assert (bounds.low[j, f], bounds.high[j, f]) == (low[f], high[f])
        assert (bounds.low[j, ph], bounds.high[j, ph]) == (low[ph], high[ph])
    with pytest.raises(ModbotError, match="not an increasing pair"):
        wave_bounds([(0.5, 0.5)])
    with pytest.raises(ModbotError, match="no offset"):
        wave_bounds([(2.0, 3.0)])


def test_proposals_stay_inside_the_bounds_even_from_a_start_outside_them() -> None:
    bounds = wave_bounds(LIMITS)
    assert not bounds.contains(START)  # joint 3's amplitude and offset are past its limits
    proposals = _run(0, 60, bounds)
    assert all(bounds.contains(p) for p in proposals)
    stacked = np.stack(proposals)
    near_top = stacked >= bounds.high - 0.05 * (bounds.high - bounds.low)
    assert near_top[:, 2, 0].any() and near_top[:, 2, 3].any()  # joint 3 starts clipped to its edge and stays near
    assert np.ptp(stacked, axis=0).min() > 0  # ... and moves every parameter


def test_the_same_seed_gives_the_same_proposals_another_seed_others() -> None:
    bounds = wave_bounds(LIMITS)
    first, again, other = _run(4, 25, bounds), _run(4, 25, bounds), _run(5, 25, bounds)
    assert all(np.array_equal(a, b) for a, b in zip(first, again))
    assert not np.allclose(first[0], other[0])


def test_a_replayed_tune_proposes_what_an_uninterrupted_one_does() -> None:
    bounds = wave_bounds(LIMITS)
    whole = Proposer(bounds, START, 9)
    stored = []
    for _ in range(17):  # past two generations' tells (popsize 12 for 12 parameters? whatever it is)
        _, p = whole.next()
        stored.append((p, _distance(p)))
        whole.record(_distance(p))
    resumed = Proposer(bounds, START, 9)
    resumed.replay(stored[:11])
    for p, d in stored[11:]:
        _, q = resumed.next()
        assert np.array_equal(p, q)
        resumed.record(d)
    assert np.array_equal(whole.next()[1], resumed.next()[1])
    edited = [(p.copy(), d) for p, d in stored]
    edited[5][0][0, 0] += 1e-3
    with pytest.raises(ResumeMismatch, match="trial 6 in the store"):
        Proposer(bounds, START, 9).replay(edited)
    with pytest.raises(ResumeMismatch):  # another seed does not continue this tune
        Proposer(bounds, START, 10).replay(stored)


def test_a_bad_seed_or_distance_is_refused() -> None:
    bounds = wave_bounds(LIMITS)
    with pytest.raises(ModbotError, match="seed"):
        Proposer(bounds, START, -1)
    proposer = Proposer(bounds, START, 1)
    proposer.next()
    with pytest.raises(ValueError, match="finite"):
        proposer.record(float("nan"))
