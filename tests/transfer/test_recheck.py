"""The recheck (`evaluation.recheck`, search/recheck.py): a robust run's best simulated again at
its end in worlds its search never drew, out of the same budget; stored with the run's end,
redone after a kill and after an extension, the same whatever the workers, shown by `show`,
`cells` and the API, and refused where it cannot apply."""

from __future__ import annotations

import json
import sqlite3
from pathlib import Path

import pytest

from helpers import assert_one_line_error, run_main
from helpers.search import evolve_ok, small_worlds, store_contents, write_config
from modbot.config.schema import resolve_config
from modbot.errors import ConfigError, StoreError
from modbot.repertoire import Recheck, RecheckedElite, ranked, recheck_from_dict
from modbot.simulation.evaluate import evaluate
from modbot.storage import RunStore, open_archive


def _run(tmp_path: Path, name: str, *extra: str | Path, evaluations: int = 60, workers: str = "1") -> Path:
    cfg = write_config(tmp_path / "c.yaml", evaluations=evaluations)
    out = tmp_path / name
    argv = (
        "--algorithm",
        "map-elites",
        "--config",
        cfg,
        "--seed",
        "3",
        "--out",
        out,
        "--worlds",
        small_worlds(tmp_path),
    )
    evolve_ok(*argv, "--robust", "2", "--recheck", "2", "--workers", workers, *extra)
    return out


def test_the_config_keeps_the_recheck_only_when_given_and_refuses_what_cannot_apply(tmp_path: Path) -> None:
    worlds = str(small_worlds(tmp_path))
    given = resolve_config("map-elites", {"evaluation": {"worlds": worlds, "recheck": 4}}, new_run=True)
    ev = given.evaluation
    assert (ev.recheck, ev.recheck_elites, ev.recheck_cost) == (4, 20, 80)
    stored = given.to_dict()["evaluation"]
    assert (stored["recheck"], stored["recheck_elites"]) == (4, 20)
    assert resolve_config("map-elites", given.to_dict()).evaluation.recheck_cost == 80  # the stored copy reads back
    plain = resolve_config("map-elites", {"evaluation": {"worlds": worlds}}, new_run=True)
    assert plain.evaluation.recheck == 0 and "recheck" not in plain.to_dict()["evaluation"]  # older stores equal
    assert "its 20 best rechecked in 4 unseen worlds" in ev.worlds_line()
    bad = [
        ({"recheck": 2}, r"'evaluation\.recheck' goes with 'worlds'"),
        ({"worlds": worlds, "recheck_elites": 5}, r"'evaluation\.recheck_elites' goes with 'recheck'"),
        ({"worlds": worlds, "recheck": -1}, r"'evaluation\.recheck' = -1 is out of range"),
        ({"worlds": worlds, "recheck": 2, "recheck_elites": 0}, r"'evaluation\.recheck_elites' = 0 is out of range"),
        ({"worlds": worlds, "recheck": 2.5}, r"'evaluation\.recheck' must be int"),
    ]
    for evaluation, words in bad:
        with pytest.raises(ConfigError, match=words):
            resolve_config("map-elites", {"evaluation": evaluation}, new_run=True)
    with pytest.raises(ConfigError, match="takes 80 simulations of the budget of 80, leaving none for the search"):
        resolve_config("map-elites", {"evaluations": 80, "evaluation": {"worlds": worlds, "recheck": 4}})


def test_the_recheck_worlds_are_the_seeds_own_and_none_the_search_draws(tmp_path: Path) -> None:
    worlds = str(small_worlds(tmp_path))
    config = resolve_config("map-elites", {"evaluation": {"worlds": worlds, "worlds_seed": 7, "recheck": 3}})
    ev = config.evaluation
    again = [w.content() for w in ev.recheck_settings().worlds]
    assert again == [w.content() for w in ev.worlds.draw_recheck(7, 3)] and len(again) == 3
    searched = [w.content() for w in ev.settings().worlds] + [
        w.content() for g in range(5) for w in ev.worlds.draw_generation(7, g, 2)
    ]
    assert not any(w in searched for w in again)
    assert again != [w.content() for w in ev.worlds.draw_recheck(8, 3)]  # another seed, other worlds


def test_a_run_rechecks_its_best_in_unseen_worlds_out_of_its_budget(tmp_path: Path) -> None:
    """The search stops the recheck's cost short of the budget; the recheck is the map's 20 best
    by the search's fitness, each scored exactly as an evaluation in the recheck's worlds, best
    first; the same store with 2 workers; `show`, `cells` and the API say it."""
    import modbot

    run = _run(tmp_path, "run", evaluations=120)
    with RunStore.open(run) as store:
        recheck, config = store.recheck(), resolve_config(store.algorithm, store.config())
        searched = store.generations()[-1]["evaluations"]
    assert recheck is not None and recheck.worlds == 2 and recheck.searched == searched
    assert searched >= 120 - 40 and store_contents(run)["generations"][-2][1] < 120 - 40  # stopped 40 short
    archive = open_archive(run)
    best = archive.filled()[:20]
    assert sorted(e.cell for e in recheck.elites) == sorted(best) and recheck.simulations == 2 * len(best)
    settings = config.evaluation.recheck_settings()
    for e in recheck.elites:
        elite = archive.elite(e.cell)
        assert (e.fitness, e.generation) == (elite.fitness, elite.generation)
        assert e.rechecked == evaluate(elite.genome, settings).fitness
    scores = [e.score for e in recheck.elites]
    assert scores == sorted(scores, reverse=True)
    pool = modbot.evolve(
        "map-elites", config=tmp_path / "c.yaml", evaluations=120, seed=3, out=tmp_path / "pool", workers=2,
        worlds=small_worlds(tmp_path), robust=2, recheck=2, on_info=lambda line: None,
    )  # fmt: skip
    assert store_contents(pool.path) == store_contents(run) and pool.recheck == recheck  # the API, 2 workers
    top = recheck.elites[0]
    shown = run_main("show", run).stdout
    assert f"rechecked  the {len(best)} best in 2 unseen worlds ({2 * len(best)} simulations): " in shown
    assert f"{top.cell[0]},{top.cell[1]} {top.rechecked:.4f} m (search {top.fitness:.4f})" in shown
    listed = run_main("cells", "--run", run, "--sort", "rechecked").stdout.splitlines()
    assert "rechecked (m)" in listed[1] and listed[2].split()[0] == f"{top.cell[0]},{top.cell[1]}"
    assert listed[2].endswith("+ best rechecked") and f"{top.rechecked:.4f}" in listed[2]
    assert modbot.open_run(run).recheck == recheck


def test_a_run_killed_in_its_recheck_rechecks_on_resume_and_an_extension_rechecks_its_new_end(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    import modbot.search.runner as runner

    whole = _run(tmp_path, "whole", evaluations=100)
    real = runner.recheck_best

    def killed(*args: object, **kwargs: object) -> Recheck:
        raise KeyboardInterrupt

    monkeypatch.setattr(runner, "recheck_best", killed)
    cfg = write_config(tmp_path / "c.yaml", evaluations=100)
    argv = ("evolve", "--algorithm", "map-elites", "--config", cfg, "--seed", "3", "--out", tmp_path / "killed")
    argv += ("--worlds", small_worlds(tmp_path), "--robust", "2", "--recheck", "2", "--workers", "1", "--quiet")
    r = run_main(*argv)
    assert r.returncode == 130 and "Traceback" not in r.stderr
    with RunStore.open(tmp_path / "killed") as store:
        assert store.status == "running" and store.recheck() is None  # an interrupt is no stored result
    monkeypatch.setattr(runner, "recheck_best", real)
    assert run_main("evolve", "--resume", "--out", tmp_path / "killed", "--workers", "1", "--quiet").returncode == 0
    assert store_contents(tmp_path / "killed") == store_contents(whole)
    r = run_main("evolve", "--resume", "--out", whole, "--recheck", "3", "--workers", "1", "--quiet")
    assert_one_line_error(r, "rechecks its best in 2 unseen worlds; --recheck cannot change a run being resumed")
    r = run_main("evolve", "--resume", "--out", whole, "--evaluations", "160", "--workers", "1", "--quiet")
    assert r.returncode == 0, r.stderr
    assert store_contents(whole) == store_contents(_run(tmp_path, "longer", evaluations=160))


def test_a_damaged_stored_recheck_is_one_line_and_a_run_without_one_cannot_be_sorted_by_it(tmp_path: Path) -> None:
    run = _run(tmp_path, "run")
    with sqlite3.connect(run / "run.sqlite") as c:
        stored = json.loads(c.execute("SELECT value FROM meta WHERE key = 'recheck'").fetchone()[0])
    assert recheck_from_dict(stored).to_dict() == stored
    for damage in ({**stored, "worlds": 0}, {**stored, "elites": [{"m": 1}]}, [1, 2], {**stored, "searched": "x"}):
        with pytest.raises((ValueError, KeyError, TypeError)):
            recheck_from_dict(damage)
    with sqlite3.connect(run / "run.sqlite") as c:
        c.execute("UPDATE meta SET value = ? WHERE key = 'recheck'", (json.dumps({**stored, "worlds": "four"}),))
    with pytest.raises(StoreError, match="the stored recheck is damaged"), RunStore.open(run) as store:
        store.verify()
    assert_one_line_error(run_main("show", run), "the stored recheck is damaged")
    cfg = write_config(tmp_path / "plain.yaml", evaluations=40)
    plain = tmp_path / "plain"
    evolve_ok("--algorithm", "map-elites", "--config", cfg, "--seed", "3", "--out", plain)
    assert_one_line_error(run_main("cells", "--run", plain, "--sort", "rechecked"), "has no recheck")
    from modbot.analysis.loading import load_runs

    warned: list[str] = []
    runs, skipped = load_runs([run, plain], warn=warned.append)  # the report skips it, saying why
    assert [r.path.parent for r in runs] == [plain] and [s.path.parent for s in skipped] == [run]
    assert len(warned) == 1 and "the stored recheck is damaged" in warned[0]
    assert "rechecked" not in run_main("show", plain).stdout


def test_the_recheck_ranks_invalid_elites_last_and_equal_ones_by_cell() -> None:
    elites = [
        RecheckedElite((2, 3), 0, 0.3, None, "unstable"),
        RecheckedElite((1, 4), 1, 0.2, 0.25),
        RecheckedElite((1, 2), 2, 0.1, 0.25),
        RecheckedElite((3, 1), 0, 0.4, 0.1),
    ]
    order = [e.cell for e in ranked(elites)]
    assert order == [(1, 2), (1, 4), (3, 1), (2, 3)]
    recheck = Recheck(2, 100, ranked(elites))
    assert recheck.best is not None and recheck.best.cell == (1, 2) and recheck.of((9, 9)) is None
    assert "2,3 invalid (0.3000)" in recheck.summary(4) and recheck.summary(1).endswith(", ...")


def test_a_campaign_says_each_runs_recheck_and_the_report_lists_it(tmp_path: Path) -> None:
    """`modbot experiment` prints what each run's recheck ranks first as the run ends, and the
    report's runs table gains a column with it (a run without a recheck shows "-")."""
    from modbot.analysis.loading import load_runs
    from modbot.analysis.tables import runs_table

    cfg = write_config(tmp_path / "c.yaml", evaluations=60)
    out = tmp_path / "campaign"
    argv = ("experiment", "--config", cfg, "--repetitions", "1", "--algorithms", "map-elites", "--seed", "3")
    argv += ("--out", out, "--worlds", small_worlds(tmp_path), "--robust", "2", "--recheck", "2", "--workers", "1")
    r = run_main(*argv, "--quiet")
    assert r.returncode == 0, r.stderr
    (store,) = out.rglob("run.sqlite")
    with RunStore.open(store.parent) as s:
        recheck = s.recheck()
    assert recheck is not None and recheck.best is not None and recheck.best.rechecked is not None
    top = recheck.best
    said = [line for line in r.stdout.splitlines() if ": rechecked " in line]
    assert len(said) == 1 and said[0].startswith("[1/1] ")
    assert f": rechecked {recheck.heading}: {top.cell[0]},{top.cell[1]} {top.rechecked:.4f} m (search " in said[0]
    plain = tmp_path / "plain"
    evolve_ok(
        "--algorithm",
        "map-elites",
        "--config",
        write_config(tmp_path / "p.yaml", evaluations=40),
        "--seed",
        "3",
        "--out",
        plain,
    )
    runs, _ = load_runs([out, plain], warn=lambda line: None)
    table = runs_table(runs)
    assert table.header[-1] == "rechecked best (at the run's end)"
    column = {str(Path(str(row[0])).parent): row[-1] for row in table.rows}
    assert column[str(plain)] == "-"
    assert (
        column[str(store.parent)]
        == f"{top.cell[0]},{top.cell[1]} {top.rechecked:.4f} m (search {top.fitness:.4f}) in 2 worlds"
    )
    assert "rechecked" not in " ".join(runs_table([r for r in runs if r.recheck is None]).header)
