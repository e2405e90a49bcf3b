"""Marks drawn over a rendered robot with Pillow: labels that never overlap (each at its
anchor or the nearest free spot, with a leader line), a visible spot of a part to put a
label on, and the legend in the bottom corner away from the axes."""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

import numpy as np


def legend_box(draw: Any, entries: list[tuple[str, tuple[float, ...]]], size: tuple[int, int], avoid: Any) -> Any:
    """Where the legend goes: a bottom corner (left, else right) well away from the point
    `avoid` (the axes' origin on the picture), else whichever of them and the top right is
    farthest from it, as (x0, y0, x1, y1)."""
    from modbot.viewing.overlay import text_size

    line = text_size(draw, "Ag", 13)[1] + 8
    w = max(text_size(draw, text, 13)[0] for text, _ in entries) + 40
    h = line * len(entries) + 8
    left = (8, size[1] - 10 - h, 8 + w, size[1] - 10)
    right = (size[0] - 8 - w, size[1] - 10 - h, size[0] - 8, size[1] - 10)
    x, y = float(avoid[0]), float(avoid[1])

    def distance(box: tuple[float, ...]) -> float:  # from the point to the box, 0 inside
        dx = max(box[0] - x, 0.0, x - box[2])
        dy = max(box[1] - y, 0.0, y - box[3])
        return float(np.hypot(dx, dy))

    top = (size[0] - 8 - w, 58, size[0] - 8, 58 + h)  # under the title, when both bottoms cover it
    for box in (left, right):
        if distance(box) >= 90.0:
            return box
    return max((left, right, top), key=distance)


def draw_legend(
    draw: Any, entries: list[tuple[str, tuple[float, ...]]], height: int, box: Any = None
) -> list[dict[str, Any]]:
    from modbot.viewing.overlay import font, text_size, to_rgb

    size = 13
    line = text_size(draw, "Ag", size)[1] + 8
    width = max(text_size(draw, text, size)[0] for text, _ in entries) + 40
    x0, top = (8, height - 10 - line * len(entries) - 8) if box is None else (int(box[0]), int(box[1]))
    draw.rounded_rectangle(
        (x0, top, x0 + width, top + line * len(entries) + 8), radius=6, fill=(255, 255, 255, 225), outline=(90, 90, 90)
    )
    out = []
    for k, (text, rgba) in enumerate(entries):
        y = top + 6 + k * line
        draw.rectangle((x0 + 8, y + 2, x0 + 22, y + line - 6), fill=to_rgb(rgba), outline=(40, 40, 40))
        draw.text((x0 + 30, y), text, font=font(size), fill=(20, 20, 20))
        out.append({"text": text, "rgba": list(rgba), "xy": [x0 + 8, y]})
    return out


class Placer:
    """Label boxes that never overlap: each new label goes at its anchor or the nearest free
    spot of a ring around it (then a leader line shows what it names)."""

    OFFSETS = [(0, 0)] + [
        (round(r * np.cos(a)), round(r * np.sin(a)))
        for r in (26, 44, 64, 88)
        for a in np.radians([-90, 90, 0, 180, -45, -135, 45, 135])
    ]

    def __init__(self, draw: Any, width: int, height: int, reserved: Sequence[tuple[float, ...]]) -> None:
        self.draw, self.width, self.height = draw, width, height
        self.boxes = list(reserved)

    def place(
        self, anchor: tuple[float, float], text: str, size: int, beside: bool = False
    ) -> tuple[tuple[float, float], bool]:
        from modbot.viewing.overlay import text_size

        w, h = text_size(self.draw, text, size)
        pad = max(3, size // 4)
        bw, bh = w + 2 * pad + 2, h + 2 * pad + 2
        for dx, dy in self.OFFSETS[1:] if beside else self.OFFSETS:
            cx, cy = anchor[0] + dx, anchor[1] + dy
            box = (cx - bw / 2, cy - bh / 2, cx + bw / 2, cy + bh / 2)
            inside = box[0] >= 0 and box[1] >= 0 and box[2] <= self.width and box[3] <= self.height
            if inside and not any(_overlap(box, b) for b in self.boxes):
                self.boxes.append(box)
                return (cx, cy), (dx, dy) != (0, 0)
        cx, cy = anchor  # nowhere free: at its anchor, and the manifest says it overlaps
        self.boxes.append((cx - bw / 2, cy - bh / 2, cx + bw / 2, cy + bh / 2))
        return (cx, cy), False


def _overlap(a: tuple[float, ...], b: tuple[float, ...]) -> bool:
    return a[0] < b[2] and b[0] < a[2] and a[1] < b[3] and b[1] < a[3]


def visible_spot(mask: np.ndarray, target: np.ndarray) -> tuple[float, float] | None:
    """The pixel of mask nearest to target (x, y), or None when mask is empty."""
    ys, xs = np.nonzero(mask)
    if not len(xs):
        return None
    if np.isfinite(target).all():
        k = int(np.argmin((xs - target[0]) ** 2 + (ys - target[1]) ** 2))
    else:
        k = len(xs) // 2
    # a little into the part, not on its edge: the median of the mask pixels near that one
    near = (np.abs(xs - xs[k]) < 14) & (np.abs(ys - ys[k]) < 14)
    return float(np.median(xs[near])), float(np.median(ys[near]))
