"""`modbot play --camera` against the bench twin's own MJPEG camera (issue 21, end to end):
the play tracks the marker the twin draws on its root module and gives a distance over the
fitness window. Only what must hold at any machine speed is asserted (the figure itself,
against the twin's truth, is benchmarks/tracking.py --twin)."""

from __future__ import annotations

import json
import math
from pathlib import Path

import pytest

from helpers import modbot_process, run_cli
from helpers.hardware import bench_config
from modbot.genome.tree import Genome, rect, servo
from modbot.robot.file import robot_from_genome, save_robot_file

pytest.importorskip("cv2")

#: A cube with servos on +x (carrying a cube) and -y: the root's top face is free for the marker.
GENOME = Genome(
    rect(0, **{"+x": servo((0.5, 1.0, 0.0, 0.1), 1, **{"+x": rect()}), "-y": servo((0.3, 1.0, 0.5, 0.0), 0)})
)


def test_play_with_the_twins_camera_gives_a_distance(tmp_path: Path) -> None:
    robot = save_robot_file(robot_from_genome(GENOME), tmp_path / "robot.yaml")
    proc = modbot_process("emulator", "--robot", robot, "--camera", "0", "--camera-fps", "10")
    try:
        assert proc.stdout is not None
        port = proc.stdout.readline().strip()
        proc.stdout.readline()  # the control channel
        url = proc.stdout.readline().strip().removeprefix("camera ")
        assert url.startswith("http://127.0.0.1:") and url.endswith("/stream.mjpg")
        config = bench_config(tmp_path / "bench.yaml", [1, 2])
        played = run_cli(
            "play", robot, "--port", port, "--hardware", config, "--duration", "4",
            "--rerun", tmp_path / "r.rrd", "--camera", url,
        )  # fmt: skip
    finally:
        proc.terminate()
        proc.wait(timeout=60)
    out = played.stdout + played.stderr
    assert played.returncode == 0, out
    assert "torque released" in out
    assert f"camera {url}: 640x480, the floor board seen" in out  # checked before anything moved
    assert f"camera {url}: distance " in out, out
    assert "(a play shorter than the 2..22 s fitness window: not the fitness)" in out
    assert "camera: not logged in a transfer log (the play covered 2.00.." in out
    assert "the floor board's squares are 17 px wide in the image, under the 25 px" in out  # the twin's view
    assert "s of the 2..22 s fitness window (play --duration 22 or longer" in out
    camera = json.loads((tmp_path / "r.tracking.json").read_text())["camera"]
    assert camera["failure"] is None
    assert camera["window_s"][0] == pytest.approx(2.0)
    assert isinstance(camera["distance_m"], float) and math.isfinite(camera["distance_m"])
    assert 0.0 <= camera["distance_m"] < 1.0 and camera["detected"] > 0


#: The guide's example (cell 3,2): a servo on the root's top face hides it from the camera.
SERVO_ON_TOP = Genome(rect(0, **{"+z": servo((0.5, 1.0, 0.0, 0.1), 0), "+x": servo((0.3, 1.0, 0.5, 0.0), 1)}))


def test_the_twin_draws_the_marker_where_the_guide_puts_it(tmp_path: Path) -> None:
    """The root's top face carries a servo: the marker goes on a plate beside the root, the
    twin's camera sees it there, and the track (taken back to the root by the plate's
    offset) follows the root as the twin moves it, heading included."""
    import mujoco
    import numpy as np

    from modbot.deploy.camera import marker_mount
    from modbot.robot.file import robot_from_genome
    from modbot.simulation.world import World
    from modbot.tracking.track import Tracker
    from modbot.twin.build import build_twin
    from modbot.twin.camera import CameraSettings, FrameRenderer
    from modbot.twin.scene import decorate_scene

    cv2 = pytest.importorskip("cv2")
    robot = robot_from_genome(SERVO_ON_TOP)
    mount = marker_mount(robot)
    assert mount is not None and mount.offset_norm_m > 0.07
    twin = build_twin(robot, World(), lambda: 0.0, decorate=decorate_scene(robot.phenotype(), World())).twin
    renderer = FrameRenderer(twin.model, CameraSettings(port=0))
    tracker, truth = Tracker(mount=mount), []
    start = twin.data.qpos.copy()
    try:
        for k in range(12):
            qpos = start.copy()
            qpos[0] += 0.012 * k
            qpos[1] -= 0.006 * k
            yaw = 0.12 * k
            qpos[3:7] = [math.cos(yaw / 2), 0.0, 0.0, math.sin(yaw / 2)]
            twin.data.qpos[:] = qpos
            mujoco.mj_forward(twin.model, twin.data)
            truth.append(twin.root_pose())
            gray = cv2.imdecode(np.frombuffer(renderer.frame(qpos.tobytes()), np.uint8), cv2.IMREAD_GRAYSCALE)
            tracker.feed(gray, 0.1 * k)
    finally:
        renderer.close()
    track = tracker.finish()
    assert track.detected.all()
    true = np.array(truth)
    moved = np.column_stack([track.x - track.x[0], track.y - track.y[0]])
    assert np.abs(moved - (true[:, :2] - true[0, :2])).max() < 0.004  # the root's, not the plate's, path
    turned = np.unwrap(track.heading) - track.heading[0]
    assert np.abs(turned - (true[:, 3] - true[0, 3])).max() < 0.02
    assert abs(track.heading[0] - true[0, 3]) < 0.02  # the marker's top edge is the robot's front
