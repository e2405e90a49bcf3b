"""`modbot video`: a robot's gait as MP4 and/or GIF, rendered off-screen in a child process.

The child (`modbot.viewing.video_worker`) simulates the robot exactly as the evaluation
does and renders it with EGL, or OSMesa when EGL is missing (`modbot.offscreen`), so it
works on a headless machine. Encoders and output paths are checked here first (modbot's one
writer, `modbot.userfiles`: no link, device or FIFO, a writable folder), so a missing encoder or
a bad path is one line before anything is simulated; the worker writes temporary files next to
the outputs and streams every frame to its encoder, and they are renamed into place at the end.
The frames x pixels of one video are bounded by MAX_PIXELS, refused before rendering starts.
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from modbot import offscreen
from modbot.genome.io import genome_to_dict
from modbot.genome.tree import Genome
from modbot.simulation.evaluate import EvalSettings
from modbot.userfiles import StagedOutputs
from modbot.viewing.encode import VideoError, require_encoder, video_format

#: OpenGL backends to try, in order (after MUJOCO_GL when it is set); tests replace it.
BACKENDS: tuple[str, ...] = offscreen.BACKENDS

WORKER = "modbot.viewing.video_worker"
MAX_SECONDS = 600.0
MAX_FPS = 120
#: Most pixels one video may render (frames x width x height): 5 min of 1920x1080 at 30 fps
#: fits (1.9e10), a 4096x4096 frame at 120 fps for 10 min (1.2e12, days of rendering) does not.
MAX_PIXELS = 2 * 10**10


@dataclass(frozen=True, kw_only=True)
class VideoSpec:
    """What to render: seconds from t = 0, frames per second, the frame size in pixels."""

    seconds: float
    fps: int = 30
    width: int = 640
    height: int = 480

    def __post_init__(self) -> None:
        if not (math.isfinite(self.seconds) and 0 < self.seconds <= MAX_SECONDS):
            raise VideoError(f"--seconds must be in (0, {MAX_SECONDS:g}], got {self.seconds:g}")
        if not 1 <= self.fps <= MAX_FPS:
            raise VideoError(f"--fps must be in 1..{MAX_FPS}, got {self.fps}")
        for name, v in (("width", self.width), ("height", self.height)):
            if not 64 <= v <= 4096 or v % 2:
                raise VideoError(f"--size: the {name} must be an even number of pixels in 64..4096, got {v}")
        pixels = self.frames * self.width * self.height
        if pixels > MAX_PIXELS:
            raise VideoError(
                f"{self.frames} frames of {self.width}x{self.height} are {pixels:.2g} pixels to render, more "
                f"than the {MAX_PIXELS:.0e} a video may have: shorten --seconds or lower --fps or --size"
            )

    @property
    def frames(self) -> int:
        """How many frames the worker renders (t = 0 to `seconds` inclusive)."""
        return int(round(self.seconds * self.fps)) + 1


def parse_size(text: str) -> tuple[int, int]:
    """ "640x480" -> (640, 480); VideoError otherwise."""
    parts = text.lower().replace("×", "x").split("x")
    try:
        w, h = (int(p) for p in parts)
    except ValueError:
        raise VideoError(f"--size {text!r}: write it as WIDTHxHEIGHT, e.g. 640x480") from None
    return w, h


@dataclass(frozen=True)
class VideoOutcome:
    """The files written and the worker's manifest of what it drew, or why nothing was."""

    backend: str | None
    files: tuple[Path, ...]
    manifest: dict[str, Any] = field(default_factory=dict)
    reason: str | None = None

    @property
    def ok(self) -> bool:
        return self.backend is not None


def video_job(
    genome: Genome, settings: EvalSettings, spec: VideoSpec, outputs: Sequence[Path], title: str
) -> dict[str, Any]:
    """The JSON job of the worker (plain types only)."""
    physics = settings.resolved_physics()
    return {
        "genome": genome_to_dict(genome),
        "warmup": settings.warmup,
        "duration": settings.duration,
        "timestep": physics.timestep,
        "seconds": spec.seconds,
        "fps": spec.fps,
        "width": spec.width,
        "height": spec.height,
        "outputs": [str(p) for p in outputs],
        "title": title,
        # the run's servo and world, so the video moves as the evaluation did (absent: shipped)
        **({"servo": settings.servo.to_dict()} if settings.servo is not None else {}),
        **({"world": settings.world.to_dict()} if settings.world is not None else {}),
        **({"start": dataclasses.asdict(settings.start)} if settings.start is not None else {}),
    }


def make_video(
    genome: Genome,
    settings: EvalSettings,
    spec: VideoSpec,
    outputs: Sequence[Path],
    title: str,
    backends: Sequence[str] | None = None,
    on_progress: Callable[[int, int], None] | None = None,
) -> VideoOutcome:
    """Render the robot into every output (.mp4 / .gif); VideoError for a bad output, an
    outcome with a reason when no OpenGL backend works. on_progress(frames done, frames)
    follows the rendering."""
    if not outputs:
        raise VideoError("no output file given")
    for path in outputs:
        require_encoder(video_format(path))
    with StagedOutputs(outputs, "video", VideoError) as staged:  # nothing opened on the outputs themselves
        job = video_job(genome, settings, spec, staged.temporaries, title)
        outcome = offscreen.run_worker(WORKER, job, backends or BACKENDS, on_progress=on_progress)
        if not outcome.ok:
            return VideoOutcome(None, (), {}, outcome.reason)
        staged.publish()
    result = dict(outcome.result)
    names = {str(t): str(p) for t, p in zip(job["outputs"], outputs)}
    if isinstance(result.get("files"), list):
        result["files"] = [names.get(str(f), f) for f in result["files"]]
    if isinstance(result.get("frames_written"), dict):
        result["frames_written"] = {names.get(k, k): v for k, v in result["frames_written"].items()}
    return VideoOutcome(outcome.backend, tuple(outputs), result)
