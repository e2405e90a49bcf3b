"""The Latin-hypercube draw of a robust run's worlds: each value's distribution cut into K slices
of equal probability with one world in each, seeded, a new run's default, a stored run's own
draw kept (a config without `sampling` draws independently, as runs before it did), in the
reuse key, and a campaign begun before it refused with the config that finishes it as begun."""

from __future__ import annotations

import json
import math
import statistics
from pathlib import Path

import pytest
from scipy.special import ndtr

from modbot.config.schema import resolve_config
from modbot.errors import ConfigError
from modbot.search.campaign import MANIFEST, check_manifest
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
    """Why a robust run draws so: the worse of its K = 2 worlds (its lower-half fitness) on a key
    that decides a gait varies less from one run's draw to another's."""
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


def test_a_new_robust_run_draws_latin_a_stored_one_keeps_its_own_draw() -> None:
    new = resolve_config("map-elites", {"evaluation": {"worlds": WORLDS, "worlds_seed": 5}}, new_run=True)
    dist = load_world_distribution(WORLDS)
    assert new.evaluation.sampling == "latin" and new.to_dict()["evaluation"]["sampling"] == "latin"
    assert [w.content() for w in new.eval_settings.worlds] == [w.content() for w in dist.draw(5, 2, latin=True)]
    assert "drawn once as a Latin hypercube" in new.evaluation.worlds_line()
    stored = new.to_dict()
    del stored["evaluation"]["sampling"]  # a run stored before the Latin draw
    before = resolve_config("map-elites", stored)
    assert before.evaluation.sampling == "independent" and "sampling" not in before.to_dict()["evaluation"]
    assert [w.content() for w in before.eval_settings.worlds] == [w.content() for w in dist.draw(5, 2)]
    assert canonical_settings(before.eval_settings) != canonical_settings(new.eval_settings)  # other worlds, other key
    assert "Latin" not in before.evaluation.worlds_line()
    chosen = resolve_config(
        "ea", {"evaluation": {"worlds": WORLDS, "worlds_seed": 5, "sampling": "independent"}}, new_run=True
    )
    assert not chosen.evaluation.latin and "sampling" not in chosen.to_dict()["evaluation"]
    recheck = resolve_config(
        "map-elites", {"evaluation": {"worlds": WORLDS, "worlds_seed": 5, "recheck": 3}}, new_run=True
    )
    drawn = recheck.evaluation.recheck_settings().worlds
    assert [w.content() for w in drawn] == [w.content() for w in dist.draw_recheck(5, 3, latin=True)]
    redraw = resolve_config("ea", {"evaluation": {"worlds": WORLDS, "worlds_seed": 5, "redraw": True}}, new_run=True)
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


@pytest.mark.parametrize("also", [(), ("prune",)])
def test_a_campaign_begun_before_the_latin_draw_is_refused_with_the_config_that_goes_on(
    tmp_path: Path, also: tuple[str, ...]
) -> None:
    now = resolve_config("map-elites", {"evaluation": {"worlds": WORLDS}}, new_run=True).to_dict()
    manifest = {"kind": "experiment", "configs": {"map-elites": now}}
    lacked = ("sampling", *also)
    begun = {**now, "evaluation": {k: v for k, v in now["evaluation"].items() if k not in lacked}}
    (tmp_path / MANIFEST).write_text(json.dumps({**manifest, "configs": {"map-elites": begun}}))
    with pytest.raises(ConfigError) as err:
        check_manifest(tmp_path, manifest)
    words = str(err.value)
    assert "holds a campaign started before " in words and "\n" not in words
    assert "the worlds were drawn as a Latin hypercube" in words
    assert "sampling: independent" in words and ("prune: false" in words) == bool(also)
    given = {"worlds": WORLDS, "sampling": "independent", **({"prune": False} if also else {})}
    goes_on = resolve_config("map-elites", {"evaluation": given}, new_run=True).to_dict()
    check_manifest(tmp_path, {"kind": "experiment", "configs": {"map-elites": goes_on}})  # as it began
