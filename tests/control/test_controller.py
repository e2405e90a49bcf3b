"""The shared wave controller (paper §III-A, eq. 1): bounce-back on hand-picked values, setpoints
clamped to the joint range, vectorised shapes, and the closed form where not clamped."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from modbot.control.wave import (
    JOINT_LIMITS,
    PARAM_NAMES,
    PARAM_RANGES,
    WaveController,
    WaveParams,
    param_bounds,
    wave_setpoints,
)
from modbot.genome.operators import bounce_back


def reference_bounce(v: float, lo: float, hi: float) -> float:
    """The paper's bounce-back L(v) (§III-A, eq. 2), applied until the value is inside
    (a value more than one range out)."""
    while not lo <= v <= hi:
        v = lo + (lo - v) if v < lo else hi - (v - hi)
    return v


# ---------------------------------------------------------------- bounce-back


@pytest.mark.parametrize(
    ("v", "expected"),
    [
        (2.3, 1.7),  # max - (v - max)
        (0.1, 0.3),  # min + (min - v)
        (1.0, 1.0),  # inside: unchanged
        (0.2, 0.2),  # on the bounds: unchanged
        (2.0, 2.0),
        (4.5, 0.9),  # 2 - 2.5 = -0.5, then 0.2 + 0.7 = 0.9
        (-3.0, 0.6),  # 0.2 + 3.2 = 3.4, then 2 - 1.4 = 0.6
        (2.0 + 1e-9, 2.0 - 1e-9),
    ],
)
def test_bounce_back_hand_picked(v: float, expected: float) -> None:
    out = bounce_back(np.array(v), 0.2, 2.0)
    assert out == pytest.approx(expected, abs=1e-12)
    assert 0.2 <= float(out) <= 2.0


@pytest.mark.parametrize(
    ("v", "lo", "hi", "expected"),
    [
        (9.0, 0.0, 0.125, 0.0),  # 72 ranges out: 9 = 36 * 0.25, back on the low bound
        (9.1, 0.0, 0.125, 0.1),  # 9.1 - 9.0 = 0.1 past a fold on the low bound
        (-100.3, -1.0, 1.0, -0.3),  # 99.3 below the low bound: 49 folds of width 2, then 1.3 past
    ],
)
def test_bounce_back_far_outside_keeps_reflecting(v: float, lo: float, hi: float, expected: float) -> None:
    assert float(bounce_back(np.array(v), lo, hi)) == pytest.approx(expected, abs=1e-9)
    assert reference_bounce(v, lo, hi) == pytest.approx(expected, abs=1e-9)


def test_bounce_back_is_elementwise_with_per_parameter_bounds() -> None:
    low, high = param_bounds()
    v = np.array([1.8, 2.3, -7.0, -1.57])
    out = bounce_back(v, low, high)
    two_pi = 2 * math.pi
    expected = [1.57 - (1.8 - 1.57), 2.0 - 0.3, -two_pi + (-two_pi + 7.0), -1.57]
    assert out == pytest.approx(expected, abs=1e-12)
    assert v.tolist() == [1.8, 2.3, -7.0, -1.57]  # input untouched


def test_bounce_back_keeps_the_shape() -> None:
    v = np.full((3, 4), 5.0)
    out = bounce_back(v, *param_bounds())
    assert out.shape == (3, 4)
    assert (out >= param_bounds()[0]).all() and (out <= param_bounds()[1]).all()


@settings(max_examples=300, deadline=None)
@given(
    k=st.floats(min_value=-30.0, max_value=30.0),
    lo=st.floats(min_value=-5.0, max_value=5.0),
    width=st.floats(min_value=0.1, max_value=5.0),
)
def test_bounce_back_matches_the_formula(k: float, lo: float, width: float) -> None:
    """Up to 30 ranges out (a controller mutation has sigma <= 1 range, so this is ample)."""
    hi = lo + width
    v = lo + k * width
    out = float(bounce_back(np.array(v), lo, hi))
    assert lo <= out <= hi
    assert out == pytest.approx(reference_bounce(v, lo, hi), abs=1e-9)


# ---------------------------------------------------------------- setpoints


def test_parameter_ranges_are_table_iv() -> None:
    assert PARAM_NAMES == ("amplitude", "frequency", "phase", "offset")
    assert PARAM_RANGES["amplitude"] == (-1.57, 1.57)
    assert PARAM_RANGES["frequency"] == (0.2, 2.0)
    assert PARAM_RANGES["phase"] == pytest.approx((-2 * math.pi, 2 * math.pi))
    assert PARAM_RANGES["offset"] == (-1.57, 1.57)
    assert JOINT_LIMITS == (-1.57, 1.57)


def test_setpoints_are_clamped_to_the_joint_range() -> None:
    t = np.linspace(0.0, 40.0, 4001)
    theta = wave_setpoints(np.array([[1.57, 1.0, 0.0, 1.57], [1.57, 1.0, 0.0, -1.57]]), t)
    assert theta[:, 0].max() == 1.57 and theta[:, 0].min() == pytest.approx(0.0, abs=1e-5)
    assert theta[:, 1].min() == -1.57 and theta[:, 1].max() == pytest.approx(0.0, abs=1e-5)
    assert (np.abs(theta) <= 1.57).all()
    # half the time the first joint would be above 1.57: it sits exactly on the limit
    assert 0.4 < np.mean(theta[:, 0] == 1.57) < 0.6


def test_setpoint_shapes() -> None:
    params = np.array([[0.5, 1.0, 0.0, 0.0], [0.3, 2.0, 1.0, 0.2], [1.0, 0.2, -1.0, -0.1]])
    assert wave_setpoints(params, 0.5).shape == (3,)
    assert wave_setpoints(params, np.array([0.0, 0.5, 1.0, 1.5, 2.0])).shape == (5, 3)
    assert wave_setpoints(params[0], np.arange(7) * 0.1).shape == (7, 1)
    assert wave_setpoints(np.zeros((0, 4)), np.arange(7) * 0.1).shape == (7, 0)
    t = np.arange(50) * 0.01
    vec = wave_setpoints(params, t)
    for k, tk in enumerate(t):  # the vectorised call equals scalar calls
        np.testing.assert_array_equal(vec[k], wave_setpoints(params, float(tk)))


@settings(max_examples=200, deadline=None)
@given(seed=st.integers(0, 2**32 - 1), n=st.integers(1, 10))
def test_setpoints_equal_the_closed_form(seed: int, n: int) -> None:
    rng = np.random.default_rng(seed)
    params = np.array([WaveParams.random(rng).as_array() for _ in range(n)])
    t = rng.uniform(0.0, 30.0, size=64)
    theta = wave_setpoints(params, t)
    raw = np.array([[a * math.sin(w * tk + p) + o for a, w, p, o in params] for tk in t])
    assert (np.abs(theta) <= 1.57).all()
    # math.sin and numpy's sin may differ in the last bit, so compare with a tolerance
    np.testing.assert_allclose(theta, np.clip(raw, -1.57, 1.57), rtol=0, atol=1e-12)
    far = np.abs(raw) > 1.57 + 1e-9  # clearly clamped: exactly on the limit
    np.testing.assert_array_equal(theta[far], np.sign(raw[far]) * 1.57)


def test_hand_computed_values() -> None:
    p = np.array([[0.8, 1.2, 0.3, 0.1]])
    for t in (0.0, 0.25, 1.0, 7.5):
        assert wave_setpoints(p, t)[0] == pytest.approx(0.8 * math.sin(1.2 * t + 0.3) + 0.1, abs=1e-15)


def test_wave_controller_is_the_same_code() -> None:
    params = np.array([[0.5, 1.0, 0.0, 0.0], [1.5, 2.0, 1.0, 0.5]])
    ctrl = WaveController(params)
    t = np.arange(100) * 0.005
    assert ctrl.n_joints == 2
    np.testing.assert_array_equal(ctrl.setpoints(t), wave_setpoints(params, t))
    np.testing.assert_array_equal(ctrl.start_pose(), wave_setpoints(params, 0.0))
    assert (np.abs(ctrl.setpoints(t)) <= 1.57).all()


def test_wave_params_round_trip_and_random_in_range() -> None:
    w = WaveParams(0.5, 1.0, -0.2, 0.1)
    assert WaveParams.from_array(w.as_array()) == w
    rng = np.random.default_rng(0)
    low, high = param_bounds()
    draws = np.array([WaveParams.random(rng).as_array() for _ in range(500)])
    assert (draws >= low).all() and (draws <= high).all()
    assert (draws.min(axis=0) < low + 0.1 * (high - low)).all()
    assert (draws.max(axis=0) > high - 0.1 * (high - low)).all()
