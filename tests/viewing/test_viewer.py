"""`modbot view` without a display: one line, before MuJoCo's viewer is even imported."""

from __future__ import annotations

from pathlib import Path

import pytest

from helpers import assert_one_line_error, run_cli
from modbot.genome.io import save_genome
from modbot.genome.tree import Genome, rect, servo
from modbot.viewing.viewer import NoDisplayError, check_display


def test_check_display_needs_x11_or_wayland_on_linux() -> None:
    with pytest.raises(NoDisplayError, match="no display for the viewer"):
        check_display({}, "linux")
    with pytest.raises(NoDisplayError, match="modbot video"):
        check_display({"DISPLAY": "", "WAYLAND_DISPLAY": ""}, "linux")
    check_display({"DISPLAY": ":0"}, "linux")
    check_display({"WAYLAND_DISPLAY": "wayland-0"}, "linux")
    check_display({}, "darwin")  # macOS and Windows open windows without these


@pytest.fixture
def genome_file(tmp_path: Path) -> Path:
    save_genome(Genome(rect(**{"+x": servo((0.5, 1.0, 0.0, 0.0), 0)})), tmp_path / "g.json")
    return tmp_path / "g.json"


def test_view_without_a_display_is_one_line(genome_file: Path) -> None:
    r = run_cli("view", genome_file, env={"DISPLAY": "", "WAYLAND_DISPLAY": ""}, timeout=60)
    line = assert_one_line_error(r, "no display for the viewer")
    assert "modbot video ROBOT -o robot.mp4" in line and r.stdout == ""


def test_view_on_a_display_glfw_cannot_open_is_one_line(genome_file: Path, tmp_path: Path) -> None:
    # an X display nobody serves: GLFW fails to initialise, which must not hang or trace back
    r = run_cli("view", genome_file, env={"DISPLAY": ":97", "WAYLAND_DISPLAY": "", "XAUTHORITY": str(tmp_path)})
    assert_one_line_error(r, "cannot open a window")


def test_view_checks_its_arguments_before_the_display(genome_file: Path) -> None:
    r = run_cli("view", genome_file, "--speed", "0", env={"DISPLAY": "", "WAYLAND_DISPLAY": ""})
    assert_one_line_error(r, "--speed must be > 0")
