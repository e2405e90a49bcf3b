"""Checking a camera before anything moves: its frames decode, the floor board and the robot
marker are in them, the marker's height fits its mount, the board's squares are big enough.

A source that merely connects proves nothing: a stream of foreign or truncated parts, giant
frames, or a view without the marker would only show after the robot was ramped and played.
:func:`check_source` reads the first frames (at most :data:`CHECK_FRAMES`, or
:data:`CHECK_S` of the source's time) through the same tracker a play uses and raises a
one-line TrackingError (exit 2) for any of these; the caller opens the camera for the play
afterwards.
"""

from __future__ import annotations

import time
from collections.abc import Callable, Iterable
from dataclasses import dataclass

import numpy as np

from modbot.errors import one_line
from modbot.tracking.floor import Intrinsics
from modbot.tracking.markers import TrackingError
from modbot.tracking.mount import MarkerMount
from modbot.tracking.sources import VideoSource
from modbot.tracking.track import Tracker

#: The most frames and seconds (of the source's time) a check reads.
CHECK_FRAMES = 60
CHECK_S = 6.0
#: Sightings of the marker a check waits for once the board is seen (its height is their median).
CHECK_SIGHTINGS = 3


@dataclass(frozen=True)
class SourceCheck:
    """What the check saw: frame size, frames read, the board's square size in the image,
    the marker's height above the floor and the warnings (small squares, an odd height)."""

    source: str
    size: tuple[int, int]
    frames: int
    square_px: float
    marker_height_m: float
    warnings: tuple[str, ...]

    def line(self) -> str:
        w, h = self.size
        return (
            f"camera {self.source}: {w}x{h}, the floor board seen (its squares {self.square_px:.0f} px wide), "
            f"the robot marker seen {1000 * self.marker_height_m:.0f} mm above the floor"
        )


def check_source(
    source: str,
    *,
    marker_mm: float,
    intrinsics: Intrinsics | None = None,
    mount: MarkerMount | None = None,
    clock: Callable[[], float] = time.monotonic,
) -> SourceCheck:
    """Read the first frames of `source` and check them (see the module); never moves anything."""
    with VideoSource(source, clock=clock) as video:
        return check_frames(
            video.name.shown(), video.frames_for(), marker_mm=marker_mm, intrinsics=intrinsics, mount=mount
        )


def check_frames(
    shown: str,
    frames: Iterable[tuple[np.ndarray, float]],
    *,
    marker_mm: float,
    intrinsics: Intrinsics | None = None,
    mount: MarkerMount | None = None,
) -> SourceCheck:
    """The check of :func:`check_source` on the first of `frames` (grayscale, their times in s)
    of the camera named `shown`: a camera whose frames its caller makes (the bench twin's on a
    virtual clock). A TrackingError from the frames is said as the camera's."""
    tracker = Tracker(marker_mm=marker_mm, intrinsics=intrinsics, mount=mount, board_views=1)
    count, last_t, sightings = 0, 0.0, 0
    items = iter(frames)
    try:
        while count < CHECK_FRAMES and last_t <= CHECK_S:
            item = next(items, None)
            if item is None:
                break
            gray, last_t = item
            count += 1
            seen = tracker.feed(gray, last_t).corners is not None
            if tracker.floor is not None:
                sightings += int(seen)
                if sightings >= CHECK_SIGHTINGS:
                    break
    except TrackingError as exc:
        raise TrackingError(one_line(f"camera {shown}: {exc}")) from None
    span = f"the first {count} frames ({last_t:.1f} s)"
    if tracker.floor is None:
        raise TrackingError(
            f"camera {shown}: the floor board was not found in {span}: lay it flat in the view "
            "(print it with `modbot markers`)"
        )
    try:
        track = tracker.finish()
    except TrackingError as exc:
        raise TrackingError(one_line(f"camera {shown}, in {span}: {exc}")) from None
    assert tracker.size is not None
    return SourceCheck(
        shown, tracker.size, count, track.floor.square_px(), track.marker_height_m, tuple(track.warnings)
    )
