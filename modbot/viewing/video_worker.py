"""Render a robot's video off-screen, run in a child process by `modbot.viewing.video`.

Reads one JSON job on stdin (see `modbot.viewing.video.video_job`), simulates the robot
with `RobotSim` (the evaluation's steps), renders a frame every 1/fps s with a camera that
tracks the root over a gridded floor, traces the root's path (grey in the warm-up, orange
in the fitness window, a green dot where the window opened), draws a caption (what robot,
the time, the window and the distance so far) and writes every output file. Prints one
JSON line: the files, the frame count and what was drawn (the manifest tests read).
"""

from __future__ import annotations

import sys
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np

from modbot.offscreen.worker import report_progress, serve_job

if TYPE_CHECKING:
    from modbot.simulation.evaluate import EvalSettings
    from modbot.viewing.stepping import RobotSim


def _camera_distance(phenotype: Any) -> float:
    """Far enough to keep the whole body in view whatever its pose."""
    pos = np.array([m.position for m in phenotype.modules])
    extent = float(np.max(np.linalg.norm(pos - pos[0], axis=1))) if len(pos) > 1 else 0.0
    return 0.45 + 1.9 * extent


def _settings(job: dict[str, Any]) -> EvalSettings:
    """The job's evaluation settings: durations, timestep, and the run's servo, world and start."""
    from modbot.simulation.bench_start import BenchStart
    from modbot.simulation.evaluate import EvalSettings
    from modbot.simulation.physics import default_physics
    from modbot.simulation.servo import ServoParams
    from modbot.simulation.world import parse_world

    return EvalSettings(
        float(job["warmup"]),
        float(job["duration"]),
        default_physics().with_timestep(float(job["timestep"])),
        servo=ServoParams.from_dict(job["servo"]) if "servo" in job else None,
        world=parse_world(job["world"], "video job") if "world" in job else None,
        start=BenchStart(**job["start"]) if "start" in job else None,
    )


def render_video(job: dict[str, Any]) -> dict[str, Any]:
    """Simulate the job's robot, render every frame into every output; the manifest."""
    import mujoco

    from modbot.viewing.encode import open_writer

    width, height, fps = int(job["width"]), int(job["height"]), int(job["fps"])
    settings = _settings(job)
    sim, cam = _scene(job, settings)
    n_frames = int(round(float(job["seconds"]) * fps)) + 1
    writers = [open_writer(Path(p), fps, width, height) for p in job["outputs"]]
    title = str(job["title"])
    captions: list[list[str]] = []
    drawn_path = 0
    try:
        with mujoco.Renderer(sim.robot.model, height, width, max_geom=10000) as renderer:
            for k in range(n_frames):
                sim.step_to(int(round(k / fps / sim.dt)))
                renderer.update_scene(sim.data, cam)
                drawn_path = _trace(renderer.scene, sim)
                frame, lines = _captioned(renderer.render(), title, sim)
                for w in writers:
                    w.write(frame)
                report_progress(k + 1, n_frames)
                if k in (0, n_frames - 1):
                    captions.append([title, *lines])
    finally:
        for w in writers:
            w.close()
    final = sim.status()
    return {
        "files": [str(p) for p in job["outputs"]],
        "frames": n_frames,
        "fps": fps,
        "width": width,
        "height": height,
        "seconds": (n_frames - 1) / fps,
        "camera": {"type": "tracking", "body": "m0", "distance": cam.distance},
        "grid_square": 0.1,
        "path_segments": drawn_path,
        "window": [settings.warmup, settings.total],
        "phase": final.phase,
        "fitness": final.distance if final.phase == "done" else None,
        "captions": captions,
        "frames_written": {str(p): w.frames for p, w in zip(job["outputs"], writers)},
    }


def _scene(job: dict[str, Any], settings: EvalSettings) -> tuple[RobotSim, Any]:
    """The robot stepped as the evaluation steps it, on the gridded floor, and a camera
    tracking its root from far enough to keep the whole body in view."""
    import mujoco

    from modbot.genome.io import genome_from_dict
    from modbot.simulation.builder import build_model
    from modbot.simulation.phenotype import realise
    from modbot.viewing.scene import decorate_spec
    from modbot.viewing.stepping import RobotSim

    width, height = int(job["width"]), int(job["height"])
    phenotype = realise(genome_from_dict(job["genome"]))

    def decorate(spec: Any) -> None:
        decorate_spec(spec)
        spec.visual.global_.offwidth = max(width, 640)
        spec.visual.global_.offheight = max(height, 480)

    robot = build_model(
        phenotype, settings.resolved_physics(), decorate=decorate, servo=settings.servo, world=settings.world
    )
    cam = mujoco.MjvCamera()
    cam.type = mujoco.mjtCamera.mjCAMERA_TRACKING
    cam.trackbodyid = robot.root_body
    cam.distance = _camera_distance(phenotype)
    cam.azimuth = 135.0
    cam.elevation = -25.0
    return RobotSim(robot, settings), cam


def _trace(scn: Any, sim: RobotSim) -> int:
    """The root's path into the scene (grey in the warm-up, orange in the fitness window, a
    green dot where the window opened); the path segments drawn."""
    from modbot.viewing.scene import (
        PATH_HEIGHT,
        PATH_RGBA,
        START_RGBA,
        WARMUP_PATH_RGBA,
        add_marker,
        add_path,
        on_ground,
    )
    from modbot.viewing.stepping import WARMUP

    before, inside = sim.path_split()
    drawn = add_path(scn, on_ground(before), WARMUP_PATH_RGBA, 0.004, 300)
    if sim.status().phase != WARMUP:
        drawn += add_path(scn, on_ground(inside), PATH_RGBA, 0.005, 600)
    if sim.window_start is not None:
        add_marker(scn, [sim.window_start[0], sim.window_start[1], PATH_HEIGHT], START_RGBA, 0.012)
    return drawn


def _captioned(pixels: np.ndarray, title: str, sim: RobotSim) -> tuple[np.ndarray, list[str]]:
    """A rendered frame with its caption bars (the robot above; time, window and distance
    below); the frame and the lower bar's lines."""
    from PIL import Image, ImageDraw

    from modbot.viewing.overlay import bar_height, caption_bar

    frame = Image.fromarray(pixels).convert("RGBA")
    width, height = frame.size
    layer = Image.new("RGBA", frame.size, (0, 0, 0, 0))
    draw = ImageDraw.Draw(layer)
    size = max(11, height // 32)
    lines = sim.status().lines()
    caption_bar(draw, width, 0, [title], size=size)
    caption_bar(draw, width, height - bar_height(draw, len(lines), size), lines, size=size)
    return np.asarray(Image.alpha_composite(frame, layer).convert("RGB")), lines


def main() -> int:
    return serve_job(render_video, "the video")


if __name__ == "__main__":
    sys.exit(main())
