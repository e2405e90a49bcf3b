"""A run keeps the MuJoCo it was started with: `show` says it, and a resume under another
MuJoCo warns that the later generations will not be bit-identical (not refused: an upgrade
must not strand a run)."""

from __future__ import annotations

import sqlite3
from importlib.metadata import version
from pathlib import Path

from helpers import run_main
from helpers.search import evolve_args, write_config


def _set_meta(run: Path, value: str | None) -> None:
    with sqlite3.connect(run / "run.sqlite") as c:
        c.execute("DELETE FROM meta WHERE key = 'mujoco_version'")
        if value is not None:
            c.execute("INSERT INTO meta VALUES ('mujoco_version', ?)", (value,))
    c.close()


def test_a_run_keeps_its_mujoco_and_a_resume_under_another_warns(tmp_path: Path) -> None:
    config = write_config(tmp_path / "tiny.yaml", evaluations=40)
    out = tmp_path / "run"
    first = run_main(*evolve_args(config, out))
    assert first.returncode == 0, first.stderr
    installed = version("mujoco")
    shown = run_main("show", out)
    assert f"simulator  MuJoCo {installed}" in shown.stdout
    same = run_main("evolve", "--resume", "--out", out, "--evaluations", "60", "--quiet", "--workers", "1")
    assert same.returncode == 0 and "MuJoCo" not in same.stderr, same.stderr
    _set_meta(out, "3.0.0")
    other = run_main("evolve", "--resume", "--out", out, "--evaluations", "80", "--quiet", "--workers", "1")
    assert other.returncode == 0, other.stderr
    assert f"was started with MuJoCo 3.0.0 and goes on with MuJoCo {installed}" in other.stderr
    assert next(line for line in other.stderr.splitlines() if "MuJoCo" in line).startswith("modbot: warning: ")
    assert "simulator  MuJoCo 3.0.0" in run_main("show", out).stdout
    _set_meta(out, None)  # a run from before the version was kept: nothing to compare
    old = run_main("evolve", "--resume", "--out", out, "--evaluations", "100", "--quiet", "--workers", "1")
    assert old.returncode == 0 and "MuJoCo" not in old.stderr, old.stderr
    assert "simulator  MuJoCo version not recorded" in run_main("show", out).stdout
