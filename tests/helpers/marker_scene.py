"""Rendered test videos for camera tracking: a box carrying the robot marker moves along a
known path over the floor board, seen by a camera tilted from vertical, rendered off-screen
by MuJoCo (EGL) and written as an MJPEG AVI (what IP cameras send). The truth is exact:
the box is a mocap body placed on the path at every frame time.

The board lies with its bottom-left corner at the world origin, x and y along the world's,
so the floor frame of modbot.tracking.markers is the world frame (z = 0 is the floor).
Shared by tests/tracking and benchmarks/tracking.py.
"""

from __future__ import annotations

import math
import os
import subprocess
import sys
import tempfile
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path

import numpy as np

#: The marked box: its side and height (m); the sticker lies on its top face.
BOX_SIDE = 0.09
BOX_HEIGHT = 0.061
#: A path: time (s) -> x, y (m), yaw (rad, the marker's front, counter-clockwise from +x).
Path2D = Callable[[float], tuple[float, float, float]]


@dataclass(frozen=True)
class Clip:
    path: Path
    t: np.ndarray
    truth: np.ndarray  # frames × 3: x, y, yaw
    marker_height: float


def straight(speed: float = 0.05, start: tuple[float, float] = (0.12, 0.32), angle: float = -0.1) -> Path2D:
    def at(t: float) -> tuple[float, float, float]:
        return start[0] + speed * t * math.cos(angle), start[1] + speed * t * math.sin(angle), angle

    return at


def curve(radius: float = 0.20, speed: float = 0.05, centre: tuple[float, float] = (0.42, 0.25)) -> Path2D:
    def at(t: float) -> tuple[float, float, float]:
        a = -math.pi / 2 + speed * t / radius
        return centre[0] + radius * math.cos(a), centre[1] + radius * math.sin(a), a + math.pi / 2

    return at


def spin(rate: float = 0.8, where: tuple[float, float] = (0.45, 0.30)) -> Path2D:
    def at(t: float) -> tuple[float, float, float]:
        return where[0], where[1], rate * t

    return at


def _quat_tilt(tilt_rad: float) -> list[float]:
    return [math.cos(tilt_rad / 2), math.sin(tilt_rad / 2), 0.0, 0.0]


def _orbit_pose(
    tilt_deg: float, azimuth_deg: float, height: float, look_at: tuple[float, float]
) -> tuple[np.ndarray, np.ndarray]:
    """A camera `height / cos(tilt)` from `look_at`, tilted about its x axis, turned about z."""
    tilt, az = math.radians(tilt_deg), math.radians(azimuth_deg)
    qz = np.array([math.cos(az / 2), 0.0, 0.0, math.sin(az / 2)])
    qx = np.array(_quat_tilt(tilt))
    w1, x1, y1, z1 = qz
    w2, x2, y2, z2 = qx
    quat = np.array(
        [
            w1 * w2 - x1 * x2 - y1 * y2 - z1 * z2,
            w1 * x2 + x1 * w2 + y1 * z2 - z1 * y2,
            w1 * y2 - x1 * z2 + y1 * w2 + z1 * x2,
            w1 * z2 + x1 * y2 - y1 * x2 + z1 * w2,
        ]
    )
    back = np.array([0.0, -math.sin(tilt), math.cos(tilt)])  # the camera's +z (it looks along -z), before the turn
    turned = np.array(
        [back[0] * math.cos(az) - back[1] * math.sin(az), back[0] * math.sin(az) + back[1] * math.cos(az), back[2]]
    )
    distance = height / math.cos(tilt)
    return np.array([look_at[0], look_at[1], 0.0]) + distance * turned, quat


def render_clip(
    out: Path,
    path: Path2D,
    *,
    seconds: float,
    fps: float,
    size: tuple[int, int] = (640, 480),
    tilt_deg: float = 0.0,
    light: float = 0.8,
    height: float = 0.75,
    fovy: float = 45.0,
    look_at: tuple[float, float] = (0.40, 0.20),
    occluded: tuple[float, float] | None = None,
    marker_mm: float = 60.0,
    orbit: Callable[[float], tuple[float, float]] | None = None,
) -> Clip:
    """Render `seconds` of `path` at `fps` into the AVI `out`; its truth per frame. `orbit`
    moves the camera: time -> (tilt from vertical, azimuth), both in degrees, at the same
    distance from `look_at` (a calibration video).

    The frames are rendered in a child process: MuJoCo takes its OpenGL backend (EGL here)
    when it is first imported, which in a test process may have happened long before."""
    n = int(round(seconds * fps))
    times = np.arange(n) / fps
    truth = np.array([path(float(t)) for t in times]).reshape(n, 3)
    hidden = np.array([occluded is not None and occluded[0] <= t < occluded[1] for t in times])
    tilt = math.radians(tilt_deg)
    fixed = (np.array([look_at[0], look_at[1] - height * math.tan(tilt), height]), np.array(_quat_tilt(tilt)))
    poses = [_orbit_pose(*orbit(float(t)), height, look_at) if orbit is not None else fixed for t in times]
    job = Path(tempfile.mkdtemp(prefix="marker-scene-")) / "job.npz"
    cam_pos, cam_quat = np.array([p for p, _ in poses]), np.array([q for _, q in poses])
    settings = np.array([fps, size[0], size[1], light, fovy, marker_mm])
    np.savez(job, truth=truth, hidden=hidden, cam_pos=cam_pos, cam_quat=cam_quat, settings=settings, out=str(out))
    tests = str(Path(__file__).parents[1])
    code = f"import sys; sys.path.insert(0, {tests!r}); from helpers.marker_scene import _render; _render(sys.argv[1])"
    done = subprocess.run(
        [sys.executable, "-c", code, str(job)], env={**os.environ, "MUJOCO_GL": "egl", "PYOPENGL_PLATFORM": "egl"},
        capture_output=True, text=True, check=False, timeout=600,
    )  # fmt: skip
    if done.returncode != 0:
        raise RuntimeError(f"rendering the clip failed: {done.stderr[-2000:]}")
    return Clip(out, times, truth, BOX_HEIGHT + 0.0005)


def _render(job_path: str) -> None:
    """Render a job of render_clip (in the child process)."""
    import cv2
    import mujoco

    from modbot.tracking import markers

    job = np.load(job_path)
    fps, w, h, light, fovy, marker_mm = job["settings"].tolist()
    w, h = int(w), int(h)
    tmp = Path(job_path).parent
    cv2.imwrite(str(tmp / "board.png"), markers.board_image(markers.FLOOR_BOARD, 8000.0))
    cv2.imwrite(str(tmp / "sticker.png"), markers.sticker_image(markers.ROBOT_MARKER_ID, 480))
    spec = mujoco.MjSpec()
    spec.visual.global_.offwidth, spec.visual.global_.offheight = w, h
    spec.visual.headlight.ambient = [0.1, 0.1, 0.1]
    spec.visual.headlight.diffuse = [0.1, 0.1, 0.1]
    spec.visual.headlight.specular = [0.0, 0.0, 0.0]
    for name in ("board", "sticker"):
        spec.add_texture(name=name, type=mujoco.mjtTexture.mjTEXTURE_2D, file=str(tmp / f"{name}.png"))
        mat = spec.add_material(name=name, texrepeat=[1, 1], specular=0.0, shininess=0.0)
        mat.textures[mujoco.mjtTextureRole.mjTEXROLE_RGB] = name
    world = spec.worldbody
    world.add_geom(type=mujoco.mjtGeom.mjGEOM_PLANE, size=[3, 3, 0.1], rgba=[0.45, 0.42, 0.40, 1])
    bw, bh = markers.FLOOR_BOARD.size_m
    world.add_geom(
        type=mujoco.mjtGeom.mjGEOM_PLANE, size=[bw / 2, bh / 2, 0.1], pos=[bw / 2, bh / 2, 0.0004], material="board"
    )
    bot = world.add_body(name="bot", mocap=True)
    bot.add_geom(
        type=mujoco.mjtGeom.mjGEOM_BOX,
        size=[BOX_SIDE / 2, BOX_SIDE / 2, BOX_HEIGHT / 2],
        pos=[0, 0, BOX_HEIGHT / 2],
        rgba=[0.23, 0.32, 0.55, 1],
    )
    half = marker_mm / 1000.0 * 8 / 6 / 2
    bot.add_geom(
        type=mujoco.mjtGeom.mjGEOM_PLANE,
        size=[half, half, 0.01],
        pos=[0, 0, BOX_HEIGHT + 0.0005],
        material="sticker",
        contype=0,
        conaffinity=0,
    )
    hand = world.add_body(name="hand", mocap=True)
    hand.add_geom(
        type=mujoco.mjtGeom.mjGEOM_BOX, size=[0.08, 0.08, 0.01], rgba=[0.8, 0.6, 0.5, 1], contype=0, conaffinity=0
    )
    world.add_light(
        pos=[0.4, 0.2, 3.0],
        dir=[0, 0, -1],
        type=mujoco.mjtLightType.mjLIGHT_DIRECTIONAL,
        diffuse=[light] * 3,
        ambient=[0.25 * light] * 3,
        specular=[0, 0, 0],
        castshadow=False,
    )
    world.add_camera(name="top", pos=job["cam_pos"][0].tolist(), quat=job["cam_quat"][0].tolist(), fovy=fovy)
    model = spec.compile()
    data = mujoco.MjData(model)
    renderer = mujoco.Renderer(model, h, w)
    writer = cv2.VideoWriter(str(job["out"]), cv2.VideoWriter_fourcc(*"MJPG"), fps, (w, h))
    try:
        for k, (x, y, yaw) in enumerate(job["truth"]):
            data.mocap_pos[0] = [x, y, 0.0]
            # the sticker's top edge is the box's +y side: the marker's front at yaw = +90 degrees
            data.mocap_quat[0] = [math.cos((yaw - math.pi / 2) / 2), 0, 0, math.sin((yaw - math.pi / 2) / 2)]
            data.mocap_pos[1] = [x, y, BOX_HEIGHT + 0.04] if job["hidden"][k] else [10.0, 10.0, 1.0]
            model.cam_pos[0], model.cam_quat[0] = job["cam_pos"][k], job["cam_quat"][k]
            mujoco.mj_forward(model, data)
            renderer.update_scene(data, camera="top")
            writer.write(np.ascontiguousarray(renderer.render()[:, :, ::-1]))
    finally:
        writer.release()
        renderer.close()
