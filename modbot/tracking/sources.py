"""Video sources: a file, a camera index or a URL, opened by OpenCV, each frame with its time.

A file gives each frame's own timestamp (its position in the stream); a camera or a stream
gives none that can be trusted, so a frame's time is when it arrived (an injected clock),
counted from the first frame. What kind of time a source gives is stated (`timing`).
"""

from __future__ import annotations

import contextlib
import os
import time
from collections.abc import Callable, Iterator
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from modbot.tracking.markers import TrackingError, require_cv2

#: How long opening or reading a stream may take before it counts as unopenable (ms).
STREAM_TIMEOUT_MS = 5000
#: Longest side of a frame accepted (pixels): a bigger one is not a bench camera.
MAX_SIDE = 8192


@dataclass(frozen=True)
class SourceName:
    """What the user named: a file, a camera index or a URL."""

    kind: str  # "file" | "camera" | "url"
    text: str

    @staticmethod
    def parse(text: str) -> SourceName:
        if not text or len(text) > 2000 or "\x00" in text:
            raise TrackingError("the video source must be a file, a camera index or a URL")
        if text.isdigit() and len(text) <= 3:
            return SourceName("camera", text)
        if "://" in text:
            return SourceName("url", text)
        return SourceName("file", text)

    def shown(self) -> str:
        return self.text if len(self.text) <= 80 else self.text[:77] + "..."


def _quiet_opencv() -> Any:
    os.environ.setdefault("OPENCV_LOG_LEVEL", "OFF")
    os.environ.setdefault("OPENCV_FFMPEG_LOGLEVEL", "-8")
    cv2 = require_cv2()
    with contextlib.suppress(AttributeError):  # an OpenCV without the logging utilities
        cv2.utils.logging.setLogLevel(cv2.utils.logging.LOG_LEVEL_SILENT)
    return cv2


class VideoSource:
    """An opened source that yields (grayscale frame, time in s) until it ends or `seconds` passed."""

    def __init__(self, name: str, clock: Callable[[], float] = time.monotonic) -> None:
        cv2 = _quiet_opencv()
        self.name = SourceName.parse(name)
        self._clock = clock
        if self.name.kind == "file":
            path = Path(self.name.text)
            if not path.exists():
                raise TrackingError(f"no such video file: {self.name.shown()}")
            if not path.is_file():
                raise TrackingError(f"{self.name.shown()} is not a video file")
            self._cap = cv2.VideoCapture(str(path))
        elif self.name.kind == "camera":
            self._cap = cv2.VideoCapture(int(self.name.text))
        else:
            params = [
                cv2.CAP_PROP_OPEN_TIMEOUT_MSEC,
                STREAM_TIMEOUT_MS,
                cv2.CAP_PROP_READ_TIMEOUT_MSEC,
                STREAM_TIMEOUT_MS,
            ]
            self._cap = cv2.VideoCapture(self.name.text, cv2.CAP_FFMPEG, params)
        if not self._cap.isOpened():
            raise TrackingError(self._cannot_open())
        self.fps = float(self._cap.get(cv2.CAP_PROP_FPS) or 0.0)
        self.timing = "the file's frame times" if self.name.kind == "file" else "arrival times"
        self.first_arrival: float | None = None
        self._last_t = -1.0
        self.frames = 0

    def _cannot_open(self) -> str:
        kinds = {
            "file": f"cannot read {self.name.shown()} as a video (not a format OpenCV decodes)",
            "camera": f"cannot open camera {self.name.text} (is it connected and free?)",
            "url": f"cannot open the stream {self.name.shown()} (is the address right and the camera serving?)",
        }
        return kinds[self.name.kind]

    def read(self) -> tuple[np.ndarray, float] | None:
        """The next frame (grayscale) and its time, or None at the end of the source."""
        cv2 = require_cv2()
        ok, frame = self._cap.read()
        arrival = self._clock()
        if not ok or frame is None:
            if self.frames == 0:
                raise TrackingError(self._cannot_open())
            return None
        if frame.ndim not in (2, 3) or max(frame.shape[:2]) > MAX_SIDE:
            raise TrackingError(f"{self.name.shown()} gives frames of shape {frame.shape}, not a camera's")
        gray = frame if frame.ndim == 2 else cv2.cvtColor(frame, cv2.COLOR_BGR2GRAY)
        if self.name.kind == "file":
            t = self.frames / self.fps if self.fps > 0 else float(self._cap.get(cv2.CAP_PROP_POS_MSEC)) / 1000.0
            if t <= self._last_t:
                t = self._last_t + (1.0 / self.fps if self.fps > 0 else 1e-3)
        else:
            if self.first_arrival is None:
                self.first_arrival = arrival
            t = arrival - self.first_arrival
        self._last_t = t
        self.frames += 1
        return gray, t

    def frames_for(self, seconds: float | None = None) -> Iterator[tuple[np.ndarray, float]]:
        while True:
            item = self.read()
            if item is None or (seconds is not None and item[1] > seconds):
                return
            yield item

    def close(self) -> None:
        self._cap.release()

    def __enter__(self) -> VideoSource:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()
