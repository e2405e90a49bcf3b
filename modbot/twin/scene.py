"""What the twin's camera sees besides the robot: the overhead camera, lights, the robot
marker on the root module's top face and the floor reference board.

The marker and the board are drawn from :mod:`modbot.tracking.markers` (the one owner of
their definitions, shared with `modbot markers` and `modbot track`) as textures on thin
boxes that take part in no contact and carry no mass.
"""

from __future__ import annotations

from collections.abc import Callable

import mujoco
import numpy as np

from modbot.genome.library import load_library
from modbot.twin.world import World
from modbot.simulation.phenotype import Phenotype

CAMERA_NAME = "twin_overhead"
#: Height of the overhead camera above the floor (m) and its vertical field of view (deg).
CAMERA_HEIGHT = 1.6
CAMERA_FOVY = 45.0


def _camera(spec: mujoco.MjSpec, world: World) -> None:
    cam = spec.worldbody.add_camera()
    cam.name = CAMERA_NAME
    cam.pos = [world.start[0], world.start[1], CAMERA_HEIGHT]
    cam.quat = [1.0, 0.0, 0.0, 0.0]  # looks straight down (-z), image up = +y
    cam.fovy = CAMERA_FOVY
    light = spec.worldbody.add_light()
    light.pos = [world.start[0], world.start[1], 3.0]
    light.dir = [0.0, 0.0, -1.0]
    light.diffuse = [0.6, 0.6, 0.6]


def _textured_box(
    spec: mujoco.MjSpec, body: mujoco.MjsBody, name: str, image: np.ndarray, size: tuple[float, float], pos: list[float]
) -> None:
    """A flat box of `size` (m) at `pos` in `body` showing `image` (grey or RGB uint8) on its top."""
    rgb = np.ascontiguousarray(np.repeat(image[:, :, None], 3, axis=2) if image.ndim == 2 else image, dtype=np.uint8)
    tex = spec.add_texture()
    tex.name = f"{name}_tex"
    tex.type = mujoco.mjtTexture.mjTEXTURE_2D
    tex.width, tex.height, tex.nchannel = rgb.shape[1], rgb.shape[0], 3
    tex.data = rgb[::-1].tobytes()  # MuJoCo's texture rows go bottom-up
    mat = spec.add_material()
    mat.name = f"{name}_mat"
    mat.textures[mujoco.mjtTextureRole.mjTEXROLE_RGB] = tex.name
    mat.texrepeat = [1.0, 1.0]
    mat.texuniform = False
    geom = body.add_geom()
    geom.name = name
    geom.type = mujoco.mjtGeom.mjGEOM_BOX
    geom.size = [size[0] / 2, size[1] / 2, 0.0004]
    geom.pos = pos
    geom.material = mat.name
    geom.contype = 0
    geom.conaffinity = 0
    geom.mass = 0.0
    geom.group = 1


def decorate_scene(phenotype: Phenotype, world: World) -> Callable[[mujoco.MjSpec], None]:
    """A spec decorator that adds the camera, and the markers when OpenCV and the markers are there."""

    def decorate(spec: mujoco.MjSpec) -> None:
        _camera(spec, world)
        try:
            from modbot.tracking import markers
        except ImportError:
            return
        root = phenotype.modules[0]
        top = float(load_library()[root.type].size[2]) / 2.0
        side = markers.DEFAULT_MARKER_MM / 1000.0
        pixels = 240
        image = markers.marker_image(markers.ROBOT_MARKER_ID, pixels, border_bits=1)
        _textured_box(spec, spec.body(f"m{root.index}"), "robot_marker", image, (side, side), [0.0, 0.0, top + 0.0004])
        board = markers.board_image(markers.FLOOR_BOARD, 2000.0)
        bw, bh = board.shape[1] / 2000.0, board.shape[0] / 2000.0
        cx, cy = board_centre(world, (bw, bh))
        _textured_box(spec, spec.worldbody, "floor_board", board, (bw, bh), [cx, cy, 0.0004])

    return decorate


def board_centre(world: World, size: tuple[float, float]) -> tuple[float, float]:
    """Where the board lies: beside the start, below it in the image, inside the camera's view."""
    return world.start[0], world.start[1] - 0.35 - size[1] / 2.0
