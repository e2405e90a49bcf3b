"""Off-screen OpenGL work (pictures, videos) in a child process, one try per backend.

MuJoCo picks its OpenGL backend from MUJOCO_GL when it is first imported, so trying EGL
and then OSMesa needs a fresh process per backend; a GL crash also stays in the child.
A worker module reads one JSON job on stdin and prints one JSON result on its last line.
"""

from __future__ import annotations

import json
import os
import subprocess
import sys
from collections.abc import Sequence
from dataclasses import dataclass, field
from typing import Any

BACKENDS: tuple[str, ...] = ("egl", "osmesa")
TIMEOUT_S = 600.0


@dataclass(frozen=True)
class WorkerOutcome:
    """The backend that worked and the worker's result, or why no backend worked."""

    backend: str | None
    result: dict[str, Any] = field(default_factory=dict)
    reason: str | None = None

    @property
    def ok(self) -> bool:
        return self.backend is not None


def backends_to_try(backends: Sequence[str] = BACKENDS) -> list[str]:
    """The user's MUJOCO_GL first (if set), then the others in order."""
    user = os.environ.get("MUJOCO_GL", "").strip().lower()
    return ([user] if user else []) + [b for b in backends if b != user]


def last_line(text: str) -> str:
    lines = [line.strip() for line in text.strip().splitlines() if line.strip()]
    return lines[-1] if lines else "no output"


def run_worker(
    module: str, job: dict[str, Any], backends: Sequence[str] = BACKENDS, timeout: float = TIMEOUT_S
) -> WorkerOutcome:
    """Run `python -m module` with the job on stdin under each backend until one succeeds.

    Never raises for GL trouble: the outcome says what failed with each backend. A worker
    that fails for a reason of its own (exit code 3: not a GL problem) is not retried.
    """
    text = json.dumps(job)
    failures = []
    for backend in backends_to_try(backends):
        env = dict(os.environ, MUJOCO_GL=backend, PYOPENGL_PLATFORM=backend)
        try:
            proc = subprocess.run(
                [sys.executable, "-m", module],
                input=text,
                check=False,
                capture_output=True,
                text=True,
                env=env,
                timeout=timeout,
            )
        except subprocess.TimeoutExpired:
            failures.append(f"{backend}: timed out after {timeout:.0f} s")
            continue
        if proc.returncode == 0:
            try:
                result = json.loads(last_line(proc.stdout))
            except ValueError:
                failures.append(f"{backend}: unreadable answer {last_line(proc.stdout)!r}")
                continue
            return WorkerOutcome(backend, result if isinstance(result, dict) else {})
        failures.append(f"{backend}: {last_line(proc.stderr)}")
        if proc.returncode == WORKER_FAILED:
            break
    return WorkerOutcome(None, {}, "; ".join(failures))


#: Exit code of a worker that failed for a reason no other backend would fix (e.g. an
#: output file it cannot write); it prints that reason as its last stderr line.
WORKER_FAILED = 3
