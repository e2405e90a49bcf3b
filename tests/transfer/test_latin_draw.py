"""The Latin-hypercube draw of a robust run's worlds (`sampling: latin`): each value's
distribution cut into K slices of equal probability with one world in each, seeded, stored with
the run and in the reuse key; a config without the key draws each world on its own (the
default, and every run stored before the key)."""

from __future__ import annotations

import math
import statistics
from pathlib import Path

import numpy as np
import pytest
from scipy.special import ndtr

from helpers import run_main
from helpers.search import TINY, evolve_ok, small_worlds, store_contents, write_config
from modbot.config.schema import resolve_config
from modbot.errors import ConfigError
from modbot.search.reuse import canonical_settings
from modbot.simulation.world import World, parse_world
from modbot.simulation.world_distribution import TRUNCATE_SD, Spread, load_world_distribution, parse_world_distribution

DIST = {
    "floor": {"friction_scale": {"range": [0.6, 1.4]}},
    "mass": {"scale": {"lognormal": [1.0, 0.08]}},
    "servo": {"scale": {"stall_torque": {"range": [0.75, 1.0]}, "no_load_speed": {"normal": [0.9, 0.05]}}},
}
WORLDS = str(Path(__file__).resolve().parents[2] / "sim_models" / "worlds" / "bench-spread.yaml")


def _share(spread: Spread, value: float) -> float:
    """The share of the spread's draws below `value` (the inverse of Spread.quantile)."""
    if spread.kind == "range":
        return (value - spread.a) / (spread.b - spread.a)
    z = (value - spread.a) / spread.b if spread.kind == "normal" else math.log(value / spread.a) / spread.b
    lo, hi = ndtr(-TRUNCATE_SD), ndtr(TRUNCATE_SD)
    return float((ndtr(z) - lo) / (hi - lo))


def _values(world: World, base_friction: float) -> list[float]:
    """A world of DIST's values, in the order of its spreads (their paths sorted)."""
    scale = world.servo_scale
    return [world.floor_friction[0] / base_friction, world.mass_scale, scale["no_load_speed"], scale["stall_torque"]]


@pytest.mark.parametrize("k", [1, 2, 5])
def test_k_latin_worlds_put_one_world_in_each_slice_of_every_value(k: int) -> None:
    dist = parse_world_distribution(DIST, "d.yaml")
    base = parse_world({"floor": {"friction_scale": 1.0}}, "w.yaml").floor_friction[0]
    assert dist.varied() == [
        "floor.friction_scale",
        "mass.scale",
        "servo.scale.no_load_speed",
        "servo.scale.stall_torque",
    ]
    for seed in range(20):
        rows = [_values(w, base) for w in dist.draw(seed, k, latin=True)]
        for j, (_, spread) in enumerate(dist.spreads):
            values = [r[j] for r in rows]
            slices = sorted(int(_share(spread, v) * k) for v in values)
            assert slices == list(range(k)), (seed, spread, values)
    again = [w.content() for w in dist.draw(3, 4, latin=True)]
    assert again == [w.content() for w in dist.draw(3, 4, latin=True)]  # seeded: wherever, whenever
    assert again != [w.content() for w in dist.draw(4, 4, latin=True)]
    assert again != [w.content() for w in dist.draw(3, 4)]  # not the independent draw
    labels = [w.source for w in dist.draw(3, 2, latin=True)]
    assert labels == ["d.yaml (draw 1 of seed 3)", "d.yaml (draw 2 of seed 3)"]


def test_the_quantile_inverts_each_kind_and_spans_its_truncation() -> None:
    for spread in (Spread("range", 0.6, 1.4), Spread("normal", 0.9, 0.05), Spread("lognormal", 1.0, 0.08)):
        assert spread.quantile(0.0) == pytest.approx(spread.low) and spread.quantile(1.0) == pytest.approx(spread.high)
        assert spread.quantile(0.5) == pytest.approx(spread.centre)
        for u in (0.1, 0.37, 0.9):
            assert _share(spread, spread.quantile(u)) == pytest.approx(u)


def test_two_latin_worlds_vary_less_from_seed_to_seed_than_two_independent_ones() -> None:
    """What the Latin draw is for: the worse of a run's K = 2 worlds (its lower-half fitness) on
    a key that decides a gait varies less from one run's draw to another's, and on one key it
    estimates the mean of that key's worse half (the lower half's own meaning), where two
    independent worlds' worse lies between that and the median."""
    dist = load_world_distribution(WORLDS)

    def worse(latin: bool) -> list[float]:
        worst = []
        for seed in range(300):
            ws = dist.draw(seed, 2, latin=latin)
            worst.append(min(w.floor_friction[0] * w.servo_scale["stall_torque"] for w in ws))
        return worst

    independent, latin = worse(False), worse(True)
    assert statistics.stdev(latin) < 0.85 * statistics.stdev(independent)
    both_low = sum(
        1 for seed in range(300) if all(w.servo_scale["stall_torque"] < 0.85 for w in dist.draw(seed, 2, latin=True))
    )
    assert both_low == 0  # one of the two is always in the stronger half
    weaker = {
        lat: [min(w.servo_scale["stall_torque"] for w in dist.draw(s, 2, latin=lat)) for s in range(300)]
        for lat in (False, True)
    }
    assert statistics.mean(weaker[True]) == pytest.approx(0.775, abs=0.01)  # the mean of 0.7..0.85
    assert statistics.mean(weaker[False]) == pytest.approx(0.8, abs=0.01)  # E[min of two in 0.7..1.0]


def test_a_run_that_asks_draws_latin_and_keeps_it_others_draw_each_world_on_its_own() -> None:
    dist = load_world_distribution(WORLDS)
    given = {"worlds": WORLDS, "worlds_seed": 5}
    plain = resolve_config("map-elites", {"evaluation": given}, new_run=True)
    assert plain.evaluation.sampling == "independent" and "sampling" not in plain.to_dict()["evaluation"]
    assert [w.content() for w in plain.eval_settings.worlds] == [w.content() for w in dist.draw(5, 2)]
    assert "Latin" not in plain.evaluation.worlds_line()
    latin = resolve_config("map-elites", {"evaluation": {**given, "sampling": "latin"}}, new_run=True)
    stored = latin.to_dict()
    assert latin.evaluation.latin and stored["evaluation"]["sampling"] == "latin"
    assert [w.content() for w in latin.eval_settings.worlds] == [w.content() for w in dist.draw(5, 2, latin=True)]
    assert "drawn once as a Latin hypercube" in latin.evaluation.worlds_line()
    again = resolve_config("map-elites", stored)  # resumed from its store: the same worlds
    assert [w.content() for w in again.eval_settings.worlds] == [w.content() for w in latin.eval_settings.worlds]
    assert canonical_settings(plain.eval_settings) != canonical_settings(latin.eval_settings)  # other worlds, other key
    recheck = resolve_config(
        "map-elites", {"evaluation": {**given, "sampling": "latin", "recheck": 3}}, new_run=True
    ).evaluation.recheck_settings()
    assert [w.content() for w in recheck.worlds] == [w.content() for w in dist.draw_recheck(5, 3, latin=True)]
    redraw = resolve_config("ea", {"evaluation": {**given, "sampling": "latin", "redraw": True}}, new_run=True)
    generation = redraw.evaluation.settings(4).worlds
    assert [w.content() for w in generation] == [w.content() for w in dist.draw_generation(5, 4, 2, latin=True)]


@pytest.mark.parametrize(
    ("evaluation", "words"),
    [
        ({"worlds": WORLDS, "sampling": "sobol"}, "'evaluation.sampling' must be one of"),
        ({"sampling": "latin"}, "'evaluation.sampling' goes with 'worlds'"),
    ],
)
def test_a_bad_sampling_is_one_line(evaluation: dict[str, object], words: str) -> None:
    with pytest.raises(ConfigError) as err:
        resolve_config("map-elites", {"evaluation": evaluation}, new_run=True)
    assert words in str(err.value) and "\n" not in str(err.value)


def test_a_latin_run_says_so_stores_it_and_is_the_same_on_two_workers(tmp_path: Path) -> None:
    worlds = small_worlds(tmp_path)
    cfg = write_config(tmp_path / "c.yaml", evaluations=40, evaluation={**TINY["evaluation"], "sampling": "latin"})
    common = ("--algorithm", "map-elites", "--config", cfg, "--seed", "4", "--worlds", worlds, "--robust", "2")
    said = evolve_ok(*common, "--out", tmp_path / "run")
    assert "2 worlds a robot (drawn once as a Latin hypercube, with seed 4)" in said
    contents = store_contents(tmp_path / "run")
    again = run_main("evolve", "--quiet", *common, "--out", tmp_path / "again", "--workers", "2")
    assert again.returncode == 0, again.stderr
    assert store_contents(tmp_path / "again") == contents
    shown = run_main("show", tmp_path / "run")
    assert "(2 worlds a robot, as a Latin hypercube; docs/transfer.md)" in shown.stdout
    plain = run_main("show", tmp_path / "again").stdout.replace(str(tmp_path / "again"), str(tmp_path / "run"))
    assert plain == shown.stdout


def test_the_independent_draw_is_the_draw_of_releases_before_to_the_bit() -> None:
    """A stored run redraws its worlds on resume: a normal or log-normal value is the truncated
    normal draw it always was (one uniform in the truncation's share, through the inverse CDF)."""
    from scipy.special import ndtri

    lo, hi = ndtr(-TRUNCATE_SD), ndtr(TRUNCATE_SD)
    for spread in (Spread("normal", 0.9, 0.05), Spread("lognormal", 1.0, 0.08)):
        ours, before = np.random.default_rng(11), np.random.default_rng(11)
        for _ in range(2000):
            z = float(ndtri(before.uniform(lo, hi)))
            then = spread.a + spread.b * z if spread.kind == "normal" else spread.a * math.exp(spread.b * z)
            assert spread.sample(ours) == then
