"""Tracking the robot marker frame by frame, and what a track says: distance, path, misses.

A :class:`Tracker` is fed frames with their times. It looks for the floor board in the
first frames (the camera must not move afterwards) and for the robot marker in every frame,
keeping the marker's image corners; :meth:`Tracker.finish` maps them to the floor (floor.py:
the homography, then the marker's height corrected by the homothety about the camera's
nadir) and returns a :class:`Track`. Frames where the marker was not found are filled by
linear interpolation (held at the ends) and counted; a distance over a window where more
than :data:`MAX_MISS_SHARE` of the frames missed the marker is refused.

The fitness window is the paper's: from :data:`WINDOW_START_S` to :data:`WINDOW_END_S`
after the gait starts (``start``, in the track's time); a track that ends earlier is
measured up to its end, and says so.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from modbot.tracking.floor import BoardFinder, FloorMap, Intrinsics, marker_detector, quad_area
from modbot.tracking.markers import DEFAULT_MARKER_MM, FLOOR_BOARD, ROBOT_MARKER_ID, BoardSpec, TrackingError

#: The fitness window: seconds after the gait starts (SPEC: 2 s warm-up, then 20 s).
WINDOW_START_S = 2.0
WINDOW_END_S = 22.0
#: Largest share of frames in the window that may miss the marker for a distance to be given.
MAX_MISS_SHARE = 0.25
#: The marker's measured size ratio is believed between these (a marker below the floor, or
#: more than half-way up to the camera, means a wrong --marker-mm or a wrong board print).
RATIO_RANGE = (0.97, 2.0)
#: The window the marker is looked for in, around its last position: this many of its sides
#: wide (at least ROI_MIN_PX); the whole frame when that fails.
ROI_SIDES = 4.0
ROI_MIN_PX = 96


@dataclass(frozen=True)
class Observation:
    """The robot marker in one frame: its four image corners (top-left, top-right,
    bottom-right, bottom-left of the printed marker), or None."""

    t: float
    corners: np.ndarray | None


@dataclass(frozen=True)
class Window:
    """What a track says over the fitness window."""

    start: float
    end: float
    frames: int
    missed: int
    distance_m: float | None  # None: too many misses
    path_m: float | None
    cut_short: bool  # the track ended before the window did

    @property
    def miss_share(self) -> float:
        return self.missed / self.frames if self.frames else 1.0

    def summary(self) -> str:
        span = f"{self.start:.2f}..{self.end:.2f} s"
        if self.cut_short:
            span += " (the track ends before the window)"
        misses = f"{self.missed} of {self.frames} frames missed the marker ({100 * self.miss_share:.0f} %)"
        if self.distance_m is None:
            return f"no distance over {span}: {misses}, more than {100 * MAX_MISS_SHARE:.0f} % allowed"
        return f"distance {self.distance_m:.4f} m over {span}, path {self.path_m:.4f} m; {misses}"


@dataclass
class Track:
    """The marker's floor positions per frame (misses interpolated, flagged in `detected`)."""

    t: np.ndarray
    x: np.ndarray
    y: np.ndarray
    heading: np.ndarray
    detected: np.ndarray
    floor: FloorMap
    ratio: float  # the marker's measured size over its printed size (the height correction)

    @property
    def marker_height_m(self) -> float:
        """The marker's height above the floor implied by the ratio (as good as the camera height)."""
        return self.floor.height_m * (1.0 - 1.0 / self.ratio)

    def csv(self) -> str:
        rows = ["t,x,y,heading,detected"]
        rows += [
            f"{t:.4f},{x:.5f},{y:.5f},{h:.5f},{int(d)}"
            for t, x, y, h, d in zip(self.t, self.x, self.y, self.heading, self.detected)
        ]
        return "\n".join(rows) + "\n"

    def position(self, when: float) -> np.ndarray:
        return np.array([np.interp(when, self.t, self.x), np.interp(when, self.t, self.y)])

    def window(self, start: float = 0.0, begin_s: float = WINDOW_START_S, end_s: float = WINDOW_END_S) -> Window:
        """The fitness window `begin_s`..`end_s` after the gait started at `start` (track time)."""
        lo, hi = start + begin_s, start + end_s
        cut = bool(hi > float(self.t[-1]) + 1e-9)
        hi = min(hi, float(self.t[-1]))
        if hi <= lo:
            raise TrackingError(
                f"the track ends at {self.t[-1]:.2f} s, before its fitness window opens at {lo:.2f} s "
                f"(the gait started at {start:g} s)"
            )
        inside = (self.t >= lo - 1e-9) & (self.t <= hi + 1e-9)
        frames, missed = int(inside.sum()), int((inside & ~self.detected).sum())
        if frames == 0 or missed > MAX_MISS_SHARE * frames:
            return Window(lo, hi, frames, missed, None, None, cut)
        a, b = self.position(lo), self.position(hi)
        xs = np.concatenate([[a[0]], self.x[inside], [b[0]]])
        ys = np.concatenate([[a[1]], self.y[inside], [b[1]]])
        path = float(np.sum(np.hypot(np.diff(xs), np.diff(ys))))
        return Window(lo, hi, frames, missed, float(np.linalg.norm(b - a)), path, cut)


def _fill(t: np.ndarray, values: np.ndarray, ok: np.ndarray) -> np.ndarray:
    filled: np.ndarray = np.interp(t, t[ok], values[ok])
    return filled


@dataclass
class Tracker:
    """Frame by frame: the board in the first frames, the marker in all (see the module)."""

    marker_mm: float = DEFAULT_MARKER_MM
    intrinsics: Intrinsics | None = None
    spec: BoardSpec = FLOOR_BOARD
    board_views: int = 10
    observations: list[Observation] = field(default_factory=list)
    size: tuple[int, int] | None = None
    _floor: FloorMap | None = None

    def __post_init__(self) -> None:
        self._board = BoardFinder(self.spec, self.board_views)
        self._markers = marker_detector()

    @property
    def floor(self) -> FloorMap | None:
        """The floor map once the board was seen in enough frames (or None yet)."""
        if self._floor is None and self._board.done and self.size is not None:
            self._floor = self._board.floor_map(self.size, self.intrinsics)
        return self._floor

    def feed(self, gray: np.ndarray, t: float) -> Observation:
        """One grayscale frame taken at time `t` (s, increasing)."""
        size = (int(gray.shape[1]), int(gray.shape[0]))
        if self.size is None:
            self.size = size
            if self.intrinsics is not None and self.intrinsics.size != size:
                w, h = self.intrinsics.size
                raise TrackingError(f"the camera file is for {w}x{h} images, this source gives {size[0]}x{size[1]}")
        elif size != self.size:
            raise TrackingError(f"the source changed its frame size mid-way ({self.size} to {size})")
        quad = None
        if self._board.done:
            quad = self._near_last(gray)
        if quad is None:
            corners, ids, _ = self._markers.detectMarkers(gray)
            if not self._board.done:
                self._board.add(gray, (corners, ids))
            quad = _robot_quad(corners, ids)
        obs = Observation(t, quad)
        self.observations.append(obs)
        return obs

    def _near_last(self, gray: np.ndarray) -> np.ndarray | None:
        """The marker looked for in a window around where the last frame had it (a few times
        faster than the whole frame); None when the last frame missed it or this window does."""
        last = self.observations[-1].corners if self.observations else None
        if last is None:
            return None
        side = math.sqrt(quad_area(last))
        half = int(max(ROI_MIN_PX, ROI_SIDES * side) / 2)
        cx, cy = (int(round(v)) for v in last.mean(axis=0))
        x0, y0 = max(0, cx - half), max(0, cy - half)
        x1, y1 = min(gray.shape[1], cx + half), min(gray.shape[0], cy + half)
        corners, ids, _ = self._markers.detectMarkers(gray[y0:y1, x0:x1])
        quad = _robot_quad(corners, ids)
        return None if quad is None else quad + np.array([x0, y0], dtype=np.float64)

    def live_position(self, obs: Observation) -> tuple[float, float, float] | None:
        """The floor position and heading of one observation with the ratio seen in it alone
        (for a live view; :meth:`finish` uses the median ratio)."""
        floor = self.floor
        if floor is None or obs.corners is None:
            return None
        quad = floor.floor_points(floor.unbiased(obs.corners))
        ratio = min(max(math.sqrt(quad_area(quad)) / (self.marker_mm / 1000.0), 1.0), RATIO_RANGE[1])
        x, y = floor.lifted(quad.mean(axis=0), ratio)
        return float(x), float(y), _heading(quad)

    def finish(self) -> Track:
        """The track of every frame fed so far."""
        if not self.observations or self.size is None:
            raise TrackingError("the source gave no frames")
        if self._floor is None:
            self._floor = self._board.floor_map(self.size, self.intrinsics)
        floor = self._floor
        t = np.array([o.t for o in self.observations])
        ok = np.array([o.corners is not None for o in self.observations])
        if not ok.any():
            raise TrackingError(f"the robot marker (id {ROBOT_MARKER_ID}) was not found in any of {len(t)} frames")
        quads = [floor.floor_points(floor.unbiased(o.corners)) for o in self.observations if o.corners is not None]
        ratios = [math.sqrt(quad_area(q)) / (self.marker_mm / 1000.0) for q in quads]
        ratio = float(np.median(ratios))
        if not RATIO_RANGE[0] <= ratio <= RATIO_RANGE[1]:
            raise TrackingError(
                f"the robot marker looks {ratio:.2f} times its size on the floor: is --marker-mm "
                f"{self.marker_mm:g} its printed size, and was the board printed at actual size?"
            )
        ratio = max(ratio, 1.0)
        centres = np.array([floor.lifted(q.mean(axis=0), ratio) for q in quads])
        headings = np.unwrap(np.array([_heading(q) for q in quads]))
        x, y, heading = (np.full(len(t), np.nan) for _ in range(3))
        x[ok], y[ok], heading[ok] = centres[:, 0], centres[:, 1], headings
        x, y = _fill(t, x, ok), _fill(t, y, ok)
        heading = np.mod(_fill(t, heading, ok) + math.pi, 2 * math.pi) - math.pi
        return Track(t, x, y, heading, ok, floor, ratio)


def _robot_quad(corners: object, ids: object) -> np.ndarray | None:
    """The robot marker's corners (4 × 2) among a frame's detections, or None."""
    if ids is None:
        return None
    for c, i in zip(corners, np.asarray(ids).ravel().tolist()):  # type: ignore[call-overload]
        if i == ROBOT_MARKER_ID:
            quad: np.ndarray = np.asarray(c, dtype=np.float64).reshape(4, 2)
            return quad
    return None


def _heading(quad: np.ndarray) -> float:
    """Counter-clockwise angle from +x of the marker's top edge direction (its front)."""
    forward = (quad[0] + quad[1]) / 2 - (quad[3] + quad[2]) / 2
    return math.atan2(float(forward[1]), float(forward[0]))
