"""`play --camera` (issue 21): tracking beside a play on an emulated bench, on the play's clock.

The bench is the in-process emulator on a virtual clock; the camera is a video rendered here
(tests/helpers/marker_scene.py: the marker box moving straight at a known speed), read at its
own frame times on the same clock, so what is measured does not depend on the machine's speed.
A camera that breaks mid-play leaves the play, its torque release and its files as they are,
and says the distance is missing.
"""

from __future__ import annotations

import json
import time
from pathlib import Path

import numpy as np
import pytest

from helpers.hardware import robot_file
from helpers.marker_scene import render_clip, straight
from modbot.deploy.camera import PlayCamera
from modbot.deploy.plays import BenchPlay
from modbot.deploy.session import play_on_hardware
from modbot.hardware.config import parse_hardware_config
from modbot.hardware.emulator import BusTiming, EmulatedBus, FakeSerialFactory
from modbot.hardware.pacing import VirtualClock
from modbot.robot.file import RobotFile, load_robot_file

pytest.importorskip("cv2")
SPEED = 0.06  # m/s of the marker box in the video


@pytest.fixture(scope="module")
def video(tmp_path_factory: pytest.TempPathFactory) -> Path:
    d = tmp_path_factory.mktemp("camera")
    return render_clip(d / "bench.avi", straight(speed=SPEED), seconds=7.0, fps=8).path


@pytest.fixture(scope="module")
def robot(tmp_path_factory: pytest.TempPathFactory) -> RobotFile:
    return load_robot_file(robot_file(tmp_path_factory.mktemp("robot") / "robot.yaml", 3))


def _play(robot: RobotFile, tmp_path: Path, camera: PlayCamera, clock: VirtualClock):  # type: ignore[no-untyped-def]
    emulated = EmulatedBus.with_ids([1, 2, 3], "AX-18A", clock=clock, timing=BusTiming(latency_s=0.001))
    config = parse_hardware_config(
        {"port": "bench0", "model": "AX-18A", "latency_ms": 1, "servos": [{"id": i} for i in (1, 2, 3)]}, "bench.yaml"
    )
    play = BenchPlay(
        robot=robot, port="bench0", config=config, duration=4.0, recording=tmp_path / "real.rrd", ramp_speed=5.0
    )
    factory = FakeSerialFactory(emulated, clock=clock)
    outcome = play_on_hardware(play, serial_factory=factory, clock=clock, camera=camera)
    assert outcome.log.completed and not any(s.torque_enabled for s in emulated.servos)
    return outcome


def _camera(video: Path, clock: VirtualClock) -> PlayCamera:
    from modbot.tracking.live import LiveTracker

    live = LiveTracker(str(video), clock=clock, sleep=lambda _s: time.sleep(0.0005))  # waits for the play's time
    return PlayCamera(str(video), marker_mm=60.0, clock=clock, live=live)


def test_the_camera_measures_the_distance_on_the_plays_clock(video: Path, robot: RobotFile, tmp_path: Path) -> None:
    clock = VirtualClock(tick=1e-6)
    outcome = _play(robot, tmp_path, _camera(video, clock), clock)
    camera = outcome.camera
    assert camera is not None and camera.failure is None, camera
    window = camera.window
    assert window is not None and window.start == pytest.approx(2.0) and not window.cut_short
    assert window.end == pytest.approx(outcome.log.times[-1], abs=1e-9)  # the play's last tick, on its clock
    assert not camera.covers_fitness  # a 4 s play: 2..4 s of the 2..22 s window
    assert camera.distance_m == pytest.approx(SPEED * (window.end - window.start), rel=0.05)
    assert camera.offset_spread_s is not None and camera.offset_spread_s < 0.05
    doc = json.loads((tmp_path / "real.tracking.json").read_text())
    assert doc["camera"]["distance_m"] == pytest.approx(camera.distance_m)
    assert doc["camera"]["window_s"] == pytest.approx([window.start, window.end])
    assert "distance" in camera.line(0.5) and "simulated fitness 0.5000 m" in camera.line(0.5)
    assert "(a play shorter than the 2..22 s fitness window: not the fitness)" in camera.line(0.5)
    from rerun.chunk import RrdReader

    paths = {c.entity_path for c in RrdReader(tmp_path / "real.rrd").stream().collect().stream()}
    assert {"/real/camera/frame", "/real/camera/x", "/real/camera/floor_path"} <= paths
    from modbot.deploy.play_file import read_play

    played = read_play(tmp_path / "real.rrd", robot)  # what calibrate --robot reads back
    assert played.track is not None and played.has_sent and played.ramp_s is not None
    t, x, _ = played.track
    assert t.size == int(camera.track.detected[camera.track.t >= 0].sum())  # the frames that saw the marker
    assert float(x[-1] - x[0]) == pytest.approx(SPEED * (t[-1] - t[0]), rel=0.1)
    # calibrate --robot's "distance measured" is the camera's: over the same window, the same way
    assert played.fitness_window() == (window.start, window.end)  # exactly: the facts keep the last tick
    assert played.window_distance() == pytest.approx(camera.distance_m, rel=1e-6)


def test_a_camera_that_breaks_mid_play_leaves_the_play_alone(video: Path, robot: RobotFile, tmp_path: Path) -> None:
    clock = VirtualClock(tick=1e-6)
    camera = _camera(video, clock)
    source = camera.live._source
    real_read, reads = source.read, []

    def unplugged() -> tuple[np.ndarray, float] | None:
        reads.append(1)
        if len(reads) > 20:
            raise OSError("the USB camera was unplugged")
        return real_read()

    source.read = unplugged  # type: ignore[method-assign]
    outcome = _play(robot, tmp_path, camera, clock)
    seen = outcome.camera
    assert seen is not None and seen.distance_m is None
    assert seen.failure is not None and "unplugged" in seen.failure
    assert "the distance is missing" in seen.line(None) and "unplugged" in seen.line(None)
    assert len(outcome.log.times) > 100 and outcome.tracking  # the play went on to its end
    doc = json.loads((tmp_path / "real.tracking.json").read_text())
    assert doc["camera"]["distance_m"] is None and "unplugged" in doc["camera"]["failure"]
    assert (tmp_path / "real.rrd").is_file()


def test_a_play_of_the_windows_length_covers_it_to_within_one_frame() -> None:
    """The last frame before a 22 s play ends lands up to a frame interval before 22 s: that
    play covers the fitness window (it is logged); one that ends two frames early does not."""
    from types import SimpleNamespace

    import numpy as np

    from modbot.deploy.camera import CameraOutcome
    from modbot.tracking.window import Window

    track = SimpleNamespace(t=np.arange(0.0, 22.0, 1 / 15))  # 15 fps, the last frame at 21.93 s

    def outcome(end: float) -> CameraOutcome:
        window = Window(2.0, end, 300, 0, 0.1, 0.5, False)
        return CameraOutcome("cam", 0.1, window, None, None, "arrival times", 330, 330, None, track)  # type: ignore[arg-type]

    assert outcome(22.0).covers_fitness and outcome(21.99).covers_fitness and outcome(21.94).covers_fitness
    assert not outcome(21.85).covers_fitness
