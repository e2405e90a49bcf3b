"""What is drawn around a robot in the viewer and in videos: a ground grid, a sky, and
per-frame scene geoms (the root's path, markers, arrows).

`decorate_spec` changes only how the floor and sky look (a material, textures, lights),
never a physics field, so a decorated model simulates exactly like the evaluation's.
"""

from __future__ import annotations

from collections.abc import Sequence

import mujoco
import numpy as np

#: Side of one grid square on the floor (m): the video's ruler.
GRID_SQUARE = 0.1
PATH_RGBA = (0.95, 0.45, 0.05, 1.0)  # the root's path inside the fitness window
WARMUP_PATH_RGBA = (0.45, 0.45, 0.45, 1.0)  # ... during the warm-up
START_RGBA = (0.10, 0.60, 0.15, 1.0)  # where the fitness window opened
PATH_HEIGHT = 0.003  # paths are drawn this far above the floor


def decorate_spec(spec: mujoco.MjSpec) -> None:
    """A grid of GRID_SQUARE squares on the floor and a gradient sky (appearance only)."""
    grid = spec.add_texture()
    grid.name = "modbot_grid"
    grid.type = mujoco.mjtTexture.mjTEXTURE_2D
    grid.builtin = mujoco.mjtBuiltin.mjBUILTIN_CHECKER
    grid.rgb1 = [0.88, 0.88, 0.86]
    grid.rgb2 = [0.80, 0.80, 0.78]
    grid.mark = mujoco.mjtMark.mjMARK_EDGE
    grid.markrgb = [0.45, 0.45, 0.45]
    grid.width = grid.height = 512
    material = spec.add_material()
    material.name = "modbot_grid"
    # texuniform: texrepeat counts textures per metre; one texture holds 2 x 2 squares
    material.texrepeat = [1.0 / (2 * GRID_SQUARE), 1.0 / (2 * GRID_SQUARE)]
    material.texuniform = True
    material.reflectance = 0.0  # a reflecting floor costs a second render pass
    textures = list(material.textures)
    textures[mujoco.mjtTextureRole.mjTEXROLE_RGB] = grid.name
    material.textures = textures
    floor = spec.geom("floor")
    if floor is not None:
        floor.material = material.name
        floor.rgba = [1.0, 1.0, 1.0, 1.0]
    sky = spec.add_texture()
    sky.name = "modbot_sky"
    sky.type = mujoco.mjtTexture.mjTEXTURE_SKYBOX
    sky.builtin = mujoco.mjtBuiltin.mjBUILTIN_GRADIENT
    sky.rgb1 = [0.62, 0.74, 0.86]
    sky.rgb2 = [0.95, 0.96, 0.98]
    sky.width = sky.height = 256
    spec.visual.headlight.ambient = [0.35, 0.35, 0.35]
    spec.visual.headlight.diffuse = [0.55, 0.55, 0.55]
    # shadows show where the robot touches the ground; a 1024 map costs a third of the
    # default 4096 in software rendering (EGL / OSMesa without a GPU) and looks the same
    spec.visual.quality.shadowsize = 1024


def on_ground(points: np.ndarray, height: float = PATH_HEIGHT) -> np.ndarray:
    """The points (n, 3) dropped onto the floor, just above it (a path drawn on the ground)."""
    out = np.array(points, dtype=float).reshape(-1, 3)
    out[:, 2] = height
    return out


_ARROWS = (mujoco.mjtGeom.mjGEOM_ARROW, mujoco.mjtGeom.mjGEOM_ARROW1, mujoco.mjtGeom.mjGEOM_ARROW2)


def _free_slot(scn: mujoco.MjvScene) -> mujoco.MjvGeom | None:
    """The scene's next geom, marked as no model object. mjv_initGeom leaves segid, objid and
    objtype as the slot's memory had them (a freed scene's geom, say): a decoration would then
    draw in some real geom's segmentation colour and take over its id (a module's pixels gone
    from a build picture, now and then)."""
    if scn.ngeom >= scn.maxgeom:
        return None
    g = scn.geoms[scn.ngeom]
    scn.ngeom += 1
    g.segid, g.objid, g.objtype = -1, -1, mujoco.mjtObj.mjOBJ_UNKNOWN
    return g


def add_segment(
    scn: mujoco.MjvScene,
    start: np.ndarray,
    end: np.ndarray,
    rgba: Sequence[float],
    width: float,
    kind: int = mujoco.mjtGeom.mjGEOM_CAPSULE,
) -> bool:
    """A capsule (or arrow, line) from start to end; False when the scene is full."""
    g = _free_slot(scn)
    if g is None:
        return False
    mujoco.mjv_initGeom(g, kind, np.zeros(3), np.zeros(3), np.zeros(9), np.asarray(rgba, dtype=np.float32))
    mujoco.mjv_connector(g, kind, width, np.asarray(start, dtype=float), np.asarray(end, dtype=float))
    if kind in _ARROWS:
        g.size[2] *= 2.0  # MuJoCo 4 draws an arrow half as long as mjv_connector's length
    g.category = mujoco.mjtCatBit.mjCAT_DECOR
    return True


def add_marker(scn: mujoco.MjvScene, pos: Sequence[float] | np.ndarray, rgba: Sequence[float], radius: float) -> bool:
    """A sphere at pos; False when the scene is full."""
    g = _free_slot(scn)
    if g is None:
        return False
    mujoco.mjv_initGeom(
        g,
        mujoco.mjtGeom.mjGEOM_SPHERE,
        np.array([radius, radius, radius]),
        np.asarray(pos, dtype=float),
        np.eye(3).reshape(9),
        np.asarray(rgba, dtype=np.float32),
    )
    g.category = mujoco.mjtCatBit.mjCAT_DECOR
    return True


def add_path(
    scn: mujoco.MjvScene, points: np.ndarray, rgba: Sequence[float], width: float, max_segments: int = 2000
) -> int:
    """The polyline through points (n, 3) as capsules, at most max_segments (evenly
    thinned); returns how many segments were drawn."""
    pts = np.asarray(points, dtype=float).reshape(-1, 3)
    if len(pts) < 2:
        return 0
    if len(pts) - 1 > max_segments:
        keep = np.unique(np.linspace(0, len(pts) - 1, max_segments + 1).round().astype(int))
        pts = pts[keep]
    moved = np.linalg.norm(np.diff(pts, axis=0), axis=1) > 1e-9  # a resting root adds no segment
    drawn = 0
    for a, b in zip(pts[:-1][moved], pts[1:][moved]):
        if not add_segment(scn, a, b, rgba, width):
            break
        drawn += 1
    return drawn
