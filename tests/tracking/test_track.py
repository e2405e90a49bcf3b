"""`modbot track` on clips rendered here by MuJoCo: a box carrying the robot marker moves along
a known path over the floor board (tests/helpers/marker_scene.py); the track must find it where
it was, refuse a distance when the marker was hidden too long, and turn bad sources into one line."""

from __future__ import annotations

import csv
import math
import sys
from pathlib import Path

import numpy as np
import pytest

from helpers import assert_one_line_error, run_cli, run_main
from helpers.marker_scene import Clip, render_clip, spin, straight

pytest.importorskip("cv2")
pytest.importorskip("mujoco")


@pytest.fixture(scope="module")
def clips(tmp_path_factory: pytest.TempPathFactory) -> dict[str, Clip]:
    d = tmp_path_factory.mktemp("clips")
    return {
        "straight": render_clip(d / "straight.avi", straight(speed=0.1), seconds=2.0, fps=10, tilt_deg=20.0),
        "spin": render_clip(d / "spin.avi", spin(rate=1.5), seconds=1.5, fps=10, light=0.45),
        "hidden": render_clip(d / "hidden.avi", straight(speed=0.1), seconds=2.0, fps=10, occluded=(0.5, 1.5)),
    }


def _read(path: Path) -> dict[str, np.ndarray]:
    with path.open() as f:
        rows = list(csv.DictReader(f))
    return {k: np.array([float(r[k]) for r in rows]) for k in rows[0]}


def test_the_track_is_where_the_box_went(tmp_path: Path, clips: dict[str, Clip]) -> None:
    clip = clips["straight"]
    out = tmp_path / "t.csv"
    result = run_main("track", clip.path, "--out", out, "--start", "-2")
    assert result.returncode == 0, result
    track = _read(out)
    assert np.allclose(track["t"], clip.t)
    assert track["detected"].all()
    error = np.hypot(track["x"] - clip.truth[:, 0], track["y"] - clip.truth[:, 1])
    assert np.median(error) < 0.008, error  # metres on the floor, from a 640x480 view tilted 20 degrees
    assert np.allclose(track["heading"], clip.truth[:, 2], atol=0.03)
    walked = math.dist(clip.truth[0, :2], clip.truth[-1, :2])
    line = result.stdout.splitlines()[-1]
    distance = float(line.split("distance ")[1].split(" m")[0])
    assert distance == pytest.approx(walked, rel=0.03)
    assert "0 of 20 frames missed" in line


def test_a_turn_on_the_spot_keeps_the_position_and_follows_the_heading(tmp_path: Path, clips: dict[str, Clip]) -> None:
    clip = clips["spin"]
    out = tmp_path / "t.csv"
    assert run_main("track", clip.path, "--out", out, "--start", "-2").returncode == 0
    track = _read(out)
    assert np.ptp(track["x"]) < 0.006 and np.ptp(track["y"]) < 0.006
    turned = np.unwrap(track["heading"]) - track["heading"][0]
    assert np.allclose(turned, clip.truth[:, 2] - clip.truth[0, 2], atol=0.03)


def test_too_many_misses_in_the_window_give_no_distance(tmp_path: Path, clips: dict[str, Clip]) -> None:
    out = tmp_path / "t.csv"
    result = run_main("track", clips["hidden"].path, "--out", out, "--start", "-2")
    assert_one_line_error(result, "no distance over")
    assert result.returncode == 2 and "10 of 20 frames missed" in result.stderr
    track = _read(out)  # the track itself is kept, the misses interpolated and flagged
    assert track["detected"].sum() == 10
    hidden = track["detected"] == 0
    assert np.all(np.diff(track["x"][hidden]) > 0)  # filled in between the last and next sighting


def test_few_misses_are_interpolated_and_counted(tmp_path: Path, clips: dict[str, Clip]) -> None:
    out = tmp_path / "t.csv"
    result = run_main("track", clips["hidden"].path, "--out", out, "--start", "-0.6")  # the window from 1.4 s
    assert result.returncode == 0, result
    assert "1 of 6 frames missed the marker (17 %)" in result.stdout


def test_bad_sources_are_one_line(tmp_path: Path) -> None:
    (tmp_path / "notes.avi").write_text("not a video\n" * 100)
    for source, words in (
        (tmp_path / "missing.avi", "no such video file"),
        (tmp_path / "notes.avi", "as a video"),
        ("http://127.0.0.1:9/stream.mjpg", "cannot open the stream"),
        (tmp_path, "is not a video file"),
    ):
        result = run_cli("track", source, "--out", tmp_path / "t.csv", "--seconds", "5")
        assert_one_line_error(result, words)
        assert result.returncode == 2
    assert not (tmp_path / "t.csv").exists()


def test_without_opencv_every_camera_command_says_how_to_install(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    monkeypatch.setitem(sys.modules, "cv2", None)
    for argv in (("markers", "--out", tmp_path / "m.pdf"), ("track", tmp_path / "v.avi")):
        result = run_main(*argv)
        assert_one_line_error(result, 'pip install "modbot[camera]"')
        assert result.returncode == 2


def test_a_calibration_video_gives_the_renderers_camera(tmp_path: Path) -> None:
    """The camera orbits the board (tilt 10..40 degrees, all around); the fitted intrinsics are
    MuJoCo's pinhole: focal length from the field of view, principal point at the centre."""
    from helpers.marker_scene import spin

    video = render_clip(
        tmp_path / "calib.avi", spin(rate=0.0, where=(0.8, 0.8)), seconds=2.4, fps=10, height=0.45,
        look_at=(0.12, 0.09), orbit=lambda t: (10.0 + 12.5 * t, 150.0 * t),
    ).path  # fmt: skip
    out = tmp_path / "camera.yaml"
    result = run_main("track", "--calibrate-camera", video, "--out", out)
    assert result.returncode == 0, result
    from modbot.tracking.camera_file import load

    camera = load(out)
    focal = 240 / math.tan(math.radians(45.0 / 2))
    assert camera.matrix[0, 0] == pytest.approx(focal, rel=0.03) and camera.matrix[1, 1] == pytest.approx(
        focal, rel=0.03
    )
    assert camera.matrix[0, 2] == pytest.approx(320, abs=12) and camera.matrix[1, 2] == pytest.approx(240, abs=12)
    assert camera.size == (640, 480)
