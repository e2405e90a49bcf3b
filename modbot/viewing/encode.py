"""Writing frames to MP4 (H.264 through PyAV, whose wheels bundle FFmpeg) and GIF (Pillow).

PyAV is the optional `video` extra (`pip install "modbot[video]"`, which `dev` includes);
`require_encoder` says so in one line before any simulation or rendering starts. GIFs need
only Pillow, which modbot always has.
"""

from __future__ import annotations

import importlib.util
from pathlib import Path
from typing import Any, BinaryIO, Protocol

import numpy as np

from modbot.errors import ModbotError

MP4 = "mp4"
GIF = "gif"
FORMATS = (MP4, GIF)
#: A GIF plays at most this many frames a second (browsers clamp faster GIFs anyway).
GIF_MAX_FPS = 15
INSTALL_HINT = 'pip install "modbot[video]" (or pip install av)'


class VideoError(ModbotError):
    """A video cannot be written: unknown format, missing encoder, unwritable file."""


def video_format(path: Path) -> str:
    """mp4 or gif from the file name; VideoError for anything else."""
    suffix = path.suffix.lower().lstrip(".")
    if suffix not in FORMATS:
        raise VideoError(f"{path}: write .mp4 or .gif (got {path.suffix or 'no suffix'})")
    return suffix


def has_mp4_encoder() -> bool:
    return importlib.util.find_spec("av") is not None


def require_encoder(fmt: str) -> None:
    """One line naming the pip command when the format's encoder is not installed."""
    if fmt == MP4 and not has_mp4_encoder():
        raise VideoError(f"MP4 needs the PyAV encoder: {INSTALL_HINT}; or write a GIF (-o robot.gif)")


class FrameWriter(Protocol):
    def write(self, frame: np.ndarray) -> None: ...
    def close(self) -> None: ...


class Mp4Writer:
    """H.264 MP4 (yuv420p, plays everywhere); frames are (height, width, 3) uint8 RGB."""

    def __init__(self, path: Path, fps: int, width: int, height: int) -> None:
        import av

        self._container: Any = av.open(str(path), mode="w")
        stream: Any = self._container.add_stream("libx264", rate=fps)
        stream.width = width
        stream.height = height
        stream.pix_fmt = "yuv420p"
        stream.options = {"crf": "20", "preset": "medium"}
        self._stream = stream
        self._av = av
        self.frames = 0

    def write(self, frame: np.ndarray) -> None:
        video_frame = self._av.VideoFrame.from_ndarray(np.ascontiguousarray(frame), format="rgb24")
        for packet in self._stream.encode(video_frame):
            self._container.mux(packet)
        self.frames += 1

    def close(self) -> None:
        for packet in self._stream.encode():
            self._container.mux(packet)
        self._container.close()


class GifWriter:
    """An animated GIF that loops, streamed: each kept frame is quantised, LZW-encoded and
    written at once, so memory does not grow with the length (Pillow's ``save_all`` holds
    every frame until the end). Keeps every k-th frame so it plays at <= GIF_MAX_FPS; each
    frame carries its own 128-colour palette."""

    def __init__(self, path: Path, fps: int) -> None:
        self.path = path
        self.every = max(1, int(np.ceil(fps / GIF_MAX_FPS)))
        self.fps = fps / self.every
        self._duration = int(round(1000.0 / self.fps))
        self._file: BinaryIO | None = None
        self._seen = 0
        self.frames = 0

    def write(self, frame: np.ndarray) -> None:
        from PIL import GifImagePlugin, Image

        if self._seen % self.every == 0:
            image = Image.fromarray(np.ascontiguousarray(frame))
            q = image.quantize(colors=128, method=Image.Quantize.MEDIANCUT, dither=Image.Dither.NONE)
            if self._file is None:
                self._file = open(self.path, "wb")  # noqa: SIM115 - the staged temporary file, closed in close()
                header, _ = GifImagePlugin.getheader(
                    q.copy(), info={"loop": 0, "duration": self._duration, "optimize": False}
                )
                self._file.write(b"".join(header))
            k = self.frames  # frame k ends on the 10 ms nearest (k + 1) periods: exact timing (gif_durations)
            delay = 10 * round((k + 1) * 100.0 / self.fps) - 10 * round(k * 100.0 / self.fps)
            data = GifImagePlugin.getdata(q, duration=delay, disposal=1, include_color_table=True)
            self._file.write(b"".join(bytes(d) for d in data))
            self.frames += 1
        self._seen += 1

    def close(self) -> None:
        if self._file is None:
            return
        self._file.write(b";")  # the GIF trailer
        self._file.close()
        self._file = None


def gif_durations(n_frames: int, fps: float) -> list[int]:
    """Per-frame delays (ms) that play n frames at fps exactly: a GIF stores delays in whole
    centiseconds, so 15 fps (66.7 ms) alternates 70, 60, 70 ms; frame k ends at the 10 ms
    nearest k + 1 frame periods, so the total is never more than 5 ms off."""
    ends = [10 * round((k + 1) * 100.0 / fps) for k in range(n_frames)]
    return [b - a for a, b in zip([0, *ends[:-1]], ends)]


def open_writer(path: Path, fps: int, width: int, height: int) -> Mp4Writer | GifWriter:
    """The writer for the file's format (mp4 or gif)."""
    fmt = video_format(path)
    if fmt == MP4:
        return Mp4Writer(path, fps, width, height)
    return GifWriter(path, fps)
