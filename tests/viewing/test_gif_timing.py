"""GIF frame timing: whatever the fps, the frames' delays add up to the video's length
(a GIF stores whole centiseconds, so 15 fps alternates 70 and 60 ms)."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
from PIL import Image

from modbot.viewing.encode import GifWriter, gif_durations


@pytest.mark.parametrize("fps", [1, 7, 10, 12, 15, 24, 25, 30, 60])
def test_the_delays_add_up_to_the_length_for_every_fps(fps: int) -> None:
    writer_fps = fps / max(1, int(np.ceil(fps / 15)))
    for n in (1, 2, 3, 331):
        delays = gif_durations(n, writer_fps)
        assert all(d % 10 == 0 and d > 0 for d in delays)  # whole centiseconds, as a GIF stores them
        assert abs(sum(delays) - 1000.0 * n / writer_fps) <= 5.0  # never more than half a centisecond off
        # and at every frame, not only at the end: no drift along the way
        ends = np.cumsum(delays)
        assert np.max(np.abs(ends - 1000.0 * np.arange(1, n + 1) / writer_fps)) <= 5.0


def test_a_15_fps_gif_of_22_s_plays_22_s(tmp_path: Path) -> None:
    path = tmp_path / "g.gif"
    writer = GifWriter(path, 30)  # 30 fps in, every 2nd frame kept: 15 fps
    for k in range(661):  # 22 s at 30 fps, t = 0 .. 22 s
        writer.write(np.full((8, 8, 3), k % 256, dtype=np.uint8))
    writer.close()
    image = Image.open(path)
    delays = []
    for i in range(image.n_frames):
        image.seek(i)
        delays.append(image.info["duration"])
    assert image.n_frames == 331 and set(delays) == {60, 70}
    assert sum(delays) == 22070  # 331 frames of 1/15 s (the old 60 ms frames played 19.9 s)
