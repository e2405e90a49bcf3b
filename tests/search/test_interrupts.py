"""A signal is an interrupt on every path, never a result (issue 18): SIGTERM inside a
simulation, and SIGTERM while the command line is still loading."""

from __future__ import annotations

import contextlib
import signal
import subprocess
import sys
import textwrap
from pathlib import Path
from typing import Any

import pytest

from helpers import assert_one_line_error, run_main
from helpers.cli import QUIET_ENV
from helpers.search import store_contents, write_config
from modbot.simulation import evaluate as evaluate_module
from modbot.simulation import interrupts
from modbot.storage import RunStore


def _argv(cfg: Path, out: Path) -> tuple[str | Path, ...]:
    return ("evolve", "--algorithm", "ea", "--config", cfg, "--seed", "8", "--out", out, "--workers", "1", "--quiet")


def test_sigterm_inside_a_simulation_is_an_interrupt_never_a_stored_result(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    """The signal arrives inside MuJoCo's rollout, whose pybind11 argument conversion turns the
    handler's KeyboardInterrupt into a TypeError (what the issue saw stored as "simulation
    failed: incompatible function arguments")."""
    cfg = write_config(tmp_path / "c.yaml", evaluations=60)
    real = evaluate_module.rollout.rollout
    calls = {"n": 0}

    def rollout(*args: Any, **kwargs: Any) -> Any:
        calls["n"] += "sensordata" in kwargs  # the evaluation's rollout (not the bench start's slump)
        if calls["n"] == 25 and "sensordata" in kwargs:  # in generation 1 (batches of 20): generation 0 is committed
            try:
                signal.raise_signal(signal.SIGTERM)  # the handler runs before this returns
            except KeyboardInterrupt:
                raise TypeError("rollout(): incompatible function arguments") from None
        return real(*args, **kwargs)

    monkeypatch.setattr(evaluate_module.rollout, "rollout", rollout)
    out = tmp_path / "run"
    result = run_main(*_argv(cfg, out))
    assert result.returncode == 130
    start, error = result.stderr.strip().splitlines()  # the run's start line, then the one error line
    assert start.startswith("ea: seed 8") and "Traceback" not in result.stderr
    assert_one_line_error(error, "interrupted after generation 0", "modbot evolve --resume --out")
    with RunStore.open(out) as store:
        assert store.last_generation() == 0 and store.status == "running"
        assert not [r for r in store.results() if "simulation failed" in r.reason]
    monkeypatch.setattr(evaluate_module.rollout, "rollout", real)
    assert run_main("evolve", "--resume", "--out", out, "--workers", "1", "--quiet").returncode == 0
    ref = tmp_path / "ref"
    assert run_main(*_argv(cfg, ref)).returncode == 0
    assert store_contents(out) == store_contents(ref)
    assert not interrupts.pending()


def test_a_simulation_failure_is_still_an_invalid_robot_and_a_bug_is_not(monkeypatch: pytest.MonkeyPatch) -> None:
    from modbot.genome import Genome, rect
    from modbot.simulation.phenotype import realise

    phenotype = realise(Genome(rect()))

    def rejected(*args: object, **kwargs: object) -> None:
        raise ValueError("Error: size 0 must be positive in geom")

    monkeypatch.setattr(evaluate_module, "build_model", rejected)
    result = evaluate_module.evaluate_phenotype(phenotype)
    assert result.fitness is None and result.reason == "simulation failed: Error: size 0 must be positive in geom"

    def bug(*args: object, **kwargs: object) -> None:
        raise TypeError("a bug in modbot")

    monkeypatch.setattr(evaluate_module, "build_model", bug)
    with pytest.raises(TypeError):
        evaluate_module.evaluate_phenotype(phenotype)
    with interrupts.handled(signal.SIGTERM):
        monkeypatch.setattr(evaluate_module, "build_model", rejected)
        with pytest.raises(KeyboardInterrupt):
            with contextlib.suppress(KeyboardInterrupt):  # swallowed, as a library might
                signal.raise_signal(signal.SIGTERM)
            evaluate_module.evaluate_phenotype(phenotype)
    assert not interrupts.pending()


#: Runs `python -m modbot ARGV` with SIGTERM sent to itself when MODULE is first imported,
#: so the signal lands at a chosen instant of start-up, whatever the machine's speed.
_SIGTERM_AT_IMPORT = textwrap.dedent(
    """
    import os, runpy, signal, sys
    module, argv = sys.argv[1], sys.argv[2:]

    class Trap:
        def find_spec(self, name, path=None, target=None):
            if name == module:
                sys.meta_path.remove(self)
                os.kill(os.getpid(), signal.SIGTERM)
            return None

    sys.meta_path.insert(0, Trap())
    sys.argv = ["modbot", *argv]
    runpy.run_module("modbot", run_name="__main__", alter_sys=True)
    """
)


@pytest.mark.parametrize("module", ["modbot.cli.main", "modbot.cli.parsing", "modbot.cli.evolve", "numpy", "mujoco"])
def test_sigterm_while_evolve_starts_is_exit_130_and_leaves_nothing(tmp_path: Path, module: str) -> None:
    cfg = write_config(tmp_path / "c.yaml")
    out = tmp_path / "run"
    proc = subprocess.run(
        [sys.executable, "-c", _SIGTERM_AT_IMPORT, module, *map(str, _argv(cfg, out))],
        capture_output=True,
        text=True,
        env={**__import__("os").environ, **QUIET_ENV},
        timeout=180,
        check=False,
    )
    assert proc.returncode == 130, proc.stderr
    assert proc.stderr.strip() == "modbot: interrupted", proc.stderr
    assert sorted(p.name for p in tmp_path.iterdir()) == ["c.yaml"]
