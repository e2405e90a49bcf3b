"""Hardening of runs (issue 10) that needs real processes or a store under attack: the
store is complete or absent whatever instant a run dies, two creators have one winner,
limits the operators cannot grow within still run, pool workers die with their parent
and leave the terminal, Ctrl-C during start-up is one line, a bug is one line."""

from __future__ import annotations

import os
import signal
import subprocess
import sys
import threading
from pathlib import Path

import pytest

from helpers import assert_one_line_error, modbot_process, run_cli, run_main, wait_until
from helpers.search import store_contents, write_config
from modbot.errors import StoreError
from modbot.storage import RunStore
from modbot.storage.atomic import temp_names


# ---- values inside the schema that the operators cannot grow within -----------------------
@pytest.mark.parametrize("limits", [{"max_depth": 0}, {"max_modules": 1}], ids=["depth-0", "one-module"])
@pytest.mark.parametrize("algorithm", ["ea", "map-elites"])
def test_limits_that_allow_only_the_root_end_cleanly(tmp_path: Path, limits: dict, algorithm: str) -> None:
    """Mutation has nothing to do (no crash in generation 1, as before), every child is the
    lone root again, so the run stalls: one line, the store kept, resume says why."""
    cfg = write_config(tmp_path / "c.yaml", evaluations=40, limits=limits)
    out = tmp_path / "run"
    argv = ("evolve", "--algorithm", algorithm, "--config", cfg, "--seed", "3", "--out", out, "--workers", "1")
    r = run_main(*argv, "--quiet")
    assert r.returncode == 2 and "Traceback" not in r.stderr  # stderr: the start line, then the error
    assert r.stderr.strip().splitlines()[-1].startswith("modbot: error: no new robot in 10 generations")
    with RunStore.open(out) as store:
        assert store.status == "stalled" and set(store.elites()) == {(1, 0)}
    assert_one_line_error(run_main("evolve", "--resume", "--out", out), "stopped without spending its budget")


# ---- atomic creation ---------------------------------------------------------------------
CONFIG = {"algorithm": "ea", "evaluations": 6}


#: Rounds of the creators' race: a sweeper that deleted a builder's file between its
#: creation and its lock failed about one round in eight, so luck passes 60 in < 1 in 1000.
RACE_ROUNDS = 60


def test_two_creators_of_one_store_have_exactly_one_winner(tmp_path: Path) -> None:
    n = 6
    for round_ in range(RACE_ROUNDS):
        out = tmp_path / f"run{round_}"
        barrier = threading.Barrier(n)
        outcomes: list[object] = [None] * n

        def create(k: int, out: Path = out, barrier: threading.Barrier = barrier, outcomes: list = outcomes) -> None:
            barrier.wait()
            try:
                RunStore.create(out, algorithm="ea", seed=k, config=CONFIG).close()
                outcomes[k] = "won"
            except StoreError as exc:
                outcomes[k] = str(exc)

        threads = [threading.Thread(target=create, args=(k,)) for k in range(n)]
        for t in threads:
            t.start()
        for t in threads:
            t.join()
        assert outcomes.count("won") == 1, (round_, outcomes)
        assert all(o == "won" or "already holds a run" in str(o) for o in outcomes), (round_, outcomes)
        with RunStore.open(out) as store:
            assert store.seed == outcomes.index("won")
        assert sorted(p.name for p in out.iterdir()) == ["run.sqlite"], "no temporary file or side file is left"


@pytest.mark.parametrize("step", ["build", "publish"])
def test_a_creation_cut_at_any_step_leaves_no_store(tmp_path: Path, monkeypatch: pytest.MonkeyPatch, step: str) -> None:
    """A KeyboardInterrupt stands in for the kill: before the link nothing is at the name."""
    import modbot.storage.atomic as atomic

    def cut(*args: object, **kwargs: object) -> None:
        raise KeyboardInterrupt

    if step == "build":
        monkeypatch.setattr(atomic, "_publish", cut)
    else:
        monkeypatch.setattr(atomic.os, "link", cut)
    out = tmp_path / "run"
    with pytest.raises(KeyboardInterrupt):
        RunStore.create(out, algorithm="ea", seed=1, config=CONFIG)
    assert not (out / "run.sqlite").exists()
    monkeypatch.undo()
    RunStore.create(out, algorithm="ea", seed=1, config=CONFIG).close()  # the same command works


def test_a_killed_builder_s_temporary_file_is_swept_by_the_next_creation(tmp_path: Path) -> None:
    out = tmp_path / "run"
    out.mkdir()
    stale = out / ".run.sqlite.dead0000.tmp"
    stale.write_bytes(b"half a database")
    RunStore.create(out, algorithm="ea", seed=1, config=CONFIG).close()
    assert not stale.exists() and temp_names(out / "run.sqlite") == []


def test_a_kill_in_the_first_milliseconds_leaves_a_resumable_store_or_none(tmp_path: Path) -> None:
    cfg = write_config(tmp_path / "c.yaml", evaluations=40)
    out = tmp_path / "run"
    argv = ("evolve", "--algorithm", "ea", "--config", cfg, "--seed", "4", "--out", out, "--workers", "1", "--quiet")
    proc = modbot_process(*argv, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    try:
        wait_until(
            lambda: temp_names(out / "run.sqlite") or (out / "run.sqlite").exists() or proc.poll() is not None,
            "the store being created",
            interval=0.0005,
        )
    finally:
        proc.send_signal(signal.SIGKILL)
        proc.wait()
    if (out / "run.sqlite").exists():
        r = run_cli("evolve", "--resume", "--out", out, "--workers", "1", "--quiet")
    else:
        r = run_cli(*argv)
    assert r.returncode == 0, r.stderr
    ref = tmp_path / "ref"
    assert run_main(*argv[:-5], "--out", ref, "--workers", "1", "--quiet").returncode == 0
    assert store_contents(out) == store_contents(ref)


# ---- helper processes ----------------------------------------------------------------------
def _descendants(pid: int) -> set[int]:
    """Every living process below `pid` (from /proc)."""
    children: dict[int, list[int]] = {}
    for entry in os.listdir("/proc"):
        if not entry.isdigit():
            continue
        try:
            stat = Path(f"/proc/{entry}/stat").read_text()
        except OSError:
            continue
        ppid = int(stat.rsplit(")", 1)[1].split()[1])
        children.setdefault(ppid, []).append(int(entry))
    out: set[int] = set()
    todo = [pid]
    while todo:
        for child in children.get(todo.pop(), []):
            out.add(child)
            todo.append(child)
    return out


def _alive(pid: int) -> bool:
    try:
        state = Path(f"/proc/{pid}/stat").read_text().rsplit(")", 1)[1].split()[0]
    except OSError:
        return False
    return state != "Z"


def _forkserver_loading(pid: int) -> bool:
    """True once the pool's forkserver of `pid` is loading MuJoCo (its preload: the moment a
    Ctrl-C used to make it print a traceback of its own)."""
    for child in _descendants(pid):
        try:
            if b"multiprocessing.forkserver" not in Path(f"/proc/{child}/cmdline").read_bytes():
                continue
            if "mujoco" in Path(f"/proc/{child}/maps").read_text():
                return True
        except OSError:
            continue
    return False


needs_proc = pytest.mark.skipif(not Path("/proc/self/stat").exists(), reason="reads /proc (Linux)")


@needs_proc
def test_pool_workers_die_with_a_killed_run_and_release_its_terminal(tmp_path: Path) -> None:
    cfg = write_config(tmp_path / "c.yaml", evaluations=2000, evaluation={"warmup": 0.2, "duration": 1.0})
    out = tmp_path / "run"
    proc = modbot_process(
        "evolve", "--algorithm", "ea", "--config", cfg, "--seed", "5", "--out", out, "--workers", "2", "--quiet"
    )
    assert proc.stdout is not None and proc.stderr is not None
    try:
        helpers = wait_until(lambda: len(d := _descendants(proc.pid)) >= 3 and d, "the forkserver and two workers")
        wait_until(lambda: (out / "run.sqlite").exists(), "the run to start")
    finally:
        proc.send_signal(signal.SIGKILL)
        proc.wait()
    wait_until(lambda: not any(_alive(p) for p in helpers), "every helper process to end")
    # nobody holds the pipes any more: reading them ends (a worker holding them would block)
    assert proc.stdout.read() == "" and "Traceback" not in proc.stderr.read()


@needs_proc
def test_ctrl_c_during_start_up_is_one_line_and_leaves_no_traceback(tmp_path: Path) -> None:
    """SIGINT to the whole process group (what the terminal sends) while the pool starts."""
    cfg = write_config(tmp_path / "c.yaml", evaluations=2000)
    out = tmp_path / "run"
    argv = ["evolve", "--algorithm", "ea", "--config", str(cfg), "--out", str(out), "--workers", "2", "--quiet"]
    proc = subprocess.Popen(
        [sys.executable, "-m", "modbot", *argv],
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
        start_new_session=True,
        env={**os.environ, "PYTHONUNBUFFERED": "1"},
    )
    try:
        wait_until(lambda: _forkserver_loading(proc.pid) or proc.poll() is not None, "the forkserver's preload")
        os.killpg(proc.pid, signal.SIGINT)
        _, err = proc.communicate(timeout=120)
    finally:
        if proc.poll() is None:
            os.killpg(proc.pid, signal.SIGKILL)
            proc.wait()
    assert proc.returncode == 130, err
    assert "Traceback" not in err and len(err.strip().splitlines()) <= 2, err  # the start line and the error
    assert err.strip().splitlines()[-1].startswith("modbot: "), err


# ---- a bug in modbot -------------------------------------------------------------------------
def test_an_unexpected_exception_is_exit_1_and_one_line_naming_the_traceback_file(
    monkeypatch: pytest.MonkeyPatch, tmp_path: Path
) -> None:
    import modbot.cli.robot as robot_cli

    def boom(args: object) -> int:
        raise ValueError("high <= 0")

    monkeypatch.setattr(robot_cli, "_random", boom)
    monkeypatch.setenv("TMPDIR", str(tmp_path))
    import tempfile

    monkeypatch.setattr(tempfile, "tempdir", None)
    r = run_main("random", "-o", tmp_path / "g.json")
    line = assert_one_line_error(r, "internal error (a bug in modbot): ValueError: high <= 0", "MODBOT_DEBUG=1")
    assert r.returncode == 1
    written = line.split("traceback in ", 1)[1].split(" ")[0]
    assert "Traceback" in Path(written).read_text() and "high <= 0" in Path(written).read_text()
    monkeypatch.setenv("MODBOT_DEBUG", "1")
    r = run_main("random", "-o", tmp_path / "g.json")
    assert r.returncode == 1 and "Traceback" in r.stderr and r.stderr.strip().endswith("ValueError: high <= 0")


def test_an_interrupt_before_the_first_commit_says_so_and_the_run_resumes(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    from modbot.search.runner import EvolutionRun

    cfg = write_config(tmp_path / "c.yaml", evaluations=40)
    out = tmp_path / "run"
    real_run = EvolutionRun.run

    def interrupted(self: EvolutionRun, *args: object, **kwargs: object) -> None:
        raise KeyboardInterrupt

    monkeypatch.setattr(EvolutionRun, "run", interrupted)
    argv = ("evolve", "--algorithm", "ea", "--config", cfg, "--seed", "6", "--out", out, "--workers", "1", "--quiet")
    r = run_main(*argv)
    assert r.returncode == 130 and "Traceback" not in r.stderr
    last = r.stderr.strip().splitlines()[-1]
    assert "before its first generation was committed" in last and "generation -1" not in last
    monkeypatch.setattr(EvolutionRun, "run", real_run)
    assert run_main("evolve", "--resume", "--out", out, "--workers", "1", "--quiet").returncode == 0
