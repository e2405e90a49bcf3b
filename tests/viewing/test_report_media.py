"""`modbot report` shows a short GIF of the best elite of each algorithm, and still works
(with one warning) where nothing can be rendered."""

from __future__ import annotations

from pathlib import Path

import pytest
from PIL import Image

from helpers import run_main
from modbot.storage import open_archive
from modbot.viewing import video


def test_the_report_page_shows_the_best_elites_gait(run_dir: Path, tmp_path: Path) -> None:
    r = run_main("report", run_dir, "--out", tmp_path / "rep", "--quiet")
    assert r.returncode == 0, r.stderr
    if "no gait animations" in r.stderr:
        pytest.skip(f"no off-screen OpenGL here: {r.stderr.strip()}")
    assert r.stderr == ""
    gif = tmp_path / "rep" / "figures" / "gait_map-elites.gif"
    image = Image.open(gif)
    assert image.n_frames > 1 and image.size == (320, 240)
    md = (tmp_path / "rep" / "report.md").read_text()
    archive = open_archive(run_dir)
    best = archive.best()
    assert "## Gaits of the best robots" in md and "figures/gait_map-elites.gif" in md
    assert f"cell {best[0]},{best[1]}" in md and f"{archive.entries[best].fitness:.4f} m" in md
    html = (tmp_path / "rep" / "report.html").read_text()
    assert html.count("data:image/gif;base64,") == 1
    none = run_main("report", run_dir, "--out", tmp_path / "plain", "--quiet", "--no-gifs")
    assert none.returncode == 0 and not list((tmp_path / "plain" / "figures").glob("*.gif"))


def test_without_opengl_the_report_has_no_gifs_and_one_warning(
    run_dir: Path, tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    monkeypatch.setattr(video, "BACKENDS", ("no-such-backend",))
    monkeypatch.setenv("MUJOCO_GL", "no-such-backend")
    r = run_main("report", run_dir, "--out", tmp_path / "rep", "--quiet")
    assert r.returncode == 0
    lines = r.stderr.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("modbot: warning: no gait animations in the report")
    md = (tmp_path / "rep" / "report.md").read_text()
    assert "Gaits" not in md and "## Figures" in md
    assert not list((tmp_path / "rep" / "figures").glob("*.gif"))
