"""The twin camera's renderer, in a child process (python -m ...; MUJOCO_GL set by the parent).

Protocol on stdin/stdout: one JSON line {"model": MJB path, "width", "height", "quality",
"camera": name}, answered by one line "ready" (or "error: ..." and exit 3); then frames:
the parent writes nq float64 (the qpos), the child answers a 4-byte little-endian length
and the JPEG. A closed stdin ends it. Rendering here never holds the physics' GIL.
"""

from __future__ import annotations

import json
import struct
import sys

import numpy as np


def _encode(rgb: np.ndarray, quality: int) -> bytes:
    try:
        import cv2

        ok, buf = cv2.imencode(".jpg", rgb[:, :, ::-1], [int(cv2.IMWRITE_JPEG_QUALITY), quality])
        if not ok:
            raise RuntimeError("cv2.imencode failed")
        return bytes(buf.tobytes())
    except ImportError:
        import io

        from PIL import Image

        out = io.BytesIO()
        Image.fromarray(rgb).save(out, format="JPEG", quality=quality)
        return out.getvalue()


def main() -> int:
    job = json.loads(sys.stdin.buffer.readline())
    out = sys.stdout.buffer
    try:
        import mujoco

        model = mujoco.MjModel.from_binary_path(job["model"])
        data = mujoco.MjData(model)
        renderer = mujoco.Renderer(model, int(job["height"]), int(job["width"]))
        mujoco.mj_forward(model, data)
        renderer.update_scene(data, camera=job["camera"])
        renderer.render()
    except Exception as exc:  # noqa: BLE001 - the parent tries the next GL backend
        out.write(f"error: {type(exc).__name__}: {exc}\n".encode())
        out.flush()
        return 3
    out.write(b"ready\n")
    out.flush()
    size = model.nq * 8
    quality = int(job.get("quality", 80))
    while True:
        raw = sys.stdin.buffer.read(size)
        if len(raw) < size:
            return 0
        data.qpos[:] = np.frombuffer(raw, dtype=np.float64)
        mujoco.mj_kinematics(model, data)
        mujoco.mj_camlight(model, data)
        renderer.update_scene(data, camera=job["camera"])
        jpeg = _encode(renderer.render(), quality)
        out.write(struct.pack("<I", len(jpeg)) + jpeg)
        out.flush()


if __name__ == "__main__":
    sys.exit(main())
