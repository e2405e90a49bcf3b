"""A camera's intrinsics: fitted from a video of the floor board, kept as a small YAML file.

``modbot track --calibrate-camera VIDEO`` fits OpenCV's pinhole model with lens distortion
to the board seen from many angles (move the board, or the camera, through the view); the
file is read back through modbot.userfiles and checked value by value.

    format: modbot-camera
    version: 1
    width: 640            # the image size the intrinsics are for
    height: 480
    fx: 512.3             # focal lengths and principal point (pixels)
    fy: 512.0
    cx: 320.4
    cy: 239.8
    distortion: [k1, k2, p1, p2, k3]
    rms_px: 0.21          # the fit's reprojection error (for the reader; not used)
    views: 25             # how many frames it was fitted to
"""

from __future__ import annotations

from collections.abc import Iterable
from pathlib import Path

import numpy as np

from modbot.tracking.floor import MIN_CORNERS, Intrinsics, board_floor_points
from modbot.tracking.markers import FLOOR_BOARD, BoardSpec, TrackingError, charuco_board, require_cv2
from modbot.userfiles import parse_yaml, read_user_file
from modbot.validation import Value

FORMAT = "modbot-camera"
#: Frames a calibration uses at most (spread over the video) and needs at least.
MAX_VIEWS = 40
MIN_VIEWS = 5


def calibrate(frames: Iterable[np.ndarray], spec: BoardSpec = FLOOR_BOARD) -> tuple[Intrinsics, float, int]:
    """Intrinsics fitted to the board in `frames` (grayscale), its RMS error (px), views used."""
    cv2 = require_cv2()
    detector = cv2.aruco.CharucoDetector(charuco_board(spec))
    views: list[tuple[np.ndarray, np.ndarray]] = []
    size: tuple[int, int] | None = None
    for gray in frames:
        size = (int(gray.shape[1]), int(gray.shape[0]))
        corners, ids, _, _ = detector.detectBoard(gray)
        if ids is not None and len(ids) >= MIN_CORNERS + 4:
            views.append((np.asarray(corners, np.float32).reshape(-1, 1, 2), np.asarray(ids).ravel()))
    if size is None:
        raise TrackingError("the calibration video gave no frames")
    if len(views) < MIN_VIEWS:
        raise TrackingError(
            f"the floor board was seen well in {len(views)} frames, at least {MIN_VIEWS} are needed: "
            "film it from several angles, filling much of the view"
        )
    picked = [views[k] for k in np.linspace(0, len(views) - 1, min(MAX_VIEWS, len(views))).round().astype(int)]
    objects = []
    for _, ids in picked:
        floor = board_floor_points(spec, ids)
        objects.append(np.column_stack([floor, np.zeros(len(floor))]).astype(np.float32))
    rms, matrix, dist, _, _ = cv2.calibrateCamera(objects, [c for c, _ in picked], size, None, None)
    return Intrinsics(size, matrix, np.asarray(dist, dtype=np.float64).ravel()[:5], True), float(rms), len(picked)


def dump(intrinsics: Intrinsics, rms: float, views: int) -> str:
    k, d = intrinsics.matrix, intrinsics.distortion
    lines = [
        f"format: {FORMAT}",
        "version: 1",
        f"width: {intrinsics.size[0]}",
        f"height: {intrinsics.size[1]}",
        f"fx: {k[0, 0]:.4f}",
        f"fy: {k[1, 1]:.4f}",
        f"cx: {k[0, 2]:.4f}",
        f"cy: {k[1, 2]:.4f}",
        f"distortion: [{', '.join(f'{v:.8g}' for v in d)}]",
        f"rms_px: {rms:.4f}",
        f"views: {views}",
    ]
    return "\n".join(lines) + "\n"


def load(path: str | Path) -> Intrinsics:
    """The intrinsics of a camera file, every value checked (TrackingError naming file and key)."""
    source = str(path)
    data = parse_yaml(read_user_file(path, "camera file", TrackingError), source, TrackingError)
    keys = ("format", "version", "width", "height", "fx", "fy", "cx", "cy", "distortion", "rms_px", "views")
    top = Value(data, source=source, error=TrackingError).mapping(allowed=keys, required=keys[:9])
    if top["format"].string() != FORMAT:
        raise TrackingError(f"{source}: format: not a modbot camera file (expected {FORMAT})")
    top["version"].integer(lo=1, hi=1)
    w, h = top["width"].integer(lo=16, hi=8192), top["height"].integer(lo=16, hi=8192)
    fx, fy = (top[k].number(lo=1.0, hi=1e5) for k in ("fx", "fy"))
    cx, cy = top["cx"].number(lo=0.0, hi=float(w)), top["cy"].number(lo=0.0, hi=float(h))
    dist = [v.number(lo=-1e3, hi=1e3) for v in top["distortion"].items(min_len=4, max_len=5)]
    matrix = np.array([[fx, 0.0, cx], [0.0, fy, cy], [0.0, 0.0, 1.0]])
    return Intrinsics((w, h), matrix, np.array(dist + [0.0] * (5 - len(dist))), True)
