"""Build modbot's wheel from a copy of the checkout, for the tests in tests/distribution.

The copy holds only what the wheel is built from, so a file the wheel forgets to carry cannot
be found in the checkout by accident; the build is offline (no build isolation: this
environment's setuptools builds it).
"""

from __future__ import annotations

import os
import shutil
import subprocess
import sys
from collections.abc import Mapping
from pathlib import Path

ROOT = Path(__file__).resolve().parents[2]
#: What a wheel is built from: the project metadata, the licence and the folders it maps.
SOURCES = ("pyproject.toml", "README.md", "LICENSE", "modbot", "sim_models", "firmware", "hardware_configs")


def run(cmd: list[str | Path], cwd: Path, env: Mapping[str, str], timeout: float = 180) -> str:
    """Run a command; its stdout, or an assertion with its output."""
    result = subprocess.run(
        [str(c) for c in cmd], cwd=cwd, env=dict(env), capture_output=True, text=True, timeout=timeout, check=False
    )
    assert result.returncode == 0, f"{' '.join(map(str, cmd))} failed:\n{result.stdout}\n{result.stderr}"
    return result.stdout


def clean_env(**extra: str) -> dict[str, str]:
    """This environment without Python/pip/venv settings that would leak into another interpreter."""
    env = {k: v for k, v in os.environ.items() if not k.startswith(("PYTHON", "PIP_", "VIRTUAL_ENV"))}
    env.update(PIP_DISABLE_PIP_VERSION_CHECK="1", PIP_NO_INPUT="1", RERUN_ANALYTICS="off", **extra)
    return env


def copy_sources(dest: Path) -> Path:
    """Copy what the wheel is built from into dest (created); returns dest."""
    dest.mkdir()
    for name in SOURCES:
        src = ROOT / name
        if src.is_dir():
            shutil.copytree(src, dest / name, ignore=shutil.ignore_patterns("__pycache__", "*.pyc"))
        else:
            shutil.copyfile(src, dest / name)
    return dest


def build_wheel(src: Path, dist: Path) -> Path:
    """Build the wheel of the sources in src into dist, offline; returns its path."""
    env = clean_env(PIP_NO_INDEX="1", PIP_NO_CACHE_DIR="1")
    run([sys.executable, "-m", "pip", "wheel", "--no-deps", "--no-build-isolation", "-w", dist, "."], cwd=src, env=env)
    wheels = list(dist.glob("modbot-*.whl"))
    assert len(wheels) == 1, wheels
    return wheels[0]


def find_python(version: str) -> Path | None:
    """An interpreter of this version (e.g. "3.13"): pythonX.Y on PATH if it runs, else pyenv's."""
    candidates = [shutil.which(f"python{version}")]
    candidates += sorted(str(p) for p in (Path.home() / ".pyenv" / "versions").glob(f"{version}.*/bin/python{version}"))
    for candidate in candidates:
        if candidate is None:
            continue
        probe = subprocess.run(
            [candidate, "-c", "import sys; print('%d.%d' % sys.version_info[:2])"],
            capture_output=True,
            text=True,
            check=False,
        )
        if probe.returncode == 0 and probe.stdout.strip() == version:  # a pyenv shim may refuse to run
            return Path(candidate)
    return None
