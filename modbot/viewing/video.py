"""`modbot video`: a robot's gait as MP4 and/or GIF, rendered off-screen in a child process.

The child (`modbot.viewing.video_worker`) simulates the robot exactly as the evaluation
does and renders it with EGL, or OSMesa when EGL is missing (`modbot.viewing.gl`), so it
works on a headless machine. Encoders are checked and output files opened here first, so
a missing encoder or an unwritable path is one line before anything is simulated.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from modbot.genome.io import genome_to_dict
from modbot.genome.tree import Genome
from modbot.simulation.evaluate import EvalSettings
from modbot.viewing import gl
from modbot.viewing.encode import VideoError, require_encoder, video_format

#: OpenGL backends to try, in order (after MUJOCO_GL when it is set); tests replace it.
BACKENDS: tuple[str, ...] = gl.BACKENDS

WORKER = "modbot.viewing.video_worker"
MAX_SECONDS = 600.0
MAX_FPS = 120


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


def _check_writable(path: Path) -> None:
    try:
        with path.open("wb"):
            pass
    except OSError as exc:
        raise VideoError(f"cannot write {path}: {exc.strerror or exc}") from None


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
    for path in outputs:
        _check_writable(path)
    job = video_job(genome, settings, spec, outputs, title)
    outcome = gl.run_worker(WORKER, job, backends or BACKENDS, on_progress=on_progress)
    if not outcome.ok:
        for path in outputs:  # the empty files the writability check left
            if path.is_file() and path.stat().st_size == 0:
                path.unlink()
        return VideoOutcome(None, (), {}, outcome.reason)
    return VideoOutcome(outcome.backend, tuple(outputs), outcome.result)
