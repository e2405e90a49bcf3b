"""The fitness window of a track (modbot.tracking.window) on made-up tracks with a known truth:
a distance only over the whole window, its ends interpolated or extrapolated within the
stated bound and never held, the path not inflated by the camera's jitter."""

from __future__ import annotations

import math

import numpy as np
import pytest

from modbot.tracking.window import END_GAP_S, smoothed_path, window_over


def _line(fps: float = 15.0, seconds: float = 22.0, speed: float = 0.05) -> tuple[np.ndarray, np.ndarray]:
    t = np.arange(0.0, seconds + 1e-9, 1.0 / fps)
    return t, np.column_stack([speed * t, 0.02 * t])


def test_a_whole_window_gives_the_distance() -> None:
    t, xy = _line()
    seen = np.ones(t.size, dtype=bool)
    w = window_over(t, xy, seen, 2.0, 22.0)
    assert w.distance_m == pytest.approx(math.hypot(0.05, 0.02) * 20.0, rel=1e-9)
    assert not w.cut_short and w.refused is None and w.extrapolated_s == (0.0, 0.0)


def test_a_track_that_ends_before_the_window_gives_none() -> None:
    """A video cut at half the window: no distance (the old rule measured up to the end)."""
    t, xy = _line(seconds=12.0)
    w = window_over(t, xy, np.ones(t.size, dtype=bool), 2.0, 22.0)
    assert w.distance_m is None and w.cut_short
    assert w.refused == "the track ends at 12.00 s, before the window's end at 22.00 s"
    assert "no distance over 2.00..22.00 s: the track ends at 12.00 s" in w.summary()


def test_a_track_over_before_the_window_begins_says_so_without_a_share() -> None:
    t, xy = _line(seconds=1.5)
    w = window_over(t, xy, np.ones(t.size, dtype=bool), 2.0, 22.0)
    assert w.distance_m is None and w.frames == 0
    assert w.summary().endswith("; no frame in the window") and "0 of 0" not in w.summary()


def test_a_missing_end_is_never_held() -> None:
    """The robot leaves the view in the window's last 2.7 s (15 % of the frames, under the 25 %
    allowed): no distance, where holding the last position gave 0.774 m for 0.900 m."""
    t, xy = _line()
    seen = t < 22.0 - 2.7
    w = window_over(t, xy, seen, 2.0, 22.0)
    assert w.miss_share < 0.25 and w.distance_m is None
    assert w.refused is not None and w.refused.startswith("the marker was not seen in the window's last 2.")


def test_a_missing_start_is_never_held() -> None:
    t, xy = _line()
    seen = t > 2.5
    w = window_over(t, xy, seen, 2.0, 22.0)
    assert w.distance_m is None and "within 0.3 s of the window's start" in str(w.refused)


def test_an_end_within_the_bound_is_extrapolated_and_said() -> None:
    """The last 0.2 s unseen: the end is extrapolated along the last half second's line
    (exact on a straight line) and the summary says by how much."""
    t, xy = _line()
    seen = t < 21.8 - 1e-9
    w = window_over(t, xy, seen, 2.0, 22.0)
    assert w.distance_m == pytest.approx(math.hypot(0.05, 0.02) * 20.0, rel=1e-6)
    assert 0.2 <= w.extrapolated_s[1] <= END_GAP_S and w.extrapolated_s[0] == 0.0
    assert "its end extrapolated over 0.2" in w.summary() and "(at most 0.3 s)" in w.summary()


def test_jitter_does_not_inflate_the_path() -> None:
    """A straight walk seen with 1 mm of jitter per axis: summed frame to frame the path grows
    by tens of per cent at 30 fps; binned it stays within 2 %, and the stated jitter floor
    covers what is left."""
    rng = np.random.default_rng(7)
    for fps in (15.0, 30.0):
        t, xy = _line(fps=fps, speed=0.02)
        noisy = xy + rng.normal(0.0, 0.001, xy.shape)
        true = float(np.linalg.norm(xy[-1] - xy[0])) * 20.0 / 22.0
        naive = float(np.sum(np.linalg.norm(np.diff(noisy[t >= 2.0], axis=0), axis=1)))
        path, floor = smoothed_path(t, noisy, 2.0, 22.0)
        assert naive > 1.08 * true  # what the old frame-to-frame sum reported
        assert path == pytest.approx(true, rel=0.02)
        assert 0 < floor < 0.2 * true and path - true < floor


def test_a_turn_on_the_spot_has_a_path_of_its_jitter_floor() -> None:
    rng = np.random.default_rng(3)
    t = np.arange(0.0, 22.0, 1 / 30.0)
    noisy = np.full((t.size, 2), 0.3) + rng.normal(0.0, 0.001, (t.size, 2))
    path, floor = smoothed_path(t, noisy, 2.0, 22.0)
    assert path == pytest.approx(floor, rel=0.5)  # all of it is jitter, and said to be


def test_an_extrapolated_end_is_the_same_from_the_trackers_times_and_a_recordings_nanoseconds() -> None:
    """At 8 frames a second a sighting lies exactly END_FIT_S before the last: whether it joins the
    fit must not hang on the last bit of its time (the recording keeps times to the nanosecond,
    play_file reads those back; a frame on the boundary used to flip in or out)."""
    from modbot.tracking.window import END_FIT_S, end_position

    t = 0.074378 + np.arange(32) / 8.0  # the frames of a 4 s play's camera
    rng = np.random.default_rng(2)
    xy = np.column_stack([0.06 * t + rng.normal(0, 1e-4, t.size), np.zeros(t.size)])
    when = float(t[-1]) + 0.0358  # the play's last tick, after the last frame
    assert any(abs((t[-1] - t[i]) - END_FIT_S) < 1e-12 for i in range(t.size))  # one on the boundary
    got = end_position(t, xy, when)
    assert got is not None
    for nudge in (-3e-12, 3e-12):
        moved = t.copy()
        moved[-1 - 4] += nudge
        again = end_position(moved, xy, when)
        assert again is not None and again[0] == pytest.approx(got[0], abs=1e-9)
