"""Pictures of the assembly check's poses, rendered off-screen like the assembly guide's.

The same off-screen runner as the assembly guide's (`modbot.viewing.gl`: the user's MUJOCO_GL,
then EGL, then OSMesa, one child process per try of `modbot.deploy.pose_worker`); when no
backend works the caller gets the reason instead of pictures and the check's text still stands.
"""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path

from modbot.assembly.render import RenderOutcome
from modbot.assembly.robot_file import RobotFile
from modbot.deploy.pose import PoseStep
from modbot.errors import ModbotError
from modbot.genome.io import genome_to_dict
from modbot.userfiles import StagedOutputs
from modbot.viewing import gl


def picture_name(step: PoseStep) -> str:
    """pose-00-zero.png, pose-01-id3.png, ..."""
    return f"pose-{step.number:02d}-" + ("zero" if step.servo_id is None else f"id{step.servo_id}") + ".png"


def render_poses(
    robot: RobotFile, steps: Sequence[PoseStep], out: Path, *, width: int = 800, height: int = 600
) -> RenderOutcome:
    """One PNG per pose in `out` (created), through modbot's one writer; never raises for GL
    trouble (ModbotError for an output that must not be written)."""
    by_path = {pm.path: pm.index for pm in robot.phenotype().modules}
    files = tuple(out / picture_name(s) for s in steps)
    with StagedOutputs(files, "picture", ModbotError, make_folder=True) as staged:
        pictures = [
            {
                "file": str(tmp),
                "pose": [float(a) for a in s.pose],
                "highlight": None if s.joint is None else by_path[robot.joints[s.joint].path],
            }
            for tmp, s in zip(staged.temporaries, steps)
        ]
        job = {"genome": genome_to_dict(robot.genome), "width": width, "height": height, "pictures": pictures}
        outcome = gl.run_worker("modbot.deploy.pose_worker", job)
        if not outcome.ok:
            return RenderOutcome(None, (), outcome.reason)
        staged.publish()
    return RenderOutcome(outcome.backend, files)
