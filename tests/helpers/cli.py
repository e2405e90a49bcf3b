"""Run `modbot` as a user would (a subprocess) or in-process (fast), and check its errors.

Every CLI test goes through these three so "one line on stderr, no traceback" means the
same thing everywhere.
"""

from __future__ import annotations

import contextlib
import io
import os
import subprocess
import sys
from collections.abc import Mapping
from pathlib import Path
from typing import NamedTuple

from modbot.cli.main import main

#: Set for every subprocess: unbuffered output, and no telemetry from the Rerun SDK.
QUIET_ENV = {"PYTHONUNBUFFERED": "1", "RERUN_ANALYTICS": "off"}


class CliResult(NamedTuple):
    """Exit code and captured output of one `modbot` invocation."""

    returncode: int
    stdout: str
    stderr: str


def run_cli(
    *args: str | Path, cwd: str | Path | None = None, env: Mapping[str, str] | None = None, timeout: float = 180
) -> CliResult:
    """`python -m modbot ARGS` in a subprocess (the environment plus `env`)."""
    full_env = {**os.environ, **QUIET_ENV, **(env or {})}
    proc = subprocess.run(
        [sys.executable, "-m", "modbot", *map(str, args)],
        capture_output=True,
        text=True,
        cwd=cwd,
        env=full_env,
        timeout=timeout,
        check=False,
    )
    return CliResult(proc.returncode, proc.stdout, proc.stderr)


def modbot_process(
    *args: str | Path,
    cwd: str | Path | None = None,
    env: Mapping[str, str] | None = None,
    stdout: int = subprocess.PIPE,
    stderr: int = subprocess.PIPE,
) -> subprocess.Popen[str]:
    """`python -m modbot ARGS` started in the background, for tests that signal it."""
    full_env = {**os.environ, **QUIET_ENV, **(env or {})}
    return subprocess.Popen(
        [sys.executable, "-m", "modbot", *map(str, args)],
        cwd=cwd,
        env=full_env,
        text=True,
        stdout=stdout,
        stderr=stderr,
    )


def run_main(*args: str | Path) -> CliResult:
    """`modbot.cli.main.main(ARGS)` in this process, stdout and stderr captured.

    argparse's own errors (SystemExit) become their exit code, as in a real process.
    """
    out, err = io.StringIO(), io.StringIO()
    with contextlib.redirect_stdout(out), contextlib.redirect_stderr(err):
        try:
            code = main([str(a) for a in args])
        except SystemExit as exc:
            code = exc.code if isinstance(exc.code, int) else (0 if exc.code is None else 1)
    return CliResult(code, out.getvalue(), err.getvalue())


def assert_error_after_warnings(result: CliResult | str, *fragments: str) -> str:
    """One error line as `assert_one_line_error` wants it, after any number of warning lines.

    For a play in a subprocess: a busy machine may make it warn (the control rate dipped
    below 90 %) before it ends; what must hold at any speed is the one error line.
    """
    stderr = result.stderr if isinstance(result, CliResult) else result
    if isinstance(result, CliResult):
        assert result.returncode != 0, f"exit code 0; stdout: {result.stdout!r}"
    lines = stderr.strip().splitlines()
    assert all(line.startswith("modbot: warning: ") for line in lines[:-1]), stderr
    return assert_one_line_error(lines[-1] if lines else "", *fragments)


def assert_one_line_error(result: CliResult | str, *fragments: str) -> str:
    """Exactly one stderr line, `modbot: error: ...` containing every fragment, no traceback.

    Given a CliResult, its exit code must also be non-zero. Returns the line.
    """
    if isinstance(result, CliResult):
        assert result.returncode != 0, f"exit code 0; stdout: {result.stdout!r}"
        stderr = result.stderr
    else:
        stderr = result
    assert "Traceback" not in stderr, stderr
    lines = stderr.strip().splitlines()
    assert len(lines) == 1, f"expected one line on stderr, got {len(lines)}:\n{stderr}"
    line = lines[0]
    assert line.startswith("modbot: error: "), line
    missing = [f for f in fragments if f not in line]
    assert not missing, f"{missing} not in {line!r}"
    return line
