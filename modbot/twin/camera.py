"""The twin's overhead camera: off-screen frames of the physics, served as MJPEG over HTTP.

A renderer child process (:class:`FrameRenderer`: camera_worker, started by
`modbot.offscreen`, one GL backend tried after another) draws the scene from a copy of qpos;
a feeder thread hands it the newest snapshot each frame slot and skips slots while the child
is still busy, so frames drop when rendering falls behind and the physics never waits for
them. An HTTP server on 127.0.0.1:PORT serves every client at once:

    /stream.mjpg   multipart/x-mixed-replace MJPEG (what IP cameras serve; cv2.VideoCapture opens it)
    /frame.jpg     the newest frame
"""

from __future__ import annotations

import http.server
import socketserver
import struct
import subprocess
import tempfile
import threading
import time
from dataclasses import dataclass
from pathlib import Path
from typing import IO

import mujoco

from modbot.errors import ModbotError
from modbot.offscreen import RendererError, start_renderer
from modbot.twin.physics import Twin
from modbot.twin.scene import CAMERA_NAME

BOUNDARY = "modbotframe"
WORKER = "modbot.twin.camera_worker"


class CameraError(ModbotError):
    """The twin's camera cannot render or serve."""


@dataclass(frozen=True)
class CameraSettings:
    """Frame size, rate and JPEG quality of the twin's camera."""

    port: int
    width: int = 640
    height: int = 480
    fps: float = 15.0
    quality: int = 80

    def __post_init__(self) -> None:
        if not (16 <= self.width <= 1920 and 16 <= self.height <= 1080):
            raise CameraError(f"camera size {self.width}x{self.height} is outside 16x16 .. 1920x1080")
        if not 0.5 <= self.fps <= 60.0:
            raise CameraError(f"camera rate {self.fps:g} fps is outside 0.5 .. 60")
        if not 0 <= self.port <= 65535:
            raise CameraError(f"camera port {self.port} is outside 0..65535")


class FrameRenderer:
    """The camera's renderer: the child process and its pipes, one JPEG of a qpos per
    :meth:`frame`. TwinCamera feeds it the twin's state at its frame rate; a caller that
    makes frames on its own clock (the twin on a virtual one, benchmarks/adapt.py) calls it
    itself, for the same picture: the scene, the marker, the board, the camera, the quality."""

    def __init__(self, model: mujoco.MjModel, settings: CameraSettings) -> None:
        self._dir = tempfile.TemporaryDirectory(prefix="modbot-twin-camera-")
        path = Path(self._dir.name) / "twin.mjb"
        mujoco.mj_saveModel(model, str(path), None)
        job = {
            "model": str(path),
            "width": settings.width,
            "height": settings.height,
            "quality": settings.quality,
            "camera": CAMERA_NAME,
        }
        try:
            self.proc, self.backend = start_renderer(WORKER, job)
        except RendererError as exc:
            self._dir.cleanup()
            raise CameraError(f"cannot render off-screen ({exc})") from None

    def frame(self, qpos: bytes) -> bytes:
        """The JPEG of the model in the pose `qpos` (nq float64), seen by the overhead camera."""
        stdin, stdout = self.proc.stdin, self.proc.stdout
        assert stdin is not None and stdout is not None
        stdin.write(qpos)
        stdin.flush()
        head = _read(stdout, 4)
        return _read(stdout, struct.unpack("<I", head)[0])

    def close(self) -> None:
        if self.proc.stdin is not None:
            self.proc.stdin.close()
        try:
            self.proc.wait(timeout=5)
        except subprocess.TimeoutExpired:
            self.proc.kill()
            self.proc.wait()
        self._dir.cleanup()


def rendering_failure(model: mujoco.MjModel) -> str | None:
    """Why no off-screen backend can render `model` (None: one can), tried as the camera tries them."""
    try:
        FrameRenderer(model, CameraSettings(port=0, width=64, height=48)).close()
    except CameraError as exc:
        return str(exc)
    return None


def _read(stream: IO[bytes], n: int) -> bytes:
    data = stream.read(n)
    if len(data) < n:
        raise CameraError("the camera's renderer stopped")
    return data


class TwinCamera:
    """Render `twin` at the settings' rate and serve the frames (see the module docstring)."""

    def __init__(self, twin: Twin, settings: CameraSettings) -> None:
        self.twin = twin
        self.settings = settings
        self.frames = 0  # frames rendered
        self.dropped = 0  # frame slots skipped because rendering was behind
        self._jpeg: bytes | None = None
        self._cond = threading.Condition()
        self._stop = threading.Event()
        self._renderer = FrameRenderer(twin.model, settings)
        self.backend = self._renderer.backend
        owner = self

        class Handler(http.server.BaseHTTPRequestHandler):
            def log_message(self, format: str, *args: object) -> None:
                return

            def do_GET(self) -> None:
                path = self.path.split("?")[0]
                if path in ("/", "/stream.mjpg", "/stream", "/video"):
                    owner._stream(self)
                elif path in ("/frame.jpg", "/snapshot.jpg"):
                    jpeg = owner.wait_frame(0, timeout=5.0)[1]
                    self.send_response(200)
                    self.send_header("Content-Type", "image/jpeg")
                    self.send_header("Content-Length", str(len(jpeg)))
                    self.end_headers()
                    self.wfile.write(jpeg)
                else:
                    self.send_error(404, "try /stream.mjpg or /frame.jpg")

        class Server(socketserver.ThreadingMixIn, http.server.HTTPServer):
            daemon_threads = True
            allow_reuse_address = True

        try:
            self._http = Server(("127.0.0.1", settings.port), Handler)
        except OSError as exc:
            self._renderer.close()
            raise CameraError(f"cannot serve the camera on 127.0.0.1:{settings.port}: {exc.strerror or exc}") from None
        self.port = int(self._http.server_address[1])
        self.url = f"http://127.0.0.1:{self.port}/stream.mjpg"
        self._threads = [
            threading.Thread(target=self._feed, name="twin-camera-feed", daemon=True),
            threading.Thread(target=self._http.serve_forever, name="twin-camera-http", daemon=True),
        ]

    def start(self) -> TwinCamera:
        for t in self._threads:
            t.start()
        return self

    def stop(self) -> None:
        self._stop.set()
        self._http.shutdown()
        self._http.server_close()
        self._threads[0].join(timeout=5)
        self._renderer.close()
        with self._cond:
            self._cond.notify_all()

    def _feed(self) -> None:
        period = 1.0 / self.settings.fps
        due = time.monotonic()
        while not self._stop.is_set():
            qpos = self.twin.snapshot().tobytes()
            try:
                jpeg = self._renderer.frame(qpos)
            except (CameraError, OSError, ValueError):
                return
            with self._cond:
                self._jpeg = jpeg
                self.frames += 1
                self._cond.notify_all()
            due += period
            now = time.monotonic()
            if now > due:  # behind: drop the slots already past
                missed = int((now - due) / period) + 1
                self.dropped += missed
                due += missed * period
            self._stop.wait(max(0.0, due - time.monotonic()))

    def wait_frame(self, after: int, timeout: float = 10.0) -> tuple[int, bytes]:
        """(frame number, JPEG) of the first frame newer than `after`."""
        deadline = time.monotonic() + timeout
        with self._cond:
            while (self.frames <= after or self._jpeg is None) and not self._stop.is_set():
                left = deadline - time.monotonic()
                if left <= 0:
                    raise CameraError("no camera frame within the timeout")
                self._cond.wait(left)
            if self._jpeg is None:
                raise CameraError("the camera stopped")
            return self.frames, self._jpeg

    def _stream(self, handler: http.server.BaseHTTPRequestHandler) -> None:
        handler.send_response(200)
        handler.send_header("Content-Type", f"multipart/x-mixed-replace; boundary={BOUNDARY}")
        handler.send_header("Cache-Control", "no-cache")
        handler.end_headers()
        seen = 0
        try:
            while not self._stop.is_set():
                seen, jpeg = self.wait_frame(seen)
                handler.wfile.write(
                    f"--{BOUNDARY}\r\nContent-Type: image/jpeg\r\nContent-Length: {len(jpeg)}\r\n\r\n".encode()
                    + jpeg
                    + b"\r\n"
                )
                handler.wfile.flush()
        except (OSError, CameraError):
            return  # the client went away, or the camera stopped
