"""Tracking beside something else (a play): a thread reads a source and feeds a Tracker.

Frames are stamped on the caller's clock: a camera's or a stream's on arrival, a video
file's by its own frame times from the moment it was opened, and it is read at that pace
(a file stands in for a camera that started when tracking did, and its frames up to the
moment tracking stops are all read). Nothing the camera does
reaches the caller as an exception: a source that stops, hangs or breaks mid-way ends the
thread and leaves a one-line `failure`; :meth:`LiveTracker.stop` always returns.

What the thread does with each frame is a :class:`FedTracker`'s, which a caller that makes
its frames itself, as the play runs, feeds directly (the bench twin's camera on a virtual
clock: benchmarks/adapt.py): the same tracker, kept frames and result, without a thread.
"""

from __future__ import annotations

import threading
import time
from collections.abc import Callable
from dataclasses import dataclass, field

import numpy as np

from modbot.errors import one_line
from modbot.tracking.floor import Intrinsics
from modbot.tracking.markers import DEFAULT_MARKER_MM, TrackingError
from modbot.tracking.mount import MarkerMount
from modbot.tracking.sources import VideoSource
from modbot.tracking.track import Observation, Track, Tracker

#: Keep one frame (downsampled) for the recording every this many seconds.
KEEP_EVERY_S = 0.5
#: Side of the kept frames (pixels, the longer side).
KEEP_SIDE = 320
#: How long stop() waits for a reader stuck in a dead source (s).
JOIN_TIMEOUT_S = 6.0


@dataclass
class LiveResult:
    """What the camera gave: the track on the caller's clock (None when it failed), kept
    frames (time, downsampled BGR image with the detection drawn), how times were taken,
    the frames read, and the failure in one line (None when the source behaved)."""

    track: Track | None
    frames: list[tuple[float, np.ndarray]] = field(default_factory=list)
    timing: str = ""
    read: int = 0
    failure: str | None = None


class FedTracker:
    """A Tracker fed by its caller, frame by frame with each frame's time on the caller's clock,
    keeping a frame for the recording every KEEP_EVERY_S; :meth:`stop` gives the
    :class:`LiveResult`. Like the thread's source, it never raises: a frame the tracker
    refuses (a changed size) ends the tracking there and is the result's `failure`."""

    def __init__(
        self,
        name: str,
        *,
        marker_mm: float = DEFAULT_MARKER_MM,
        intrinsics: Intrinsics | None = None,
        mount: MarkerMount | None = None,
        timing: str = "the caller's frame times",
    ) -> None:
        self.name, self.timing = name, timing
        self._tracker = Tracker(marker_mm=marker_mm, intrinsics=intrinsics, mount=mount)
        self._frames: list[tuple[float, np.ndarray]] = []
        self._last_kept = -np.inf
        self.failure: str | None = None

    def start(self) -> None:
        """Nothing to open: the frames come from the caller."""

    def feed(self, gray: np.ndarray, t: float) -> Observation | None:
        """One grayscale frame taken at `t` (s, increasing); None once tracking has failed."""
        if self.failure is not None:
            return None
        try:
            obs = self._tracker.feed(gray, t)
            if t - self._last_kept >= KEEP_EVERY_S:
                self._last_kept = t
                self._frames.append((t, _drawn(gray, obs)))
        except TrackingError as exc:
            self.failure = one_line(str(exc))
            return None
        except Exception as exc:  # noqa: BLE001 - a camera must never break the play beside it
            self.failure = one_line(f"the camera {self.name} failed: {type(exc).__name__}: {exc}")
            return None
        return obs

    def stop(self, failure: str | None = None) -> LiveResult:
        """What was tracked; `failure` (the source's) is said before the tracker's own. Never raises."""
        failure = failure or self.failure
        read = len(self._tracker.observations)
        try:
            track: Track | None = self._tracker.finish()
        except TrackingError as exc:
            track = None
            failure = failure or one_line(str(exc))
        except Exception as exc:  # noqa: BLE001 - as in feed
            track = None
            failure = failure or one_line(f"tracking failed: {type(exc).__name__}: {exc}")
        return LiveResult(track, list(self._frames), self.timing, read, failure)


class LiveTracker:
    """Open the source now (a bad one is a TrackingError before anything starts), then track
    in a thread from :meth:`start` to :meth:`stop`."""

    def __init__(
        self,
        source: str,
        *,
        marker_mm: float = DEFAULT_MARKER_MM,
        intrinsics: Intrinsics | None = None,
        mount: MarkerMount | None = None,
        clock: Callable[[], float] = time.monotonic,
        sleep: Callable[[float], None] = time.sleep,
    ) -> None:
        self._clock, self._sleep = clock, sleep
        self._source = VideoSource(source, clock=clock)
        self.name = self._source.name.shown()
        self._fed = FedTracker(
            self.name, marker_mm=marker_mm, intrinsics=intrinsics, mount=mount, timing=self._source.timing
        )
        self._stop = threading.Event()
        self._lock = threading.Lock()
        self._thread = threading.Thread(target=self._run, name="modbot-camera", daemon=True)
        self._failure: str | None = None
        self._opened = clock()
        self._until = float("inf")

    def start(self) -> None:
        self._opened = self._clock()
        self._thread.start()

    def _run(self) -> None:
        is_file = self._source.name.kind == "file"
        try:
            while True:
                if self._stop.is_set() and not is_file:
                    return
                item = self._source.read()
                if item is None:
                    if not is_file:
                        self._failure = f"the camera {self.name} stopped sending frames"
                    elif self._source.ended_early:
                        self._failure = self._source.ended_early
                    return
                gray, t = item
                if is_file:  # its own frame times, from when tracking started, at their pace
                    t = self._opened + t
                    if not self._paced(t):
                        return
                else:  # its arrival time on the clock
                    t = (self._source.first_arrival or self._opened) + t
                with self._lock:
                    self._fed.feed(gray, t)
                if self._fed.failure is not None:
                    return
        except TrackingError as exc:
            self._failure = one_line(str(exc))
        except Exception as exc:  # noqa: BLE001 - a camera must never break the play beside it
            self._failure = one_line(f"the camera {self.name} failed: {type(exc).__name__}: {exc}")

    def _paced(self, t: float) -> bool:
        """Wait until the clock reaches a file frame's time `t`; False when that lies after
        stop() (the file's frames up to the stop are all read, whatever the machine's speed)."""
        while True:
            now = self._clock()
            if self._stop.is_set() and t > self._until:
                return False
            if now >= t:
                return True
            self._sleep(min(t - now, 0.05))

    def stop(self) -> LiveResult:
        """Stop reading and return what was tracked; never raises."""
        self._until = self._clock()
        self._stop.set()
        if self._thread.is_alive():  # a file is read to the stop's time; a stream may hang
            self._thread.join(None if self._source.name.kind == "file" else JOIN_TIMEOUT_S)
        stuck = self._thread.is_alive()
        if not stuck:
            self._source.close()
        failure = self._failure or (f"the camera {self.name} hung" if stuck else None)
        with self._lock:
            return self._fed.stop(failure)


def _drawn(gray: np.ndarray, obs: Observation) -> np.ndarray:
    """A small colour copy of the frame with the marker's outline (green) when found."""
    import cv2

    scale = KEEP_SIDE / max(gray.shape[:2])
    small = cv2.resize(gray, None, fx=scale, fy=scale, interpolation=cv2.INTER_AREA) if scale < 1 else gray
    image: np.ndarray = cv2.cvtColor(small, cv2.COLOR_GRAY2RGB)
    if obs.corners is not None:
        quad = np.round(obs.corners * min(scale, 1.0)).astype(np.int32).reshape(-1, 1, 2)
        cv2.polylines(image, [quad], True, (0, 200, 0), 2)
        front = np.round((obs.corners[0] + obs.corners[1]) / 2 * min(scale, 1.0)).astype(int)
        cv2.circle(image, (int(front[0]), int(front[1])), 3, (230, 60, 0), -1)
    return image
