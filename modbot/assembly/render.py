"""Pictures of the robot for the assembly guide, rendered off-screen with mujoco.Renderer.

Rendering runs in a child process (`modbot.assembly.render_worker`) once per backend try:
MUJOCO_GL from the environment if set, then EGL, then OSMesa. When none works the caller
gets a reason instead of pictures, so the guide and robot file are still written.
"""

from __future__ import annotations

import json
import os
import subprocess
import sys
from dataclasses import dataclass
from pathlib import Path

from modbot.genome.io import genome_to_dict
from modbot.genome.tree import Genome

BACKENDS: tuple[str, ...] = ("egl", "osmesa")
TIMEOUT_S = 300.0


@dataclass(frozen=True)
class Picture:
    """One picture to render: the first `modules` realised modules, `highlight` coloured."""

    file: Path
    modules: int
    highlight: int | None = None


@dataclass(frozen=True)
class RenderOutcome:
    """What happened: the backend that worked and the files, or why nothing was rendered."""

    backend: str | None
    files: tuple[Path, ...]
    reason: str | None = None

    @property
    def ok(self) -> bool:
        return self.backend is not None


def backends_to_try() -> list[str]:
    """The user's MUJOCO_GL first (if set), then EGL, then OSMesa."""
    user = os.environ.get("MUJOCO_GL", "").strip().lower()
    return ([user] if user else []) + [b for b in BACKENDS if b != user]


def _last_line(text: str) -> str:
    lines = [line.strip() for line in text.strip().splitlines() if line.strip()]
    return lines[-1] if lines else "no output"


def render_pictures(genome: Genome, pictures: list[Picture], *, width: int = 800, height: int = 600) -> RenderOutcome:
    """Render every picture with the first backend that works; never raises for GL trouble."""
    if not pictures:
        return RenderOutcome(None, (), "nothing to render")
    job = json.dumps(
        {
            "genome": genome_to_dict(genome),
            "width": width,
            "height": height,
            "pictures": [{"file": str(p.file), "modules": p.modules, "highlight": p.highlight} for p in pictures],
        }
    )
    failures = []
    for backend in backends_to_try():
        env = dict(os.environ, MUJOCO_GL=backend, PYOPENGL_PLATFORM=backend)
        try:
            proc = subprocess.run(
                [sys.executable, "-m", "modbot.assembly.render_worker"],
                input=job,
                check=False,
                capture_output=True,
                text=True,
                env=env,
                timeout=TIMEOUT_S,
            )
        except subprocess.TimeoutExpired:
            failures.append(f"{backend}: timed out after {TIMEOUT_S:.0f} s")
            continue
        if proc.returncode == 0:
            return RenderOutcome(backend, tuple(p.file for p in pictures))
        failures.append(f"{backend}: {_last_line(proc.stderr)}")
    return RenderOutcome(None, (), "; ".join(failures))
