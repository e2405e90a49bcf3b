"""Off-screen pictures of a robot in given joint poses, run in a child process by pose_pictures.

MuJoCo picks its OpenGL backend when first imported, so each backend try is a fresh process
(as for the assembly pictures). Reads one JSON job on stdin: {"genome": {...}, "width": W,
"height": H, "pictures": [{"file": PATH, "pose": [rad per joint], "highlight": I or null}]}
and writes one PNG per picture: the whole robot standing as built, its joints at the pose,
module I (the servo that moved) in the highlight colour, every module numbered as in the
guide, all from the same camera.
"""

from __future__ import annotations

import json
import sys
from typing import Any

import numpy as np

HIGHLIGHT_RGBA = (0.92, 0.16, 0.10, 1.0)


def render_job(job: dict[str, Any]) -> list[str]:
    import mujoco
    from PIL import Image

    from modbot.genome.io import genome_from_dict
    from modbot.simulation.builder import build_spec
    from modbot.simulation.phenotype import realise

    phenotype = realise(genome_from_dict(job["genome"]))
    width, height = int(job["width"]), int(job["height"])
    spec = build_spec(phenotype)
    spec.visual.global_.offwidth = max(width, 640)
    spec.visual.global_.offheight = max(height, 480)
    for pm in phenotype.modules:  # a label site per module, numbered like the guide
        body = next(b for b in spec.bodies if b.name == f"m{pm.index}")
        site = body.add_site()
        site.name = str(pm.index + 1)
        site.size = [0.001, 0.001, 0.001]
        site.rgba = [0.0, 0.0, 0.0, 1.0]
    model = spec.compile()
    original = model.geom_rgba.copy()
    joints = [pm for pm in phenotype.modules if pm.movable]
    lo = np.min([p.position - p.half_extents for p in phenotype.modules], axis=0)
    hi = np.max([p.position + p.half_extents for p in phenotype.modules], axis=0)
    written = []
    for pic in job["pictures"]:
        model.geom_rgba[:] = original
        highlight = pic.get("highlight")
        if highlight is not None:
            for suffix in ("", "_fixed", "_moving"):
                gid = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_GEOM, f"m{highlight}{suffix}")
                if gid >= 0:
                    model.geom_rgba[gid] = HIGHLIGHT_RGBA
        data = mujoco.MjData(model)
        for pm, angle in zip(joints, pic["pose"]):
            jid = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_JOINT, f"j{pm.index}")
            data.qpos[model.jnt_qposadr[jid]] = float(angle)
        mujoco.mj_forward(model, data)
        cam = mujoco.MjvCamera()
        mujoco.mjv_defaultFreeCamera(model, cam)
        cam.lookat[:] = (lo + hi) / 2.0
        cam.distance = 1.3 * float(np.linalg.norm(hi - lo)) + 0.2
        cam.azimuth, cam.elevation = 135.0, -30.0
        opt = mujoco.MjvOption()
        opt.label = mujoco.mjtLabel.mjLABEL_SITE
        with mujoco.Renderer(model, height, width) as renderer:
            renderer.update_scene(data, cam, opt)
            pixels = renderer.render()
        Image.fromarray(pixels).save(pic["file"])
        written.append(pic["file"])
    return written


def main() -> int:
    job = json.loads(sys.stdin.read())
    print(json.dumps({"written": render_job(job)}))
    return 0


if __name__ == "__main__":
    sys.exit(main())
