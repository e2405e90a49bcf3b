"""Drawing on rendered frames with Pillow, and where 3D points land in them.

`project` maps world points to pixels with the camera MuJoCo rendered from (the average of
the scene's two eye cameras, as `mjr_render` uses for a mono view), so labels, arrows'
names and captions can be drawn as crisp 2D text at the right places, and every label can
be listed in a manifest that tests read instead of pixels.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from functools import lru_cache
from typing import Any

import numpy as np

RGB = tuple[int, int, int]


@dataclass(frozen=True)
class Camera:
    """A pinhole camera as MuJoCo renders it: position, forward and up, the near plane's
    half height and vertical centre, and the image size."""

    pos: np.ndarray
    forward: np.ndarray
    up: np.ndarray
    near: float
    half_height: float
    center_y: float
    center_x: float
    width: int
    height: int

    @classmethod
    def from_scene(cls, mujoco: Any, scene: Any, width: int, height: int) -> Camera:
        gl = mujoco.mjv_averageCamera(scene.camera[0], scene.camera[1])
        return cls(
            np.array(gl.pos, dtype=float),
            np.array(gl.forward, dtype=float),
            np.array(gl.up, dtype=float),
            float(gl.frustum_near),
            float(gl.frustum_top - gl.frustum_bottom) / 2.0,
            float(gl.frustum_top + gl.frustum_bottom) / 2.0,
            float(gl.frustum_center),
            width,
            height,
        )

    def project(self, points: np.ndarray) -> np.ndarray:
        """(n, 3) world points -> (n, 2) pixel coordinates (x right, y down); points behind
        the camera get nan."""
        p = np.asarray(points, dtype=float).reshape(-1, 3) - self.pos
        right = np.cross(self.forward, self.up)
        z = p @ self.forward
        with np.errstate(divide="ignore", invalid="ignore"):
            x = (p @ right) * self.near / z
            y = (p @ self.up) * self.near / z
        half_width = self.half_height * self.width / self.height
        u = ((x - self.center_x) / half_width + 1.0) / 2.0 * self.width
        v = (1.0 - (y - self.center_y) / self.half_height) / 2.0 * self.height
        out = np.stack([u, v], axis=1)
        out[z <= 0] = np.nan
        return out


@lru_cache(maxsize=8)
def font(size: int) -> Any:
    """Pillow's bundled scalable font (no system fonts needed)."""
    from PIL import ImageFont

    return ImageFont.load_default(size=size)


def to_rgb(rgba: Sequence[float]) -> RGB:
    return (int(round(255 * rgba[0])), int(round(255 * rgba[1])), int(round(255 * rgba[2])))


def text_size(draw: Any, text: str, size: int) -> tuple[int, int]:
    left, top, right, bottom = draw.textbbox((0, 0), text, font=font(size))
    return int(right - left), int(bottom - top)


def label(
    draw: Any,
    xy: tuple[float, float],
    text: str,
    *,
    size: int = 15,
    fill: RGB = (255, 255, 255),
    ink: RGB = (20, 20, 20),
    outline: RGB = (20, 20, 20),
) -> tuple[int, int, int, int]:
    """Text in a rounded box centred on xy; returns the box (x0, y0, x1, y1)."""
    w, h = text_size(draw, text, size)
    pad = max(3, size // 4)
    x0, y0 = int(round(xy[0] - w / 2 - pad)), int(round(xy[1] - h / 2 - pad))
    box = (x0, y0, x0 + w + 2 * pad, y0 + h + 2 * pad)
    draw.rounded_rectangle(box, radius=pad + 1, fill=fill, outline=outline, width=1)
    draw.text((xy[0], xy[1]), text, font=font(size), fill=ink, anchor="mm")
    return box


def bar_height(draw: Any, n_lines: int, size: int = 16) -> int:
    """Height in pixels of a caption bar of n_lines lines."""
    return (text_size(draw, "Ag", size)[1] + 6) * n_lines + 8


def caption_bar(draw: Any, width: int, y: int, lines: Sequence[str], *, size: int = 16) -> tuple[int, int]:
    """Lines of text on a translucent dark bar from height y; returns the bar's (top, bottom)."""
    line_h = text_size(draw, "Ag", size)[1] + 6
    top, bottom = y, y + bar_height(draw, len(lines), size)
    draw.rectangle((0, top, width, bottom), fill=(0, 0, 0, 150))
    for k, line in enumerate(lines):
        draw.text((10, top + 4 + k * line_h), line, font=font(size), fill=(255, 255, 255, 255))
    return top, bottom
