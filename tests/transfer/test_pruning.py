"""Pruning (`evaluation.prune`, search/pruning.py): a robust MAP-Elites robot that cannot beat its
cell's elite is not simulated in its other worlds. The bound it rests on holds for every draw;
the pruned run is the unpruned run generation by generation, with fewer simulations, the same
whatever the workers and after an extension; and it is refused where it would not be exact."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from helpers import assert_one_line_error, run_main
from helpers.search import experiment_stores, small_worlds, store_contents, write_config
from modbot.config.schema import resolve_config
from modbot.errors import ConfigError
from modbot.search.pruning import PRUNED, counted_worlds, upper_bound
from modbot.simulation.robust import combine
from modbot.storage import RunStore


def _evolve(tmp_path: Path, name: str, *extra: str | Path, **config: object) -> tuple[Path, str]:
    cfg = write_config(tmp_path / f"{name}.yaml", **{"evaluations": 2000, "max_generations": 7, **config})
    out = tmp_path / name
    argv = ("evolve", "--algorithm", "map-elites", "--config", cfg, "--seed", "3", "--out", out)
    r = run_main(*argv, "--worlds", small_worlds(tmp_path), "--workers", "1", "--quiet", *extra)
    assert r.returncode == 0, r.stderr
    return out, r.stdout + r.stderr


def test_the_bound_from_some_worlds_is_never_below_the_statistic_of_all() -> None:
    rng = np.random.default_rng(5)
    for _ in range(400):
        k = int(rng.integers(1, 8))
        d = rng.uniform(0.0, 0.5, k) * (rng.random(k) > 0.2)  # some worlds invalid: 0 m
        for statistic in ("lower-half", "worst"):
            h = counted_worlds(k, statistic)
            for seen in range(h, k + 1):
                subset = rng.permutation(d)[:seen]
                assert combine(d, statistic) <= upper_bound(subset, h) + 1e-15
            assert upper_bound(d, h) == pytest.approx(combine(d, statistic))  # all K: the statistic itself
    assert counted_worlds(2, "lower-half") == 1 and counted_worlds(5, "lower-half") == 3
    assert counted_worlds(4, "worst") == 1


@pytest.mark.parametrize(("k", "statistic"), [(2, "lower-half"), (3, "worst")])
def test_a_pruned_run_is_the_unpruned_run_with_fewer_simulations(tmp_path: Path, k: int, statistic: str) -> None:
    """Generation by generation the same children, the same map; each pruned child's stored
    fitness is at least what the whole evaluation gave it; fewer simulations spent."""
    evaluation = {"warmup": 0.2, "duration": 0.5, "statistic": statistic, "robust": k}
    full, _ = _evolve(tmp_path, "full", "--no-prune", evaluation=evaluation)
    pruned, said = _evolve(tmp_path, "pruned", evaluation=evaluation)  # a new run prunes by default
    assert "a robot that cannot beat its cell's elite is not simulated in more worlds" in said
    a, b = store_contents(full), store_contents(pruned)
    for table in ("elites", "population"):
        assert a[table] == b[table]
    assert [g[0] for g in a["generations"]] == [g[0] for g in b["generations"]] == list(range(7))
    spent = [(g[1], h[1]) for g, h in zip(a["generations"], b["generations"])]
    assert all(p <= f for f, p in spent) and spent[-1][1] < spent[-1][0]
    whole = {(g, i): f for g, i, f, _, _ in a["evaluations"]}
    bounds = {(g, i): f for g, i, f, _, _ in b["evaluations"]}
    assert whole.keys() == bounds.keys()
    for key, f in whole.items():  # invalid in every world: None, or 0 m if pruned after its first
        assert bounds[key] in (None, 0.0) if f is None else bounds[key] is not None and bounds[key] >= f - 1e-12
    reasons = [row[-1] for row in b["results"] if row[-1].startswith(PRUNED)]
    assert reasons and all(f"of {k} worlds: at most " in r and "not above its cell's elite" in r for r in reasons)
    assert not any(row[-1].startswith(PRUNED) for row in a["results"])
    if k == 2:  # the API on 2 workers makes the same store
        import modbot

        cfg = tmp_path / "pruned.yaml"
        two = modbot.evolve(
            "map-elites", config=cfg, seed=3, out=tmp_path / "two", workers=2, worlds=small_worlds(tmp_path),
            prune=True, on_info=lambda line: None,
        )  # fmt: skip
        assert store_contents(two.path) == b


def test_an_extended_pruned_run_equals_one_started_with_the_larger_budget(tmp_path: Path) -> None:
    evaluation = {"warmup": 0.2, "duration": 0.5}
    short, _ = _evolve(tmp_path, "short", "--prune", evaluation=evaluation, evaluations=90, max_generations=None)
    longer, _ = _evolve(tmp_path, "longer", "--prune", evaluation=evaluation, evaluations=150, max_generations=None)
    r = run_main("evolve", "--resume", "--out", short, "--evaluations", "150", "--workers", "1", "--quiet")
    assert r.returncode == 0, r.stderr
    assert store_contents(short) == store_contents(longer)
    r = run_main("evolve", "--resume", "--out", short, "--evaluations", "200", "--workers", "1", "--quiet", "--prune")
    assert r.returncode == 0, r.stderr  # the same pruning as stored: fine
    r = run_main("evolve", "--resume", "--out", short, "--workers", "1", "--quiet", "--no-prune")
    assert_one_line_error(r, "was started with pruning; --no-prune cannot change a run being resumed")
    plain, _ = _evolve(tmp_path, "plain", "--no-prune", evaluation=evaluation, evaluations=60, max_generations=None)
    r = run_main("evolve", "--resume", "--out", plain, "--evaluations", "90", "--workers", "1", "--quiet", "--prune")
    assert_one_line_error(r, "was started without pruning; --prune cannot change a run being resumed")


def test_pruning_is_refused_where_it_would_change_the_run(tmp_path: Path) -> None:
    worlds = str(small_worlds(tmp_path))
    on = resolve_config("map-elites", {"evaluation": {"worlds": worlds}}, new_run=True)
    assert on.evaluation.prune and on.to_dict()["evaluation"]["prune"] is True  # a new run prunes
    stored = resolve_config("map-elites", {"evaluation": {"worlds": worlds}})
    assert not stored.evaluation.prune and "prune" not in stored.to_dict()["evaluation"]  # older stores: none
    for algorithm, evaluation in (
        ("map-elites", {"worlds": worlds, "prune": False}),
        ("map-elites", {"worlds": worlds, "statistic": "mean"}),  # no bound: not pruned, no error
        ("nsga2", {"worlds": worlds}),
        ("map-elites", {}),
    ):
        assert not resolve_config(algorithm, {"evaluation": evaluation}, new_run=True).evaluation.prune
    bad = [
        ("map-elites", {"prune": True}, r"'evaluation\.prune' goes with 'worlds'"),
        ("map-elites", {"worlds": worlds, "prune": "yes"}, r"'evaluation\.prune' must be"),
        ("map-elites", {"worlds": worlds, "prune": True, "statistic": "mean"}, "map-elites under mean"),
        ("nsga2", {"worlds": worlds, "prune": True}, "nsga2 under lower-half"),
    ]
    for algorithm, evaluation, words in bad:
        with pytest.raises(ConfigError, match=words):
            resolve_config(algorithm, {"evaluation": evaluation}, new_run=True)
    cfg = write_config(tmp_path / "c.yaml")
    argv = ("evolve", "--algorithm", "ea", "--config", cfg, "--out", tmp_path / "ea", "--worlds", worlds, "--prune")
    assert_one_line_error(run_main(*argv, "--quiet"), "'evaluation.prune' applies to MAP-Elites")
    runs, _ = experiment_stores(cfg, tmp_path / "campaign", "--worlds", worlds)
    pruning = {}
    for run in runs:
        with RunStore.open(run, readonly=True) as store:
            pruning[store.algorithm] = store.config()["evaluation"].get("prune", False)
    assert pruning == {"ea": False, "map-elites": True}  # a campaign prunes its MAP-Elites runs alone
    import modbot

    with pytest.raises(ConfigError, match="--prune must be True or False"):
        modbot.evolve("map-elites", config=cfg, out=tmp_path / "x", worlds=worlds, prune="yes")  # type: ignore[arg-type]


def test_a_campaign_begun_before_pruning_is_refused_with_the_config_that_goes_on(tmp_path: Path) -> None:
    import json

    from modbot.search.campaign import MANIFEST, check_manifest

    worlds = str(small_worlds(tmp_path))
    config = resolve_config("map-elites", {"evaluation": {"worlds": worlds}}, new_run=True).to_dict()
    manifest = {"kind": "experiment", "configs": {"map-elites": config}}
    older = {**config, "evaluation": {k: v for k, v in config["evaluation"].items() if k != "prune"}}
    (tmp_path / MANIFEST).write_text(json.dumps({**manifest, "configs": {"map-elites": older}}))
    with pytest.raises(ConfigError, match=r"started before pruning .*'evaluation: \{prune: false\}'"):
        check_manifest(tmp_path, manifest)
    goes_on = resolve_config("map-elites", {"evaluation": {"worlds": worlds, "prune": False}}, new_run=True)
    check_manifest(tmp_path, {**manifest, "configs": {"map-elites": goes_on.to_dict()}})  # as it began
