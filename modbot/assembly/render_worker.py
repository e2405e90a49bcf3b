"""Off-screen pictures of a robot, run in a child process by `modbot.assembly.render`.

Reads one JSON job on stdin: {"genome": {...}, "servo_ids": {path: id}, "width": W,
"height": H, "pictures": [{"file": PATH, "modules": K, "highlight": I or null, "title": T}]}
and writes one PNG per picture showing the first K realised modules, all from the same
camera, with what a builder needs drawn on it:

- every module labelled at its centre: its Dynamixel ID for a servo module ("ID 3"), its
  module number for a Rect ("2"), as in the guide;
- a world axis triad (X red, Y green, Z blue) and an arrow for the robot's front (the root's
  +X face);
- in a step picture, the new module highlighted (red; its moving half lighter red) and the
  face of its parent it attaches to named ("+X of 1");
- servo modules' fixed and moving halves in two colours, the horn side (+Z) marked with a
  dark disc, and a legend of all of it; the title of the step on top.

Prints one JSON line {"written": [...], "manifests": [...]}: per picture, every label, the
highlight, the face names, the axes, the front arrow and the legend entries with their
pixel positions, so tests check what was drawn without reading pixels.
"""

from __future__ import annotations

import json
import sys
from typing import Any

import numpy as np

from modbot.viewing.gl import WORKER_FAILED

HIGHLIGHT_RGBA = (0.92, 0.16, 0.10, 1.0)
HIGHLIGHT_MOVING_RGBA = (1.0, 0.55, 0.48, 1.0)
HORN_RGBA = (0.12, 0.12, 0.12, 1.0)
AXIS_RGBA = {"X": (0.80, 0.10, 0.10, 1.0), "Y": (0.10, 0.60, 0.15, 1.0), "Z": (0.15, 0.30, 0.85, 1.0)}
FRONT_RGBA = (0.98, 0.60, 0.05, 1.0)
AXIS_LENGTH = 0.08
HORN_RADIUS = 0.011
HORN_HALF_THICKNESS = 0.0015


def _world_bounds(modules: Any) -> tuple[np.ndarray, np.ndarray]:
    lo = np.min([p.position - p.half_extents for p in modules], axis=0)
    hi = np.max([p.position + p.half_extents for p in modules], axis=0)
    return lo, hi


def _decorations(full: Any) -> dict[str, Any]:
    """Where the axis triad and the front arrow go: beside the final robot, on the floor."""
    lo, _hi = _world_bounds(full.modules)
    origin = np.array([lo[0] - 0.06, lo[1] - 0.06, 0.002])
    root = full.modules[0]
    front = root.rotation.astype(float) @ np.array([1.0, 0.0, 0.0])
    front[2] = 0.0
    front /= np.linalg.norm(front)
    # from the edge of the robot's footprint in the front direction, a little out
    reach = float(np.max((np.array([p.position for p in full.modules]) - root.position) @ front))
    start = root.position + front * (reach + 0.06)
    start[2] = 0.003
    return {
        "origin": origin,
        "axes": {name: origin + AXIS_LENGTH * np.eye(3)[k] for k, name in enumerate("XYZ")},
        "front": (start, start + 0.09 * front, front),
    }


def _camera(mujoco: Any, model: Any, full: Any, deco: dict[str, Any]) -> Any:
    """One camera for every picture: the whole final robot and its marks, from the front-left."""
    lo, hi = _world_bounds(full.modules)
    pts = np.array([lo, hi, deco["origin"], *deco["axes"].values(), deco["front"][1]])
    lo, hi = pts.min(axis=0), pts.max(axis=0)
    cam = mujoco.MjvCamera()
    mujoco.mjv_defaultFreeCamera(model, cam)
    cam.lookat[:] = (lo + hi) / 2.0
    cam.distance = 0.95 * float(np.linalg.norm(hi - lo)) + 0.12
    cam.azimuth = 135.0
    cam.elevation = -30.0
    return cam


def _add_horn_marks(mujoco: Any, spec: Any, partial: Any, lib: Any) -> list[int]:
    """A dark disc on the +Z (horn) side of every servo module; their module numbers."""
    marked = []
    for pm in partial.modules:
        if not pm.movable:
            continue
        body = spec.body(f"m{pm.index}")
        half_z = float(lib[pm.type].size[2]) / 2.0
        disc = body.add_geom()
        disc.name = f"m{pm.index}_horn"
        disc.type = mujoco.mjtGeom.mjGEOM_CYLINDER
        disc.size = [HORN_RADIUS, HORN_HALF_THICKNESS, 0.0]
        disc.pos = [0.0, 0.0, half_z + HORN_HALF_THICKNESS * 0.5]
        disc.rgba = list(HORN_RGBA)
        disc.contype = 0
        disc.conaffinity = 0
        disc.mass = 0.0
        marked.append(pm.index + 1)
    return marked


def _legend_entries(partial: Any, highlight: int | None) -> list[tuple[str, tuple[float, ...]]]:
    from modbot.genome.library import RECT, SERVO, load_library

    lib = load_library()
    entries: list[tuple[str, tuple[float, ...]]] = []
    if any(pm.type == RECT for pm in partial.modules):
        entries.append(("Rect module, labelled with its module number", lib[RECT].rgba))
    if any(pm.type == SERVO for pm in partial.modules):
        servo = lib[SERVO]
        entries.append(("servo: fixed half (body, -X end to its parent), labelled ID n", servo.rgba))
        entries.append(("servo: moving half (bracket: children attach here)", servo.moving_rgba or servo.rgba))
        entries.append(("horn side (+Z, the joint axis)", HORN_RGBA))
    if highlight is not None:
        entries.append(("the module added in this step", HIGHLIGHT_RGBA))
    entries.append(("X, Y, Z: world axes; arrow: the robot's front (root +X)", FRONT_RGBA))
    return entries


def _draw_legend(draw: Any, entries: list[tuple[str, tuple[float, ...]]], height: int) -> list[dict[str, Any]]:
    from modbot.viewing.overlay import font, text_size, to_rgb

    size = 13
    line = text_size(draw, "Ag", size)[1] + 8
    width = max(text_size(draw, text, size)[0] for text, _ in entries) + 40
    top = height - 10 - line * len(entries) - 8
    draw.rounded_rectangle((8, top, 8 + width, height - 10), radius=6, fill=(255, 255, 255, 225), outline=(90, 90, 90))
    out = []
    for k, (text, rgba) in enumerate(entries):
        y = top + 6 + k * line
        draw.rectangle((16, y + 2, 30, y + line - 6), fill=to_rgb(rgba), outline=(40, 40, 40))
        draw.text((38, y), text, font=font(size), fill=(20, 20, 20))
        out.append({"text": text, "rgba": list(rgba), "xy": [16, y]})
    return out


def _axis_labels(draw: Any, camera: Any, deco: dict[str, Any]) -> list[dict[str, Any]]:
    """The axis names just beyond each axis's tip; their places, for the manifest."""
    from modbot.viewing.overlay import label, to_rgb

    axes = []
    tips = camera.project(np.array(list(deco["axes"].values())))
    origin_xy = camera.project(deco["origin"][None])[0]
    for (name, _), xy in zip(deco["axes"].items(), tips):
        out = xy + 14.0 * (xy - origin_xy) / max(1.0, float(np.linalg.norm(xy - origin_xy)))
        label(draw, (out[0], out[1]), name, size=13, fill=(255, 255, 255), outline=to_rgb(AXIS_RGBA[name]))
        axes.append({"axis": name, "xy": [float(out[0]), float(out[1])]})
    return axes


def _overlay(
    pixels: np.ndarray,
    camera: Any,
    partial: Any,
    pic: dict[str, Any],
    ids: dict[str, int],
    deco: dict[str, Any],
    horns: list[int],
) -> tuple[Any, dict[str, Any]]:
    """Labels, face name, axis names, legend and title on the rendered picture."""
    from PIL import Image, ImageDraw

    from modbot.genome.library import SERVO, load_library
    from modbot.viewing.overlay import label, to_rgb

    lib = load_library()
    image = Image.fromarray(pixels).convert("RGBA")
    layer = Image.new("RGBA", image.size, (0, 0, 0, 0))
    draw = ImageDraw.Draw(layer)
    highlight = pic.get("highlight")
    labels, faces = [], []
    centres = camera.project(np.array([pm.position for pm in partial.modules]))
    for pm, xy in zip(partial.modules, centres):
        servo = pm.type == SERVO
        text = f"ID {ids[pm.path]}" if servo and pm.path in ids else str(pm.index + 1)
        new = highlight == pm.index
        label(
            draw,
            (xy[0], xy[1]),
            text,
            fill=(255, 240, 235) if new else (255, 255, 255),
            outline=to_rgb(HIGHLIGHT_RGBA) if new else (30, 30, 30),
        )
        labels.append(
            {
                "module": pm.index + 1,
                "kind": "servo" if servo else "rect",
                "text": text,
                "servo_id": ids.get(pm.path) if servo else None,
                "xy": [float(xy[0]), float(xy[1])],
            }
        )
    if highlight is not None and partial.modules[highlight].parent is not None:
        new = partial.modules[highlight]
        parent = partial.modules[new.parent]
        socket = lib[parent.type].socket(str(new.socket))
        face = parent.position + parent.rotation @ socket.position
        face_xy, parent_xy, robot_xy = camera.project(
            np.array([face, parent.position, np.mean([p.position for p in partial.modules], axis=0)])
        )
        # beside the joint, not over the new module: across the socket normal's image,
        # on the side away from the rest of the robot
        normal = face_xy - parent_xy
        side = np.array([-normal[1], normal[0]])
        if not np.isfinite(side).all() or np.linalg.norm(side) < 1.0:
            side = np.array([-1.0, -1.0])
        if np.dot(side, face_xy - robot_xy) < 0:
            side = -side
        spot = face_xy + 90.0 * side / np.linalg.norm(side)
        text = f"{str(new.socket).upper()} of {parent.index + 1}"
        draw.line([tuple(face_xy), tuple(spot)], fill=(*to_rgb(HIGHLIGHT_RGBA), 255), width=2)
        r = 4
        draw.ellipse((face_xy[0] - r, face_xy[1] - r, face_xy[0] + r, face_xy[1] + r), fill=to_rgb(HIGHLIGHT_RGBA))
        label(draw, (spot[0], spot[1]), text, size=14, fill=(255, 250, 220), outline=to_rgb(HIGHLIGHT_RGBA))
        faces.append(
            {
                "module": parent.index + 1,
                "face": str(new.socket).upper(),
                "for_module": new.index + 1,
                "text": text,
                "xy": [float(face_xy[0]), float(face_xy[1])],
                "label_xy": [float(spot[0]), float(spot[1])],
            }
        )
    axes = _axis_labels(draw, camera, deco)
    _start, end, direction = deco["front"]
    front_xy = camera.project(end[None])[0]
    label(draw, (front_xy[0], front_xy[1] - 14), "front", size=13, fill=(255, 248, 230), outline=to_rgb(FRONT_RGBA))
    legend = _draw_legend(draw, _legend_entries(partial, highlight), image.size[1])
    title = str(pic.get("title") or "")
    if title:
        label(draw, (image.size[0] / 2, 18), title, size=15, fill=(255, 255, 255), outline=(120, 120, 120))
    manifest = {
        "file": pic["file"],
        "modules": len(partial.modules),
        "title": title,
        "labels": labels,
        "highlight": None
        if highlight is None
        else {"module": highlight + 1, "rgba": list(HIGHLIGHT_RGBA), "geoms": pic.get("_highlight_geoms", [])},
        "faces": faces,
        "axes": axes,
        "front": {"xy": [float(front_xy[0]), float(front_xy[1])], "direction": [float(v) for v in direction]},
        "horn_marks": horns,
        "legend": legend,
    }
    return Image.alpha_composite(image, layer).convert("RGB"), manifest


def render_job(job: dict[str, Any]) -> dict[str, Any]:
    import mujoco

    from modbot.genome.io import genome_from_dict
    from modbot.genome.library import load_library
    from modbot.simulation.builder import build_spec
    from modbot.simulation.phenotype import Phenotype, realise
    from modbot.viewing.overlay import Camera
    from modbot.viewing.scene import add_segment

    lib = load_library()
    full = realise(genome_from_dict(job["genome"]))
    ids = {str(k): int(v) for k, v in (job.get("servo_ids") or {}).items()}
    width, height = int(job["width"]), int(job["height"])
    deco = _decorations(full)
    written, manifests = [], []
    for pic in job["pictures"]:
        k = int(pic["modules"])
        partial = Phenotype(full.modules[:k], ())  # breadth-first: parents come first
        spec = build_spec(partial)
        spec.visual.global_.offwidth = max(width, 640)
        spec.visual.global_.offheight = max(height, 480)
        spec.visual.headlight.ambient = [0.3, 0.3, 0.3]
        spec.visual.headlight.diffuse = [0.5, 0.5, 0.5]
        spec.visual.quality.shadowsize = 2048
        horns = _add_horn_marks(mujoco, spec, partial, lib)
        model = spec.compile()
        highlight = pic.get("highlight")
        if highlight is not None:
            geoms = []
            for suffix, rgba in (("", HIGHLIGHT_RGBA), ("_fixed", HIGHLIGHT_RGBA), ("_moving", HIGHLIGHT_MOVING_RGBA)):
                gid = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_GEOM, f"m{highlight}{suffix}")
                if gid >= 0:
                    model.geom_rgba[gid] = rgba
                    geoms.append(f"m{highlight}{suffix}")
            pic = {**pic, "_highlight_geoms": geoms}
        data = mujoco.MjData(model)
        mujoco.mj_forward(model, data)
        with mujoco.Renderer(model, height, width) as renderer:
            renderer.update_scene(data, _camera(mujoco, model, full, deco))
            scn = renderer.scene
            for name, tip in deco["axes"].items():
                add_segment(scn, deco["origin"], tip, AXIS_RGBA[name], 0.004, mujoco.mjtGeom.mjGEOM_ARROW)
            start, end, _ = deco["front"]
            add_segment(scn, start, end, FRONT_RGBA, 0.008, mujoco.mjtGeom.mjGEOM_ARROW)
            camera = Camera.from_scene(mujoco, scn, width, height)
            pixels = renderer.render()
        image, manifest = _overlay(pixels, camera, partial, pic, ids, deco, horns)
        image.save(pic["file"])
        written.append(pic["file"])
        manifests.append(manifest)
    return {"written": written, "manifests": manifests}


def main() -> int:
    job = json.loads(sys.stdin.read())
    try:
        result = render_job(job)
    except OSError as exc:
        print(f"cannot write a picture: {exc.strerror or exc}", file=sys.stderr)
        return WORKER_FAILED
    print(json.dumps(result))
    return 0


if __name__ == "__main__":
    sys.exit(main())
