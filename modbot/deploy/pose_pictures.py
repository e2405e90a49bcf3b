"""Pictures of the assembly check's poses, rendered off-screen like the assembly guide's.

Same backend order as modbot.assembly.render (the user's MUJOCO_GL, then EGL, then
OSMesa), one child process per try (`modbot.deploy.pose_worker`); when no backend works the
caller gets the reason instead of pictures and the check's text still stands.
"""

from __future__ import annotations

import json
import os
import subprocess
import sys
from collections.abc import Sequence
from pathlib import Path

from modbot.assembly.render import TIMEOUT_S, RenderOutcome, backends_to_try
from modbot.assembly.robot_file import RobotFile
from modbot.deploy.pose import PoseStep
from modbot.genome.io import genome_to_dict


def picture_name(step: PoseStep) -> str:
    """pose-00-zero.png, pose-01-id3.png, ..."""
    return f"pose-{step.number:02d}-" + ("zero" if step.servo_id is None else f"id{step.servo_id}") + ".png"


def render_poses(
    robot: RobotFile, steps: Sequence[PoseStep], out: Path, *, width: int = 800, height: int = 600
) -> RenderOutcome:
    """One PNG per pose in `out` (created); never raises for GL trouble."""
    out.mkdir(parents=True, exist_ok=True)
    by_path = {pm.path: pm.index for pm in robot.phenotype().modules}
    files = tuple(out / picture_name(s) for s in steps)
    pictures = [
        {
            "file": str(out / picture_name(s)),
            "pose": [float(a) for a in s.pose],
            "highlight": None if s.joint is None else by_path[robot.joints[s.joint].path],
        }
        for s in steps
    ]
    job = json.dumps({"genome": genome_to_dict(robot.genome), "width": width, "height": height, "pictures": pictures})
    failures = []
    for backend in backends_to_try():
        env = dict(os.environ, MUJOCO_GL=backend, PYOPENGL_PLATFORM=backend)
        try:
            proc = subprocess.run(
                [sys.executable, "-m", "modbot.deploy.pose_worker"],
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
            return RenderOutcome(backend, files)
        lines = [ln.strip() for ln in proc.stderr.strip().splitlines() if ln.strip()]
        failures.append(f"{backend}: {lines[-1] if lines else 'no output'}")
    return RenderOutcome(None, (), "; ".join(failures))
