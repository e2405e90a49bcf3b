"""`modbot video`: headless MP4 and GIF, the frames the worker reports, and one-line errors."""

from __future__ import annotations

import itertools
from pathlib import Path

import numpy as np
import pytest
from PIL import Image

from helpers import assert_one_line_error, run_cli, run_main
from modbot.genome.io import save_genome
from modbot.genome.tree import Genome, rect, servo
from modbot.simulation.evaluate import EvalSettings, evaluate_phenotype
from modbot.simulation.phenotype import realise
from modbot.viewing import encode, video
from modbot.viewing.video import VideoSpec, make_video

HEADLESS = {"DISPLAY": "", "WAYLAND_DISPLAY": ""}
SHORT = EvalSettings(warmup=0.2, duration=0.5)


def walker() -> Genome:
    return Genome(
        rect(
            **{
                "+x": servo((1.2, 1.5, 0.0, 0.0), 1, **{"+x": rect()}),
                "-x": servo((1.2, 1.5, 1.57, 0.0), 1, **{"+x": rect()}),
            }
        )
    )


@pytest.fixture(scope="module")
def rendering(tmp_path_factory: pytest.TempPathFactory) -> None:
    """Skip where no off-screen OpenGL works (on this project's machines EGL does)."""
    probe = tmp_path_factory.mktemp("probe") / "probe.gif"
    outcome = make_video(Genome(rect()), SHORT, VideoSpec(seconds=0.1, fps=10, width=64, height=64), [probe], "p")
    if not outcome.ok:
        pytest.skip(f"no off-screen OpenGL here: {outcome.reason}")


def test_the_video_measures_the_evaluations_fitness(rendering: None, tmp_path: Path) -> None:
    out = tmp_path / "walker.gif"
    seen: list[tuple[int, int]] = []
    spec = VideoSpec(seconds=0.7, fps=20, width=160, height=120)
    outcome = make_video(walker(), SHORT, spec, [out], "the walker", on_progress=lambda k, n: seen.append((k, n)))
    assert outcome.ok, outcome.reason
    assert seen == [(k, 15) for k in range(1, 16)]  # the worker's frames, as it renders them
    m = outcome.manifest
    expected = evaluate_phenotype(realise(walker()), SHORT).fitness
    assert m["fitness"] == pytest.approx(expected, rel=1e-9) and m["phase"] == "done"
    assert m["frames"] == 15 and m["seconds"] == pytest.approx(0.7) and m["window"] == [0.2, 0.7]
    assert m["camera"]["type"] == "tracking" and m["path_segments"] > 0 and m["grid_square"] == 0.1
    first, last = m["captions"]
    assert first[0] == last[0] == "the walker"
    assert "t =  0.00 s" in first[1] and "warm-up" in first[2]
    assert f"closed: fitness {expected:.4f} m" in last[2]
    gif = Image.open(out)
    assert gif.n_frames == 8 == m["frames_written"][str(out)]  # every other one of 15: it plays at 10 fps
    assert gif.size == (160, 120) and gif.info["duration"] == 100


def test_modbot_video_writes_mp4_and_gif_headless(rendering: None, tmp_path: Path) -> None:
    pytest.importorskip("av", reason="MP4 needs the video extra")
    import av

    save_genome(walker(), tmp_path / "g.json")
    r = run_cli(
        "video", "g.json", "-o", "g.mp4", "--gif", "--seconds", "1", "--fps", "10", "--size", "160x120",
        cwd=tmp_path, env=HEADLESS,
    )  # fmt: skip
    assert r.returncode == 0, r.stderr
    assert r.stdout.startswith("wrote g.mp4, g.gif: 11 frames, 1 s at 10 fps, 160x120")
    assert "video: 1/11 frames after" in r.stderr  # stderr is a log here: plain lines, no bar
    assert "%|" not in r.stderr and "modbot-progress" not in r.stderr
    with av.open(str(tmp_path / "g.mp4")) as container:
        stream = container.streams.video[0]
        frames = [f.to_ndarray(format="rgb24") for f in container.decode(stream)]
        assert stream.codec_context.name == "h264"
    assert len(frames) == 11 and frames[0].shape == (120, 160, 3)
    assert not np.array_equal(frames[0], frames[-1])  # the robot moves, the caption's time changes
    assert Image.open(tmp_path / "g.gif").n_frames == 11


def test_missing_encoder_is_one_line_with_the_pip_command(monkeypatch: pytest.MonkeyPatch, tmp_path: Path) -> None:
    monkeypatch.setattr(encode, "has_mp4_encoder", lambda: False)
    save_genome(walker(), tmp_path / "g.json")
    line = assert_one_line_error(run_main("video", tmp_path / "g.json", "-o", tmp_path / "g.mp4"))
    assert 'pip install "modbot[video]"' in line and "GIF" in line
    assert not (tmp_path / "g.mp4").exists()


def test_no_opengl_is_one_line_and_leaves_no_file(monkeypatch: pytest.MonkeyPatch, tmp_path: Path) -> None:
    monkeypatch.setattr(video, "BACKENDS", ("no-such-backend",))
    monkeypatch.setenv("MUJOCO_GL", "no-such-backend")
    save_genome(walker(), tmp_path / "g.json")
    line = assert_one_line_error(run_main("video", tmp_path / "g.json", "-o", tmp_path / "g.gif", "--seconds", "0.1"))
    assert "no off-screen OpenGL" in line and "no-such-backend" in line
    assert not (tmp_path / "g.gif").exists()


@pytest.mark.parametrize(
    ("args", "fragment"),
    [
        (["-o", "g.avi"], "write .mp4 or .gif"),
        (["-o", "g.gif", "--size", "big"], "WIDTHxHEIGHT"),
        (["-o", "g.gif", "--size", "161x120"], "even number"),
        (["-o", "g.gif", "--fps", "0"], "--fps must be in 1..120"),
        (["-o", "g.gif", "--seconds", "-1"], "--seconds must be in"),
        (["-o", "missing/g.gif"], "cannot write"),
    ],
)
def test_bad_video_arguments_are_one_line(args: list[str], fragment: str, tmp_path: Path) -> None:
    save_genome(walker(), tmp_path / "g.json")
    args = [str(tmp_path / a) if a.startswith(("g.", "missing")) else a for a in args]
    assert_one_line_error(run_main("video", tmp_path / "g.json", *args), fragment)


def test_a_gif_is_streamed_frame_by_frame_not_held_in_memory(tmp_path: Path) -> None:
    """Issue 18: each kept frame is on disk once written (Pillow's save_all held them all)."""
    from modbot.viewing.encode import GifWriter

    path = tmp_path / "s.gif"
    writer = GifWriter(path, fps=15)
    sizes = []
    for k in range(5):
        writer.write(np.full((64, 96, 3), (40 * k, 255 - 40 * k, 7), np.uint8))
        assert writer._file is not None
        writer._file.flush()
        sizes.append(path.stat().st_size)
    writer.close()
    assert all(a < b for a, b in itertools.pairwise(sizes)), sizes
    gif = Image.open(path)
    assert gif.n_frames == 5 and gif.size == (96, 64) and gif.info["duration"] == 70 and gif.info["loop"] == 0
    for k in range(5):
        gif.seek(k)
        assert gif.convert("RGB").getpixel((10, 10)) == (40 * k, 255 - 40 * k, 7)


def test_frames_times_pixels_are_bounded_before_rendering() -> None:
    from modbot.viewing.encode import VideoError
    from modbot.viewing.video import MAX_PIXELS, VideoSpec

    assert VideoSpec(seconds=300, fps=30, width=1920, height=1080).frames * 1920 * 1080 <= MAX_PIXELS
    with pytest.raises(VideoError, match="pixels to render"):
        VideoSpec(seconds=600, fps=120, width=4096, height=4096)
