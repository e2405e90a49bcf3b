"""Which parts of a rendered robot the camera sees: a segmentation render (MuJoCo's id
colours: the geom every pixel shows), pixel counts per module, horn and face mark, and the
ring of camera directions a step's view is chosen from (`render_worker`)."""

from __future__ import annotations

from typing import Any

import numpy as np

#: Camera directions tried for a step, in order: (azimuth, elevation) in degrees; the first
#: is the one view every picture used before. Elevation > 0 looks from below the floor,
#: which is then not drawn.
VIEWS: tuple[tuple[float, float], ...] = (
    (135.0, -30.0),
    (45.0, -30.0),
    (-135.0, -30.0),
    (-45.0, -30.0),
    (90.0, -35.0),
    (180.0, -35.0),
    (-90.0, -35.0),
    (0.0, -35.0),
    (135.0, -65.0),
    (-45.0, -65.0),
    (45.0, -65.0),
    (-135.0, -65.0),
    (135.0, -8.0),
    (45.0, -8.0),
    (-135.0, -8.0),
    (-45.0, -8.0),
    (135.0, 25.0),
    (45.0, 25.0),
    (-135.0, 25.0),
    (-45.0, 25.0),
)


#: Pixels of a part (in the full-size picture) below which it does not count as visible.
MIN_PIXELS = 25


SCORE_SIZE = (200, 150)  # the small segmentation renders a view is chosen with


def view_name(azimuth: float, elevation: float) -> str:
    """Where the camera stands, in the robot's words: "from the front-right, above"."""
    a = np.radians(azimuth)
    x, y = -np.cos(a), -np.sin(a)  # the camera sits opposite its viewing direction
    ns = "front" if x > 0.38 else "back" if x < -0.38 else ""
    ew = "left" if y > 0.38 else "right" if y < -0.38 else ""
    side = "-".join(w for w in (ns, ew) if w)
    height = "from below" if elevation > 0 else "from above" if elevation < -50 else "above" if elevation < -15 else ""
    if height == "from above":
        return f"from above, {side} side"
    return f"from the {side}" + (f", {height}" if height else ", level")


def module_geoms(mujoco: Any, model: Any, n: int) -> dict[str, Any]:
    """Geom ids by what they show: each module's body geoms, each horn disc, the face mark."""

    def gid(name: str) -> int:
        return int(mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_GEOM, name))

    bodies = {i: [g for g in (gid(f"m{i}"), gid(f"m{i}_fixed"), gid(f"m{i}_moving")) if g >= 0] for i in range(n)}
    horns = {i: gid(f"m{i}_horn") for i in range(n) if gid(f"m{i}_horn") >= 0}
    return {"bodies": bodies, "horns": horns, "face": gid("face"), "floor": gid("floor")}


def segmentation(mujoco: Any, renderer: Any) -> np.ndarray:
    """(H, W, 2) object id and type per pixel of the renderer's current scene (-1: nothing).

    MuJoCo's own segmentation mode fails on the colours that multisampling blends at edges
    (ids past the scene's end); this decodes the same id colours and drops those pixels."""
    scn = renderer.scene
    flags = scn.flags.copy()
    scn.flags[mujoco.mjtRndFlag.mjRND_SEGMENT] = True
    scn.flags[mujoco.mjtRndFlag.mjRND_IDCOLOR] = True
    try:
        rgb = renderer.render().astype(np.int64)
    finally:
        scn.flags[:] = flags
    segid = rgb[..., 0] + rgb[..., 1] * 256 + rgb[..., 2] * 65536
    table = np.full((scn.ngeom + 1, 2), -1, dtype=np.int64)
    for g in scn.geoms[: scn.ngeom]:
        if 0 <= g.segid < scn.ngeom:  # decorations added to the scene by hand carry no valid segid
            table[g.segid + 1] = (g.objid, g.objtype)
    return table[np.where(segid <= scn.ngeom, segid, 0)]


def pixel_counts(mujoco: Any, seg: np.ndarray, ngeom: int) -> np.ndarray:
    """Pixels per model geom id in a segmentation render."""
    ids = seg[..., 0][seg[..., 1] == int(mujoco.mjtObj.mjOBJ_GEOM)]
    ids = ids[(ids >= 0) & (ids < ngeom)]
    return np.bincount(ids, minlength=ngeom)


def part_pixels(counts: np.ndarray, geoms: dict[str, Any], scale: float) -> dict[str, Any]:
    """Pixels (scaled to the full picture) of every module, horn and the face mark."""
    modules = {i: float(sum(counts[g] for g in gs)) * scale for i, gs in geoms["bodies"].items()}
    for i, g in geoms["horns"].items():
        modules[i] += float(counts[g]) * scale
    horns = {i: float(counts[g]) * scale for i, g in geoms["horns"].items()}
    face = float(counts[geoms["face"]]) * scale if geoms["face"] >= 0 else None
    return {"modules": modules, "horns": horns, "face": face}


def view_score(vis: dict[str, Any], highlight: int | None) -> tuple[int, int, float]:
    """(needs met, parts visible, pixels of the least visible need): higher is better."""
    needs = []
    if highlight is not None:
        needs.append(vis["modules"].get(highlight, 0.0))
        if highlight in vis["horns"]:
            needs.append(vis["horns"][highlight])
        if vis["face"] is not None:
            needs.append(vis["face"])
    met = sum(v >= MIN_PIXELS for v in needs)
    seen = sum(v >= MIN_PIXELS for v in vis["modules"].values()) + sum(v >= MIN_PIXELS for v in vis["horns"].values())
    return met, seen, min(needs) if needs else 0.0


def set_floor(model: Any, geoms: dict[str, Any], view: tuple[float, float], rgba: np.ndarray) -> None:
    """Draw the floor, unless the camera looks from below it."""
    if geoms["floor"] >= 0:
        model.geom_rgba[geoms["floor"]] = rgba
        if view[1] > 0:
            model.geom_rgba[geoms["floor"], 3] = 0.0
