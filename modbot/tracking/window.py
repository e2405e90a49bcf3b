"""What a track says over the fitness window: the distance, the path and why there is none.

The fitness window is the paper's: from :data:`WINDOW_START_S` to :data:`WINDOW_END_S`
after the gait started, or to the end of a shorter play. A distance is given only over the
whole window:

* the track must reach the window's end (a video cut short, a camera that stopped: none);
* at most :data:`MAX_MISS_SHARE` of the window's frames may miss the marker;
* each end's position comes from sightings within :data:`END_GAP_S` of it: interpolated
  between them, or extrapolated along the line fitted to the sightings of the last
  :data:`END_FIT_S` when they lie on one side only (how far is said). A missing stretch at
  either end is never filled by holding the last position seen.

The path is summed over the positions averaged in :data:`SMOOTH_S` bins (every bin's
centre, one :data:`SMOOTH_S` apart), not frame to frame: the camera's jitter of a
millimetre a frame would add a few per cent at 15 fps and twice that at 30 fps. What jitter
still adds is stated beside it (`path_noise_m`, from the frame-to-frame scatter).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

#: The fitness window: seconds after the gait starts (SPEC: 2 s warm-up, then 20 s).
WINDOW_START_S = 2.0
WINDOW_END_S = 22.0
#: Largest share of frames in the window that may miss the marker for a distance to be given.
MAX_MISS_SHARE = 0.25
#: A window's end may lie this far (s) from the nearest sighting: farther, no distance.
END_GAP_S = 0.3
#: The sightings this close (s) to an end fix the line it is extrapolated along.
END_FIT_S = 0.5
#: Times this close are one time: a frame exactly END_FIT_S (or END_GAP_S) away counts whether
#: its time is the tracker's float or the nanoseconds a recording keeps (play_file reads those).
SAME_TIME_S = 1e-9
#: The path's bins (s).
SMOOTH_S = 0.25
#: An extrapolation shorter than this (s) is not worth a word (a frame's spacing at 15 fps).
SAY_EXTRAPOLATED_S = 0.07


@dataclass(frozen=True)
class Window:
    """What a track says over the fitness window `start`..`end` (track time)."""

    start: float
    end: float
    frames: int
    missed: int
    distance_m: float | None  # None: see `refused`
    path_m: float | None
    cut_short: bool  # the track ended before the window did (no distance)
    refused: str | None = None  # why there is no distance
    extrapolated_s: tuple[float, float] = (0.0, 0.0)  # how far each end lay from its sightings
    path_noise_m: float | None = None  # what the camera's jitter alone adds to the path
    rejected: int = 0  # frames whose marker was rejected as an outlier (counted in `missed`)
    missed_why: str = ""  # where the other misses were: "3 at the view's edge (out of view), ..."

    @property
    def miss_share(self) -> float:
        return self.missed / self.frames if self.frames else 1.0

    def misses(self) -> str:
        if not self.frames:  # a window shorter than the track's first frames: nothing to miss
            return "no frame in the window"
        text = f"{self.missed} of {self.frames} frames missed the marker ({100 * self.miss_share:.0f} %"
        if self.rejected:
            text += f"; {self.rejected} rejected as outliers"
        if self.missed_why:
            text += f"; {self.missed_why}"
        return text + ")"

    def summary(self) -> str:
        span = f"{self.start:.2f}..{self.end:.2f} s"
        if self.distance_m is None or self.path_m is None:
            return f"no distance over {span}: {self.refused or 'no track'}; {self.misses()}"
        noise = f" (jitter adds up to {self.path_noise_m:.4f} m)" if self.path_noise_m else ""
        text = f"distance {self.distance_m:.4f} m over {span}, path {self.path_m:.4f} m{noise}; {self.misses()}"
        ends = [
            f"its {which} extrapolated over {gap:.2f} s"
            for which, gap in zip(("start", "end"), self.extrapolated_s)
            if gap >= SAY_EXTRAPOLATED_S
        ]
        return text + (f"; {' and '.join(ends)} (at most {END_GAP_S:g} s)" if ends else "")


def end_position(t: np.ndarray, xy: np.ndarray, when: float) -> tuple[np.ndarray, float] | None:
    """The position at `when` from the sightings (t sorted, xy n × 2) within END_GAP_S of it,
    and how far it was extrapolated (0 when interpolated); None when there are none."""
    before = np.flatnonzero((t <= when + SAME_TIME_S) & (t >= when - END_GAP_S - SAME_TIME_S))
    after = np.flatnonzero((t >= when - SAME_TIME_S) & (t <= when + END_GAP_S + SAME_TIME_S))
    if before.size and after.size:
        i, j = before[-1], after[0]
        if t[j] - t[i] < SAME_TIME_S:
            return xy[i].copy(), 0.0
        w = (when - t[i]) / (t[j] - t[i])
        return xy[i] + w * (xy[j] - xy[i]), 0.0
    side = before if before.size else after
    if not side.size:
        return None
    near = t[side[-1] if before.size else side[0]]
    fit = np.flatnonzero(np.abs(t - near) <= END_FIT_S + SAME_TIME_S)
    fit = fit[(t[fit] <= when) if before.size else (t[fit] >= when)]
    if fit.size < 2 or np.ptp(t[fit]) < 1e-6:
        return xy[fit[0]].copy(), abs(when - near)
    slope = [np.polyfit(t[fit] - when, xy[fit, k], 1) for k in (0, 1)]
    return np.array([slope[0][1], slope[1][1]]), abs(when - near)


def _gap_words(t: np.ndarray, when: float, which: str) -> str:
    near = t[np.argmin(np.abs(t - when))] if t.size else None
    if near is None:
        return "the marker was never seen"
    if which == "start":
        return f"the marker was not seen within {END_GAP_S:g} s of the window's start (first seen at {near:.2f} s)"
    return f"the marker was not seen in the window's last {when - near:.2f} s (last seen at {near:.2f} s)"


def smoothed_path(
    t: np.ndarray, xy: np.ndarray, lo: float, hi: float, ends: tuple[np.ndarray, np.ndarray] | None = None
) -> tuple[float, float]:
    """(path, its jitter floor) of the sightings between lo and hi: the mean position in each
    SMOOTH_S bin, summed from bin to bin (from the window's start position to its end's, when
    `ends` gives them); the floor is what independent jitter of the estimated frame-to-frame
    scatter alone would add over as many bins."""
    inside = (t >= lo - 1e-9) & (t <= hi + 1e-9)
    tt, pts = t[inside], xy[inside]
    if tt.size < 2:
        return (0.0 if ends is None else float(np.linalg.norm(ends[1] - ends[0]))), 0.0
    bins = np.minimum(((tt - lo) / SMOOTH_S).astype(int), max(0, int(math.ceil((hi - lo) / SMOOTH_S)) - 1))
    used = np.unique(bins)
    means = np.array([pts[bins == b].mean(axis=0) for b in used])
    if ends is not None:
        means = np.vstack([ends[0], means, ends[1]])
    counts = np.array([int(np.sum(bins == b)) for b in used])
    path = float(np.sum(np.linalg.norm(np.diff(means, axis=0), axis=1)))
    if pts.shape[0] < 4:
        return path, 0.0
    second = np.diff(pts, n=2, axis=0)  # per axis: 6 sigma^2 of jitter (plus a little motion)
    sigma = float(np.median(np.abs(second - np.median(second, axis=0)))) * 1.4826 / math.sqrt(6.0)
    per_bin = sigma / math.sqrt(float(np.median(counts)))
    floor = (len(used) - 1) * per_bin * math.sqrt(math.pi)  # mean length of a 2-D step of that noise
    return path, float(floor)


def window_over(
    t: np.ndarray, xy: np.ndarray, seen: np.ndarray, lo: float, hi: float, rejected: np.ndarray | None = None
) -> Window:
    """The window lo..hi of a track: frame times `t`, positions `xy` (n × 2, trusted where
    `seen`), `rejected` the frames whose marker was rejected as an outlier (see the module)."""
    inside = (t >= lo - 1e-9) & (t <= hi + 1e-9)
    frames, missed = int(inside.sum()), int((inside & ~seen).sum())
    outliers = 0 if rejected is None else int((inside & rejected).sum())
    base = Window(lo, hi, frames, missed, None, None, False, rejected=outliers)
    last = float(t[-1]) if t.size else -math.inf
    if hi > last + END_GAP_S:
        return _refuse(base, f"the track ends at {last:.2f} s, before the window's end at {hi:.2f} s", cut=True)
    if frames == 0 or missed > MAX_MISS_SHARE * frames:
        return _refuse(base, f"more than {100 * MAX_MISS_SHARE:.0f} % of the window's frames missed the marker")
    ts, ps = t[seen], xy[seen]
    a, b = end_position(ts, ps, lo), end_position(ts, ps, hi)
    if a is None:
        return _refuse(base, _gap_words(ts, lo, "start"))
    if b is None:
        return _refuse(base, _gap_words(ts, hi, "end"), cut=hi > last + 1e-9)
    path, noise = smoothed_path(ts, ps, lo, hi, (a[0], b[0]))
    return Window(
        lo, hi, frames, missed, float(np.linalg.norm(b[0] - a[0])), path, False, None, (a[1], b[1]), noise,
        base.rejected,
    )  # fmt: skip


def _refuse(base: Window, why: str, cut: bool = False) -> Window:
    return Window(base.start, base.end, base.frames, base.missed, None, None, cut, why, rejected=base.rejected)
