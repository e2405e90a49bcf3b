"""A camera is checked before anything moves (issue 33): its frames must decode (bounded
in bytes and pixels, whole JPEGs), and show the floor board and the robot marker. Streams
are served here as an IP camera would serve them (tests/helpers/mjpeg_server.py), built
from frames rendered with a known scene (tests/helpers/marker_scene.py)."""

from __future__ import annotations

from pathlib import Path
from typing import NamedTuple

import numpy as np
import pytest

from helpers import assert_one_line_error, run_main
from helpers.hardware import robot_file
from helpers.marker_scene import render_clip, spin, straight
from helpers.mjpeg_server import jpeg, jpeg_part, serving, with_size
from modbot.tracking.markers import TrackingError
from modbot.tracking.preflight import check_frames, check_source

cv2 = pytest.importorskip("cv2")
pytest.importorskip("mujoco")


def _frames(path: Path) -> list[np.ndarray]:
    cap = cv2.VideoCapture(str(path))
    out = []
    while True:
        ok, frame = cap.read()
        if not ok:
            break
        out.append(cv2.cvtColor(frame, cv2.COLOR_BGR2GRAY))
    cap.release()
    return out


class Scenes(NamedTuple):
    seen: list[np.ndarray]  # frames showing the board and the marker
    away: list[np.ndarray]  # the board only: the marker box is out of view
    away_file: Path  # those as a video file
    tiny_file: Path  # a marker of 12 mm: about 10 px wide in this view


@pytest.fixture(scope="module")
def scenes(tmp_path_factory: pytest.TempPathFactory) -> Scenes:
    d = tmp_path_factory.mktemp("scenes")
    seen = render_clip(d / "seen.avi", straight(speed=0.1), seconds=0.8, fps=10)
    away = render_clip(d / "away.avi", spin(rate=0.5, where=(3.0, 3.0)), seconds=0.8, fps=10)
    tiny = render_clip(d / "tiny.avi", straight(speed=0.1), seconds=0.8, fps=10, marker_mm=12.0)
    return Scenes(_frames(seen.path), _frames(away.path), away.path, tiny.path)


def test_a_camera_that_shows_the_board_and_the_marker_passes(scenes: Scenes) -> None:
    with serving([jpeg_part(jpeg(f)) for f in scenes.seen]) as url:
        checked = check_source(url, marker_mm=60.0)
    assert checked.size == (640, 480) and checked.frames <= len(scenes.seen)
    assert checked.marker_height_m == pytest.approx(0.0615, abs=0.012)  # the marker box is 61 mm tall
    assert 20 < checked.square_px < 40 and checked.warnings == ()
    assert "the floor board seen" in checked.line() and "the robot marker seen" in checked.line()


def _bad(kind: str, scenes: Scenes) -> list[tuple[bytes, dict[str, str]]]:
    good = jpeg(scenes.seen[0])
    return {
        "not a jpeg": [jpeg_part(b"<html>hello</html>" * 20)],
        "foreign type": [(b"<html></html>", {"Content-Type": "text/html", "Content-Length": "13"})],
        "giant part": [jpeg_part(good, length=8 * 1024**3)],
        "giant frame": [jpeg_part(with_size(good, 20000, 20000))],
        "truncated": [jpeg_part(good[: len(good) // 2])],
        "no board": [jpeg_part(jpeg(np.full((480, 640), 128, np.uint8)))] * 8,
        "no marker": [jpeg_part(jpeg(f)) for f in scenes.away],
    }[kind]


@pytest.mark.parametrize(
    ("kind", "words"),
    [
        ("not a jpeg", "sent a part that is not a JPEG"),
        ("foreign type", "sent a part of type 'text/html', not a JPEG"),
        ("giant part", "sent a part of 8589934592 bytes: at most 16 MB per frame"),
        ("giant frame", "gives frames of 20000x20000 pixels: not a bench camera's"),
        ("truncated", "sent a truncated JPEG"),
        ("no board", "the floor board was not found in the first 8 frames"),
        ("no marker", "the robot marker (id 0) was not found in any of 8 frames: it is out of the camera's view"),
    ],
)
def test_a_bad_camera_is_one_line(kind: str, words: str, scenes: Scenes) -> None:
    with serving(_bad(kind, scenes)) as url, pytest.raises(TrackingError) as caught:
        check_source(url, marker_mm=60.0)
    message = str(caught.value)
    assert words in message and message.startswith(f"camera {url}") and "\n" not in message


def test_a_video_without_the_marker_is_refused(scenes: Scenes) -> None:
    with pytest.raises(TrackingError, match=r"robot marker \(id 0\) was not found in any of 8 frames"):
        check_source(str(scenes.away_file), marker_mm=60.0)


def test_a_marker_too_small_to_read_is_said_to_be(scenes: Scenes) -> None:
    with pytest.raises(TrackingError) as caught:
        check_source(str(scenes.tiny_file), marker_mm=12.0)
    message = str(caught.value)
    assert "was not found in any of 8 frames: it would be about 10 px wide in this view, too small" in message


def test_frames_a_caller_makes_are_checked_as_a_source_is(scenes: Scenes) -> None:
    """check_frames: the same check on frames handed over (the bench twin's on a virtual
    clock), a refusal named by the camera the caller names."""
    with serving([jpeg_part(jpeg(f)) for f in scenes.seen]) as url:
        streamed = check_source(url, marker_mm=60.0)
    checked = check_frames("the twin", ((f, 0.1 * k) for k, f in enumerate(scenes.seen)), marker_mm=60.0)
    assert (checked.size, checked.frames, checked.warnings) == (streamed.size, streamed.frames, streamed.warnings)
    assert checked.marker_height_m == pytest.approx(streamed.marker_height_m, abs=0.002)  # the JPEG's loss
    assert checked.line().startswith("camera the twin: 640x480, the floor board seen")
    with pytest.raises(TrackingError) as caught:
        check_frames("the twin", ((f, 0.1 * k) for k, f in enumerate(scenes.away)), marker_mm=60.0)
    message = str(caught.value)
    assert message.startswith("camera the twin") and "robot marker (id 0) was not found in any of 8 frames" in message


@pytest.mark.parametrize("command", ["play", "tune"])
def test_play_and_tune_check_the_camera_before_the_bus(command: str, tmp_path: Path, scenes: Scenes) -> None:
    """The port does not exist: the camera's refusal (exit 2) comes first, so the bus was
    not even opened, let alone a servo ramped."""
    robot = robot_file(tmp_path / "robot.yaml", 2)
    extra = ("--out", str(tmp_path / "tune"), "--start", "enter") if command == "tune" else ()
    with serving(_bad("truncated", scenes)) as url:
        result = run_main(command, robot, "--port", tmp_path / "no-such-tty", "--camera", url, *extra)
    assert_one_line_error(result, "sent a truncated JPEG")
    assert result.returncode == 2
    assert not (tmp_path / "tune").exists()
