"""Results are reused, never re-simulated: canonical keys, the cache across resume, the
budget of simulations, max_generations, the stall rule and per-evaluation progress."""

from __future__ import annotations

import dataclasses
import sqlite3
from pathlib import Path

import numpy as np
import pytest

from helpers import assert_one_line_error, run_main
from helpers.search import store_contents, write_config
from modbot.config import resolve_config
from modbot.config.schema import RunConfig
from modbot.errors import ConfigError
from modbot.genome import Genome, rect, servo
from modbot.genome.operators import random_genome
from modbot.search.evaluators import LocalPoolEvaluator, SerialEvaluator
from modbot.search.reuse import ResultCache, canonical_genome, result_key
from modbot.search.runner import STALL_GENERATIONS, EvaluationProgress, EvolutionRun, Progress
from modbot.simulation.evaluate import EvalSettings, evaluate
from modbot.simulation.physics import default_physics
from modbot.simulation.servo import shipped_servo
from modbot.storage import FINISHED, STALLED, RunStore

FAST = {"evaluation": {"warmup": 0.1, "duration": 0.3}, "initial_population": 20, "batch_size": 20}


def _config(algorithm: str, **over: object) -> RunConfig:
    return resolve_config(algorithm, {**FAST, "evaluations": 200, **over})


def _run(path: Path, config: RunConfig, seed: int, **kw: bool) -> tuple[RunStore, EvolutionRun]:
    store = RunStore.create(path, algorithm=config.algorithm, seed=seed, config=config.to_dict())
    return store, EvolutionRun(config, seed, store, **kw)


# ---- keys ------------------------------------------------------------------------------
def _walker(phase: float = 0.0, order: tuple[str, str] = ("+x", "-x")) -> Genome:
    legs = {
        "+x": servo((1.2, 1.5, phase, 0.0), orientation=1, **{"+x": rect()}),
        "-x": servo((1.2, 1.5, 1.57, 0.0), orientation=1, **{"+x": rect()}),
    }
    return Genome(rect(**{k: legs[k] for k in order}))


def test_the_key_is_the_canonical_form_not_the_object() -> None:
    settings = EvalSettings(0.1, 0.3)
    text = ResultCache(settings)._settings_text
    a, b = _walker(), _walker(order=("-x", "+x"))  # same robot, children inserted the other way
    assert a is not b and canonical_genome(a) == canonical_genome(b)
    assert result_key(a, text) == result_key(b, text) == result_key(a.copy(), text)
    assert canonical_genome(a).startswith('{"format":"modbot-genome","robot":{"children":{"+x":')
    assert '"phase":0.0' in canonical_genome(a)


def test_the_key_sees_every_bit_of_a_parameter_and_the_settings() -> None:
    text = ResultCache(EvalSettings(0.1, 0.3))._settings_text
    nudged = _walker(phase=np.nextafter(0.0, 1.0))
    assert result_key(nudged, text) != result_key(_walker(), text)
    longer = ResultCache(EvalSettings(0.1, 0.4))._settings_text
    explicit = ResultCache(EvalSettings(0.1, 0.3, default_physics()))._settings_text
    assert text == explicit and result_key(_walker(), longer) != result_key(_walker(), text)
    cfg = resolve_config("ea", {"evaluation": {"timestep": 0.0025}})
    assert (
        ResultCache(cfg.eval_settings)._settings_text != ResultCache(resolve_config("ea").eval_settings)._settings_text
    )


def test_a_calibrated_servo_is_part_of_the_key_and_the_shipped_one_keeps_the_old_keys() -> None:
    plain = ResultCache(EvalSettings(0.1, 0.3))._settings_text
    shipped = ResultCache(EvalSettings(0.1, 0.3, servo=shipped_servo()))._settings_text
    slower = ResultCache(EvalSettings(0.1, 0.3, servo=dataclasses.replace(shipped_servo(), delay=0.02)))._settings_text
    assert '"servo"' not in plain  # as before servo profiles: stored keys of older runs still match
    assert len({plain, shipped, slower}) == 3
    assert result_key(_walker(), slower) != result_key(_walker(), shipped)


def test_twins_in_one_batch_are_simulated_once_and_known_robots_not_at_all() -> None:
    cache = ResultCache(EvalSettings(0.1, 0.3))
    a, b = _walker(), Genome(rect())
    plan = cache.plan([a, b, a.copy(), b])
    assert plan.simulate == [0, 1] and plan.reused == 2
    results = [evaluate(a, EvalSettings(0.1, 0.3)), evaluate(b, EvalSettings(0.1, 0.3))]
    rows = cache.complete(plan, results, gen=0)
    assert [r.key for r in rows] == [plan.keys[0], plan.keys[1]] and len(cache) == 2
    assert cache.results(plan, results) == [results[0], results[1], results[0], results[1]]
    again = cache.plan([_walker(order=("-x", "+x"))])
    assert again.simulate == [] and again.reused == 1


# ---- runs ------------------------------------------------------------------------------
def _children_tables(path: Path) -> dict[str, list]:
    """What must not depend on whether results were reused (counts and the cache aside)."""
    c = store_contents(path)
    gens = [row[:1] + row[2:9] for row in c["generations"]]  # all but evaluations, simulated, reused
    return {"generations": gens, **{k: c[k] for k in ("evaluations", "population", "elites")}}


@pytest.mark.parametrize("algorithm", ["ea", "nsga2", "map-elites"])
def test_reuse_changes_what_is_simulated_not_the_run(tmp_path: Path, algorithm: str) -> None:
    cfg = _config(algorithm)
    sims = {}
    for name, reuse in (("every", False), ("reuse", True)):
        store, run = _run(tmp_path / name, cfg, 4, reuse=reuse)
        with store:
            for _ in range(6):
                run.step(SerialEvaluator())
            sims[name] = (run.evaluations, run.children, run.reused)
    assert _children_tables(tmp_path / "every") == _children_tables(tmp_path / "reuse")
    assert sims["every"][:2] == (120, 120)
    simulated, children, reused = sims["reuse"]
    assert children == 120 and simulated + reused == 120 and reused > 0  # clones exist at these rates
    with RunStore.open(tmp_path / "reuse") as store:
        keys = [r.key for r in store.results()]
        assert len(keys) == len(set(keys)) == simulated == int(store.generation_arrays().simulated.sum())


def test_a_resumed_run_rebuilds_its_cache_and_ends_as_an_uninterrupted_one(tmp_path: Path) -> None:
    cfg = _config("ea")
    store, run = _run(tmp_path / "whole", cfg, 8)
    with store:
        run.run(SerialEvaluator())
    store, run = _run(tmp_path / "parts", cfg, 8)
    with store:
        for _ in range(3):
            run.step(SerialEvaluator())
        before = run.evaluations
    with RunStore.open(tmp_path / "parts", readonly=False) as store:
        resumed = EvolutionRun(cfg, 8, store)
        assert resumed.resumed_from == 2 and len(resumed.cache) == before == len(store.results())
        resumed.run(SerialEvaluator())
    assert store_contents(tmp_path / "parts") == store_contents(tmp_path / "whole")


def test_the_budget_counts_simulations_and_the_last_batch_may_overshoot(tmp_path: Path) -> None:
    cfg = _config("map-elites", initial_population=30)
    store, run = _run(tmp_path / "r", cfg, 2)
    with store:
        summary = run.run(SerialEvaluator())
        g = store.generation_arrays()
        assert store.status == FINISHED and store.stop_reason is None
    assert summary.evaluations == int(g.evaluations[-1]) == int(g.simulated.sum())
    assert g.evaluations[-2] < 200 <= g.evaluations[-1] < 200 + g.batch[-1]
    assert g.batch[0] == 30 and (g.batch[1:] == 20).all()
    assert summary.children == int(g.batch.sum()) and summary.reused == int(g.reused.sum())


def test_max_generations_caps_a_run_and_says_so(tmp_path: Path) -> None:
    cfg = _config("nsga2", max_generations=3, evaluations=10_000)
    assert cfg.to_dict()["max_generations"] == 3 and "max_generations" not in _config("nsga2").to_dict()
    store, run = _run(tmp_path / "r", cfg, 1)
    with store:
        summary = run.run(SerialEvaluator())
        assert store.status == FINISHED and len(store.generations()) == 3
        assert store.stop_reason == f"reached max_generations (3) after {summary.evaluations} of 10000 evaluations"
    assert summary.stop_reason == store.stop_reason


@pytest.mark.parametrize(
    "value, problem",
    [(0, "'max_generations' = 0 is out of range"), (2.5, "'max_generations' must be int"), ("x", "must be int")],
)
def test_max_generations_is_validated(value: object, problem: str) -> None:
    with pytest.raises(ConfigError, match=problem):
        resolve_config("ea", {"max_generations": value})
    assert resolve_config("ea", {"max_generations": None}).max_generations is None


def test_a_run_without_variation_stalls_instead_of_looping(tmp_path: Path) -> None:
    cfg = _config("ea", crossover=0, morphological_mutation=0, controller_mutation=0)
    store, run = _run(tmp_path / "r", cfg, 3)
    with store:
        summary = run.run(SerialEvaluator())
        g = store.generation_arrays()
        assert store.status == STALLED and summary.status == STALLED
    assert len(g) == 1 + STALL_GENERATIONS and (g.simulated[1:] == 0).all() and g.simulated[0] > 0
    assert summary.evaluations == g.simulated[0] < 200
    assert "no new robot in 10 generations in a row" in str(summary.stop_reason)
    assert "crossover, morphological and controller mutation are all 0" in str(summary.stop_reason)


def test_a_stalled_run_is_one_line_from_the_cli_and_on_resume(tmp_path: Path) -> None:
    cfg = write_config(tmp_path / "c.yaml", crossover=0, morphological_mutation=0, controller_mutation=0)
    out = tmp_path / "run"
    r = run_main(
        "evolve", "--algorithm", "map-elites", "--config", cfg, "--seed", "1", "--out", out, "--quiet", "--workers", "1"
    )
    started, error = r.stderr.splitlines()  # the line saying what runs, then the one error
    assert r.returncode == 2 and started.startswith("map-elites: seed 1, 60 evaluations")
    line = assert_one_line_error(error, "no new robot in 10 generations", f"the run is kept in {out}")
    assert "modbot show" in r.stdout  # the summary is printed before the error
    with RunStore.open(out) as store:
        assert store.status == STALLED and store.stop_reason is not None and store.stop_reason in line
    r = run_main("evolve", "--resume", "--out", out, "--evaluations", "500")
    assert_one_line_error(r, "stopped without spending its budget", "no new robot")


# ---- progress --------------------------------------------------------------------------
def test_evaluators_report_every_completion_and_keep_batch_order() -> None:
    rng = np.random.default_rng(3)
    batch = [random_genome(rng) for _ in range(24)]
    settings = EvalSettings(0.1, 0.2)
    reference = [evaluate(g, settings) for g in batch]
    for evaluator in (SerialEvaluator(), LocalPoolEvaluator(2)):
        counts: list[int] = []
        with evaluator:
            assert evaluator.evaluate(batch, settings, counts.append) == reference
            assert evaluator.evaluate([], settings, counts.append) == []
        assert sum(counts) == 24 and all(c > 0 for c in counts)


def test_progress_moves_per_evaluation_and_per_generation(tmp_path: Path) -> None:
    cfg = _config("map-elites", initial_population=40, evaluations=80)
    store, run = _run(tmp_path / "r", cfg, 6)
    evals: list[EvaluationProgress] = []
    gens: list[Progress] = []
    with store:
        run.run(SerialEvaluator(), gens.append, on_evaluation=evals.append)
        g = store.generation_arrays()
    assert [p.gen for p in gens] == g.gen.tolist()
    assert [(p.evaluations, p.simulated, p.reused) for p in gens] == list(
        zip(g.evaluations.tolist(), g.simulated.tolist(), g.reused.tolist())
    )
    # the first generation (the initial batch) reports each of its simulations as it finishes
    first = [p for p in evals if p.gen == 0]
    assert [p.done for p in first] == list(range(1, int(g.simulated[0]) + 1))
    assert all(p.simulating == g.simulated[0] and p.budget == 80 for p in first)
    assert [p.evaluations for p in evals] == list(range(1, int(g.evaluations[-1]) + 1))


def test_the_results_table_is_written_with_its_generation(tmp_path: Path) -> None:
    """A kill between generations can never leave results without their generation."""
    cfg = _config("ea")
    store, run = _run(tmp_path / "r", cfg, 5)
    with store:
        run.step(SerialEvaluator())
        run.step(SerialEvaluator())
    c = sqlite3.connect(tmp_path / "r" / "run.sqlite")
    per_gen = dict(c.execute("SELECT gen, COUNT(*) FROM results GROUP BY gen").fetchall())
    simulated = dict(c.execute("SELECT gen, simulated FROM generations").fetchall())
    c.close()
    assert per_gen == {g: n for g, n in simulated.items() if n}
