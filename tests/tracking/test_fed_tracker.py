"""A tracker its caller feeds (modbot.tracking.live.FedTracker): what LiveTracker's thread
does with each frame, for frames made as a play runs (the bench twin's camera on a virtual
clock, benchmarks/adapt.py), and a PlayCamera on it: the clip (tests/helpers/marker_scene.py)
fed at its own frame times gives the track and the distance a Tracker gives, on the play's
clock, and a frame it refuses ends the tracking with a one-line failure, never an error."""

from __future__ import annotations

import math

import numpy as np
import pytest

from helpers.marker_scene import Clip, render_clip, straight
from modbot.deploy.camera import PlayCamera
from modbot.tracking.live import KEEP_EVERY_S, FedTracker
from modbot.tracking.sources import VideoSource
from modbot.tracking.track import Tracker

pytest.importorskip("cv2")
pytest.importorskip("mujoco")
SPEED = 0.1  # m/s of the marker box


@pytest.fixture(scope="module")
def clip(tmp_path_factory: pytest.TempPathFactory) -> tuple[Clip, list[tuple[np.ndarray, float]]]:
    made = render_clip(tmp_path_factory.mktemp("fed") / "clip.avi", straight(speed=SPEED), seconds=2.0, fps=10)
    with VideoSource(str(made.path)) as video:
        return made, list(video.frames_for())


def test_fed_frames_give_the_trackers_track_and_the_kept_frames(clip: tuple[Clip, list]) -> None:
    _, frames = clip
    fed, plain = FedTracker("the clip", timing="its frame times"), Tracker()
    for gray, t in frames:
        assert fed.feed(gray, t) is not None
        plain.feed(gray, t)
    result, expected = fed.stop(), plain.finish()
    assert result.failure is None and result.track is not None and result.read == len(frames) == 20
    assert np.array_equal(result.track.x, expected.x) and np.array_equal(result.track.y, expected.y)
    assert [t for t, _ in result.frames] == pytest.approx(np.arange(0.0, 2.0, KEEP_EVERY_S))
    assert result.timing == "its frame times"


def test_a_frame_it_refuses_ends_the_tracking_in_one_line(clip: tuple[Clip, list]) -> None:
    _, frames = clip
    fed = FedTracker("the clip")
    for gray, t in frames[:5]:
        fed.feed(gray, t)
    gray, t = frames[5]
    assert fed.feed(gray[:240, :320], t) is None  # a frame of another size: no error
    assert fed.feed(*frames[6]) is None  # nor anything after it
    result = fed.stop()
    assert result.failure is not None and "changed its frame size" in result.failure and "\n" not in result.failure
    assert result.track is not None and result.read == 5  # the frames before it


def test_a_play_camera_on_a_fed_tracker_measures_on_the_plays_clock(clip: tuple[Clip, list]) -> None:
    """Frames stamped on the caller's clock (play time + 100 s), ticks telling the play's time:
    the distance over the window is the clip's."""
    made, frames = clip
    now = [0.0]
    fed = FedTracker("the clip")
    camera = PlayCamera("the clip", marker_mm=60.0, clock=lambda: now[0], window=(0.5, 1.9), live=fed)
    camera.start()
    for gray, t in frames:
        now[0] = 100.0 + t
        fed.feed(gray, now[0])
        camera.on_tick(t)
    seen = camera.finish()
    assert seen.failure is None and seen.offset_s == pytest.approx(100.0) and seen.window is not None
    assert (seen.window.start, seen.window.end) == pytest.approx((0.5, 1.9))
    walked = math.dist(made.truth[5, :2], made.truth[19, :2])  # the clip's 0.5 s and 1.9 s
    assert seen.distance_m == pytest.approx(walked, rel=0.03)
