"""The API's runs (issue 32): `evolve` says its note, `Run.resume` continues and extends a run
exactly as the command does, `experiment` runs and continues a campaign, `Run.risk` is the
ranking of `cells --risk` as data; arguments of the wrong type name their parameter (issue 33);
a script without `if __name__ == "__main__":` runs on a process pool."""

from __future__ import annotations

import os
import subprocess
import sys
import textwrap
from pathlib import Path

import pytest

import modbot
from helpers import run_main
from helpers.search import SMALL_WORLDS, TINY, copy_run, small_worlds, store_contents, tiny_config, write_config
from modbot.errors import ModbotError

#: MAP-Elites whose first generation (20 robots) is larger than a budget of 10.
SMALL = tiny_config(initial_population=20, batch_size=10)


def test_evolve_says_its_note_and_resume_extends_the_run_to_the_larger_one(tmp_path: Path) -> None:
    heard: list[str] = []
    said: list[str] = []
    run = modbot.evolve(
        "map-elites", evaluations=10, seed=3, out=tmp_path / "r", workers=1, config=SMALL, on_warning=heard.append,
        on_info=said.append,
    )  # fmt: skip
    assert run.status == "finished" and len(heard) == 1
    assert "at least 20 robots, more than its budget of 10" in heard[0]
    assert said[0].startswith("map-elites: seed 3, 10 evaluations on 1 local worker")
    with pytest.warns(UserWarning, match="more than its budget"):  # no callback: a Python warning, not silence
        modbot.evolve("map-elites", evaluations=10, seed=3, out=tmp_path / "w", workers=1, config=SMALL)
    assert run.resume(evaluations=40) is run and run.config.evaluations == 40
    whole = modbot.evolve("map-elites", evaluations=40, seed=3, out=tmp_path / "whole", workers=1, config=SMALL)
    assert store_contents(run.path) == store_contents(whole.path)
    assert run.resume().status == "finished"  # nothing left to do: at once
    with pytest.raises(ModbotError, match="not cut to 20"):
        run.resume(evaluations=20)


def test_resume_continues_what_the_command_continues(tiny_run: Path, tmp_path: Path) -> None:
    """A run extended from Python is the run `modbot evolve --resume --evaluations` extends."""
    api, cli = copy_run(tiny_run, tmp_path / "api"), copy_run(tiny_run, tmp_path / "cli")
    modbot.open_run(api).resume(evaluations=80, workers=1)
    r = run_main("evolve", "--resume", "--out", cli, "--evaluations", "80", "--workers", "1", "--quiet")
    assert r.returncode == 0, r.stderr
    assert store_contents(api) == store_contents(cli)


def test_experiment_runs_and_continues_a_campaign(tmp_path: Path) -> None:
    events: list[object] = []
    runs = modbot.experiment(
        tmp_path / "exp", algorithms=["ea"], repetitions=2, evaluations=20, config=tiny_config(), workers=1,
        on_event=events.append, on_info=lambda line: None,
    )  # fmt: skip
    assert [(r.algorithm, r.status) for r in runs] == [("ea", "finished"), ("ea", "finished")]
    assert runs[0].seed != runs[1].seed and any(type(e).__name__ == "JobEnded" for e in events)
    again = modbot.experiment(tmp_path / "exp", algorithms=["ea"], repetitions=2, evaluations=20, config=tiny_config())
    assert [r.path for r in again] == [r.path for r in runs]  # finished runs are skipped, not run again
    with pytest.raises(ModbotError, match="holds a campaign with other settings"):
        modbot.experiment(tmp_path / "exp", algorithms=["ea"], repetitions=3, evaluations=20, config=tiny_config())
    with pytest.raises(ModbotError, match="takes no keyword 'repetition'"):
        modbot.experiment(tmp_path / "x", repetition=2)  # type: ignore[call-arg]


def test_a_robust_experiment_is_the_robust_command(tmp_path: Path) -> None:
    """modbot.experiment(worlds=..., robust=K, recheck=M, prune=...) makes the runs `experiment
    --worlds --robust --recheck --no-prune` makes; the distribution given as its content."""
    config = tiny_config(evaluation={**TINY["evaluation"], "recheck_elites": 2})
    options = {"algorithms": ["ea", "map-elites"], "repetitions": 1, "evaluations": 40, "seed": 3, "workers": 1}
    runs = modbot.experiment(
        tmp_path / "api", config=config, worlds=SMALL_WORLDS, robust=2, recheck=1, prune=False, **options
    )  # type: ignore[arg-type]
    r = run_main(
        "experiment", "--config", write_config(tmp_path / "c.yaml", evaluation=config["evaluation"]),
        "--algorithms", "ea,map-elites", "--repetitions", "1", "--evaluations", "40", "--seed", "3",
        "--workers", "1", "--quiet", "--out", tmp_path / "cli", "--worlds", small_worlds(tmp_path),
        "--robust", "2", "--recheck", "1", "--no-prune",
    )  # fmt: skip
    assert r.returncode == 0, r.stderr
    for run in runs:
        ours = store_contents(run.path)
        theirs = store_contents(tmp_path / "cli" / run.path.relative_to(tmp_path / "api"))
        assert {k: v for k, v in ours.items() if k != "meta"} == {k: v for k, v in theirs.items() if k != "meta"}
        ev = run.config.evaluation
        assert ev.robust_count == 2 and ev.recheck == 1 and not ev.prune and run.recheck is not None
    with pytest.raises(ModbotError, match=r"worlds must be a YAML file.s path or a mapping, got int 3"):
        modbot.experiment(tmp_path / "x", worlds=3, **options)  # type: ignore[arg-type]


def test_risk_is_the_ranking_the_command_prints(tiny_run: Path) -> None:
    risks = modbot.open_run(tiny_run).risk(top=2, workers=1)
    r = run_main("cells", "--run", tiny_run, "--risk", "--top", "2", "--workers", "1")
    assert r.returncode == 0, r.stderr
    ranked = [line.split()[1] for line in r.stdout.splitlines() if line.strip()[:1].isdigit()]
    assert [f"{x.cell[0]},{x.cell[1]}" for x in risks] == ranked
    assert all(len(x.ratios) == 16 and x.interval[0] <= x.predicted <= x.interval[1] for x in risks)


def test_export_writes_what_the_command_writes(tiny_run: Path, tmp_path: Path) -> None:
    files = modbot.open_run(tiny_run).export(os.fspath(tmp_path / "api"))
    assert run_main("export", tiny_run, "--out", tmp_path / "cli").returncode == 0
    assert [f.read_bytes() for f in files] == [(tmp_path / "cli" / f.name).read_bytes() for f in files]


def test_arguments_of_the_wrong_type_name_their_parameter(tiny_run: Path, tmp_path: Path) -> None:
    for call, words in (
        (lambda: modbot.load_robot(123), "load_robot's path must be a path"),  # type: ignore[arg-type]
        (lambda: modbot.load_robot(None), "load_robot needs the path"),  # type: ignore[arg-type]
        (lambda: modbot.open_run(42), "open_run's path must be a path"),  # type: ignore[arg-type]
        (lambda: modbot.evolve("ea", config=42), "config must be a YAML file's path or a mapping"),  # type: ignore[typeddict-item]
        (lambda: modbot.evolve("ea", out=3.5), "out must be a path"),  # type: ignore[typeddict-item]
        (lambda: modbot.evolve("ea", evaluatons=10), "takes no keyword 'evaluatons'"),  # type: ignore[call-arg]
        (lambda: modbot.evolve("ea", evaluations="10"), "--evaluations must be a whole number"),  # type: ignore[typeddict-item]
    ):
        with pytest.raises(ModbotError, match=words):
            call()
    robot = modbot.open_run(tiny_run).robot(modbot.open_run(tiny_run).best() or (1, 0))
    for kwargs, words in (
        ({"size": "big"}, "size must be \\(width, height\\)"),
        ({"fps": "30"}, "--fps must be a whole number"),
        ({"seconds": "2"}, "seconds must be a number"),
    ):
        with pytest.raises(ModbotError, match=words):
            robot.video(tmp_path / "v.gif", **kwargs)  # type: ignore[arg-type]
    with pytest.raises(ModbotError, match="servo_profile must be a path"):
        robot.evaluate(servo_profile=7)  # type: ignore[arg-type]
    assert not list(tmp_path.iterdir())


def test_a_script_without_a_main_guard_runs_on_the_process_pool(tmp_path: Path) -> None:
    """docs/api.md's snippet pasted at the top of a script: the pool's workers never run the
    script again (they would start a run of their own inside every worker, and die)."""
    cfg = write_config(tmp_path / "c.yaml", evaluations=20)
    script = tmp_path / "walk.py"
    script.write_text(
        textwrap.dedent(
            f"""
            import modbot
            with open("ran.txt", "a") as fh:
                fh.write("ran ")
            run = modbot.evolve("ea", config={str(cfg)!r}, seed=1, out="runs/x", workers=2)
            print(run.status, run.config.evaluations)
            """
        )
    )
    r = subprocess.run([sys.executable, script], cwd=tmp_path, capture_output=True, text=True, timeout=300, check=False)
    assert r.returncode == 0, r.stderr
    assert r.stdout.split() == ["finished", "20"], r.stdout
    assert (tmp_path / "ran.txt").read_text() == "ran ", "a worker ran the script again"
