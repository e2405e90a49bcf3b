"""World distributions (issue 31, item 1): parsing and seeded draws, the same K worlds for every
robot of a run whatever the workers (or, with `redraw`, of a generation, K others every
generation), the fitness their statistic, the reuse key and the stored
run keep them, a resume with another distribution is refused; and the bench's thermal
protection in the evaluation (item 3): a gait it stops scores its distance at the stop."""

from __future__ import annotations

import dataclasses
import math
import re
from pathlib import Path

import numpy as np
import pytest
import yaml

from helpers import assert_one_line_error, run_main
from helpers.search import TINY, evolve_ok, experiment_stores, store_contents, write_config
from modbot.config.schema import resolve_config
from modbot.errors import ConfigError
from modbot.genome.tree import Genome, rect, servo
from modbot.hardware.thermal import ThermalModel, ThermalProtection
from modbot.search.evaluators import LocalPoolEvaluator, SerialEvaluator
from modbot.search.reuse import canonical_settings
from modbot.simulation.evaluate import EvalSettings, evaluate, root_trajectory
from modbot.simulation.protection import BenchProtection
from modbot.simulation.robust import combine
from modbot.simulation.world import WorldError
from modbot.simulation.world_distribution import load_world_distribution, parse_world_distribution
from modbot.storage import RunStore

DIST = {
    "floor": {"friction_scale": {"range": [0.6, 1.4]}},
    "mass": {"scale": {"lognormal": [1.0, 0.08]}},
    "servo": {
        "scale": {"stall_torque": {"range": [0.75, 1.0]}, "no_load_speed": {"normal": [0.9, 0.05]}},
        "actuator": {"delay": {"range": [0.0, 0.025]}},
        "backlash": {"range": [0.0, 0.03]},
        "deadband": {"range": [0.0, 0.006]},
    },
}
SHORT = EvalSettings(warmup=0.3, duration=1.2)


def walker() -> Genome:
    legs = {"+x": servo((0.8, 2.0, 0.0, 0.1), 1, **{"+x": rect()}), "-x": servo((0.8, 2.0, 1.5, 0.0), 1)}
    return Genome(rect(0, **legs))


def test_a_distribution_is_parsed_centred_and_drawn_from_its_seed() -> None:
    dist = parse_world_distribution(DIST, "d.yaml")
    assert dist.varied() == [
        "floor.friction_scale",
        "mass.scale",
        "servo.actuator.delay",
        "servo.backlash",
        "servo.deadband",
        "servo.scale.no_load_speed",
        "servo.scale.stall_torque",
    ]
    centre = dist.centre()
    assert centre.mass_scale == 1.0 and centre.servo_scale == {"stall_torque": 0.875, "no_load_speed": 0.9}
    assert centre.backlash == 0.015 and centre.actuator == {"delay": 0.0125}
    a, b, c = dist.draw(7, 5), dist.draw(7, 5), dist.draw(8, 5)
    assert [w.content() for w in a] == [w.content() for w in b]  # seeded: the same worlds
    assert [w.content() for w in a] != [w.content() for w in c]
    assert len({w.content()["servo"]["backlash"] for w in a}) == 5  # each draw its own
    for w in dist.draw(3, 200):
        assert 0.6 <= w.floor_friction[0] / 0.9 <= 1.4 + 1e-12 and 0.0 <= w.backlash <= 0.03
        assert math.exp(-0.16) - 1e-12 <= w.mass_scale <= math.exp(0.16) + 1e-12  # truncated at 2 s
        assert 0.8 - 1e-12 <= w.servo_scale["no_load_speed"] <= 1.0 + 1e-12
    plain = parse_world_distribution({"floor": {"friction_scale": 0.5}}, "w.yaml")
    assert plain.varied() == [] and plain.draw(1, 2)[0].content() == plain.centre().content()
    assert parse_world_distribution(dist.to_dict(), "elsewhere").content() == dist.content()


def test_the_shipped_spread_makes_one_module_of_any_robot_heavier_in_each_world() -> None:
    """bench-spread.yaml's `mass.one_module`: every draw picks a module by its share of the
    robot's modules and makes it x1.0 to x1.25, so a search meets a heavier module (a battery,
    a sensor) without naming paths, and its K worlds load different modules."""
    dist = load_world_distribution("bench-spread")
    assert {"mass.one_module.pick", "mass.one_module.scale"} <= set(dist.varied())
    assert dist.centre().one_module == (1.125, 0.5)
    worlds = dist.draw(5, 200)
    picks = [w.one_module[1] for w in worlds if w.one_module is not None]
    scales = [w.one_module[0] for w in worlds if w.one_module is not None]
    assert len(picks) == 200 and min(picks) < 0.05 and max(picks) > 0.95
    assert min(scales) >= 1.0 and max(scales) <= 1.25 and max(scales) - min(scales) > 0.2
    paths = ["", "+x", "+x/+x", "-x"]
    assert {w.picked_module(paths) for w in worlds} == set(paths)  # every module is picked by some world


@pytest.mark.parametrize(
    "bad,words",
    [
        ({"mass": {"scale": {"range": [1.2, 0.8]}}}, "mass.scale: range [1.2, 0.8] must go from low to high"),
        ({"mass": {"scale": {"normal": [1.0, 0.0]}}}, "mass.scale: normal [1, 0] needs a spread > 0"),
        ({"mass": {"scale": {"lognormal": [1.0]}}}, "lognormal takes two numbers, [median, s]"),
        ({"servo": {"actuator": {"delay": {"normal": [0.005, 0.005]}}}}, "with every distribution at its lowest"),
        ({"servo": {"backlash": {"range": [0.0, 0.9]}}}, "with every distribution at its highest"),
    ],
)
def test_a_bad_distribution_is_one_line_naming_the_key(bad: dict[str, object], words: str) -> None:
    with pytest.raises(WorldError) as info:
        parse_world_distribution(bad, "d.yaml")
    assert words in str(info.value) and str(info.value).startswith("d.yaml") and "\n" not in str(info.value)


def test_the_config_draws_k_worlds_from_the_runs_seed_and_keys_them(tmp_path: Path) -> None:
    path = tmp_path / "d.yaml"
    path.write_text(yaml.safe_dump(DIST))
    config = resolve_config("map-elites", {"evaluation": {"worlds": str(path), "robust": 3, "worlds_seed": 5}})
    settings = config.eval_settings
    assert [w.content() for w in settings.worlds] == [w.content() for w in load_world_distribution(path).draw(5, 3)]
    assert settings.world is not None and settings.world.content() == load_world_distribution(path).centre().content()
    stored = config.to_dict()
    assert stored["evaluation"]["robust"] == 3 and stored["evaluation"]["worlds_seed"] == 5
    path.unlink()  # a stored run keeps the content, not the file
    again = resolve_config("map-elites", stored)
    assert [w.content() for w in again.eval_settings.worlds] == [w.content() for w in settings.worlds]
    keys = {canonical_settings(settings)}
    for change in ({"worlds_seed": 6}, {"robust": 4}, {"statistic": "mean"}):
        other = resolve_config("map-elites", {"evaluation": {**stored["evaluation"], **change}})
        keys.add(canonical_settings(other.eval_settings))
    assert len(keys) == 4  # the reuse key holds the drawn worlds and their statistic
    assert canonical_settings(dataclasses.replace(settings, worlds=())) not in keys
    for bad, words in (
        ({"robust": 2}, "'evaluation.robust' goes with 'worlds'"),
        ({"worlds": stored["evaluation"]["worlds"], "world": {"mass": {"scale": 1.1}}}, "'worlds' both given"),
        ({"worlds": stored["evaluation"]["worlds"], "robust": 0}, "'evaluation.robust' = 0 is out of range"),
        ({"worlds": stored["evaluation"]["worlds"], "statistic": "median"}, "'evaluation.statistic' must be one of"),
    ):
        with pytest.raises(ConfigError, match=words):
            resolve_config("ea", {"evaluation": bad})


def test_a_configs_statistic_goes_with_the_worlds_an_option_gives(tmp_path: Path) -> None:
    """`evolve --config c.yaml --worlds d.yaml` with `statistic:` in the file: the file's
    values are checked alone, but its statistic goes with the option's distribution."""
    path = tmp_path / "d.yaml"
    path.write_text(yaml.safe_dump(DIST))
    options = {"evaluation": {"worlds": str(path), "robust": 2}}
    config = resolve_config("map-elites", {"evaluation": {"statistic": "mean"}}, options)
    assert config.evaluation.statistic == "mean" and config.evaluation.robust_count == 2
    with pytest.raises(ConfigError, match=r"'evaluation\.statistic' goes with 'worlds'"):
        resolve_config("map-elites", {"evaluation": {"statistic": "mean"}}, {"evaluations": 100})
    with pytest.raises(ConfigError, match=r"'evaluation\.statistic' must be one of"):
        resolve_config("map-elites", {"evaluation": {"statistic": "median"}}, options)
    with pytest.raises(ConfigError, match="range"):  # the file's own worlds are checked though the option's win
        resolve_config("map-elites", {"evaluation": {"worlds": {"mass": {"scale": {"range": [1.2, 0.8]}}}}}, options)


def test_every_robot_is_scored_over_the_same_k_worlds_whatever_the_workers() -> None:
    dist = parse_world_distribution(DIST, "d.yaml")
    worlds = dist.draw(11, 3)
    settings = dataclasses.replace(SHORT, world=dist.centre(), worlds=worlds, statistic="lower-half")
    robots = [walker(), Genome(rect(0, **{"+y": servo((0.6, 1.5, 0.3, 0.0), 1, **{"+x": rect()})}))]
    serial = SerialEvaluator().evaluate(robots, settings)
    with LocalPoolEvaluator(2) as pool:
        pooled = pool.evaluate(robots, settings)
    assert serial == pooled
    for robot, result in zip(robots, serial, strict=True):
        each = [evaluate(robot, dataclasses.replace(SHORT, world=w)) for w in worlds]
        distances = [r.fitness or 0.0 for r in each]
        assert len(set(distances)) == 3  # the worlds differ, and each counts
        assert result.fitness == combine(distances, "lower-half") == np.mean(sorted(distances)[:2])
        assert (result.m, result.j) == (each[0].m, each[0].j)  # the body's descriptors


def test_a_gait_the_protection_stops_scores_its_distance_at_the_stop() -> None:
    """A 24 times faster thermal law and a stop 1.3 °C above the start (a test covers minutes in a
    second): the fitness is the root's distance from the warm-up's end to the step it tripped at."""
    hot = BenchProtection(thermal=ThermalProtection(model=ThermalModel(rise_c=225.0, time_s=20.0), stop_c=33.3))
    settings = dataclasses.replace(EvalSettings(warmup=0.5, duration=3.0), protection=hot)
    result = evaluate(walker(), settings)
    assert result.fitness is not None and result.noted
    assert (
        "the bench's thermal protection stops it at t = " in result.reason and "fitness: the distance" in result.reason
    )
    t_stop = float(result.reason.split("at t = ")[1].split(" s")[0])
    assert 0.5 < t_stop < 3.5
    from modbot.simulation.builder import build_model
    from modbot.simulation.phenotype import realise

    _, xyz, _ = root_trajectory(build_model(realise(walker())), settings)
    stop = int(round(t_stop / 0.005)) - 1
    start = int(round(0.5 / 0.005)) - 1
    assert result.fitness == pytest.approx(float(np.linalg.norm(xyz[stop, :2] - xyz[start, :2])), abs=2e-3)
    free = evaluate(walker(), dataclasses.replace(settings, protection=None))
    assert free.reason == "" and free.fitness != result.fitness
    cool = dataclasses.replace(hot, thermal=dataclasses.replace(hot.thermal, stop_c=80.0))  # never reached
    assert evaluate(walker(), dataclasses.replace(settings, protection=cool)) == free


def test_a_robust_run_stores_its_distribution_and_refuses_another_on_resume(tmp_path: Path) -> None:
    dist = tmp_path / "d.yaml"
    dist.write_text(yaml.safe_dump(DIST))
    cfg = write_config(tmp_path / "c.yaml", evaluations=40)
    common = ("--algorithm", "map-elites", "--config", cfg, "--seed", "4", "--worlds", dist, "--robust", "2")
    said = evolve_ok(*common, "--out", tmp_path / "run")
    assert f"worlds {dist}: 2 worlds a robot (drawn once, with seed 4)" in said
    contents = store_contents(tmp_path / "run")
    assert contents["generations"][-1][1] >= 40 and contents["generations"][0][1] == 2 * contents["generations"][0][9]
    again = run_main("evolve", "--quiet", *common, "--out", tmp_path / "again", "--workers", "2")
    assert again.returncode == 0, again.stderr
    assert store_contents(tmp_path / "again") == contents
    counts = re.search(r": (\d+) evaluations \((\d+) robots in up to 2 worlds each\)", again.stdout)
    assert counts, again.stdout  # an evaluation is a simulation, a robot's are up to K of them
    simulations, robots = int(counts[1]), int(counts[2])
    assert simulations == contents["generations"][-1][1] and robots < simulations <= 2 * robots
    other = tmp_path / "o.yaml"
    other.write_text(yaml.safe_dump({**DIST, "mass": {"scale": {"range": [1.0, 1.3]}}}))
    r = run_main("evolve", "--resume", "--out", tmp_path / "run", "--evaluations", "80", "--worlds", other)
    assert_one_line_error(r, f"simulates worlds {dist} (2 a robot); --worlds cannot change a run being resumed")
    r = run_main("evolve", "--resume", "--out", tmp_path / "run", "--evaluations", "80", "--robust", "3")
    assert_one_line_error(r, "--robust cannot change a run being resumed")
    shown = run_main("show", tmp_path / "run")
    assert f"world distribution {dist} (2 worlds a robot;" in shown.stdout


def test_an_experiment_draws_each_repetitions_worlds_from_its_own_seed(tmp_path: Path) -> None:
    dist = tmp_path / "d.yaml"
    dist.write_text(yaml.safe_dump(DIST))
    cfg = write_config(tmp_path / "c.yaml")
    runs, again = experiment_stores(cfg, tmp_path / "exp", "--worlds", dist, "--robust", "2")
    for run in runs:
        with RunStore.open(run) as store:
            ev = store.config()["evaluation"]
            assert ev["robust"] == 2 and ev["worlds_seed"] == store.seed and ev["worlds"]["source"] == str(dist)
    assert again.returncode == 2 and "other settings" in again.stderr  # restarted without them: refused
    with RunStore.open(runs[1]) as store:
        seed, algorithm = store.seed, store.algorithm
    alone = tmp_path / "alone"
    evolve_ok("--algorithm", algorithm, "--config", cfg, "--evaluations", "40", "--seed", str(seed), "--out", alone,
              "--worlds", dist, "--robust", "2")  # fmt: skip
    ours, theirs = store_contents(runs[1]), store_contents(alone)
    assert {k: v for k, v in ours.items() if k != "meta"} == {k: v for k, v in theirs.items() if k != "meta"}


def test_redraw_draws_k_worlds_afresh_every_generation_and_keys_them_by_the_runs_seed(tmp_path: Path) -> None:
    """`redraw: true`: every robot of a generation shares its K worlds, the next generation has
    others; without it (the default, and every run stored before) one draw for the run; the
    reuse key names the run's seed and that it redraws, not a generation's worlds."""
    path = tmp_path / "d.yaml"
    path.write_text(yaml.safe_dump(DIST))
    given = {"evaluation": {"worlds": str(path), "worlds_seed": 5, "redraw": True}}
    new = resolve_config("map-elites", given, new_run=True)
    assert new.evaluation.redraw and new.to_dict()["evaluation"]["redraw"] is True
    dist = load_world_distribution(path)
    contents = [[w.content() for w in new.evaluation.settings(g).worlds] for g in range(4)]
    assert contents[2] == [w.content() for w in dist.draw_generation(5, 2, 2)]
    assert len({yaml.safe_dump(c) for c in contents}) == 4  # another pair every generation
    assert [w.content() for w in new.eval_settings.worlds] == [w.content() for w in dist.draw(5, 2)]
    stored = new.to_dict()
    del stored["evaluation"]["redraw"]  # without the key: one draw for the whole run
    before = resolve_config("map-elites", stored)
    assert not before.evaluation.redraw and "redraw" not in before.to_dict()["evaluation"]
    assert [w.content() for w in before.evaluation.settings(3).worlds] == [w.content() for w in dist.draw(5, 2)]
    assert canonical_settings(before.eval_settings) != canonical_settings(new.eval_settings, redraw=True)
    assert "drawn once" in before.evaluation.worlds_line()
    assert "drawn afresh every generation" in new.evaluation.worlds_line()
    once = {k: v for k, v in given["evaluation"].items() if k != "redraw"}
    assert not resolve_config("map-elites", {"evaluation": once}, new_run=True).evaluation.redraw  # the default
    with pytest.raises(ConfigError, match=r"'evaluation\.redraw' goes with 'worlds'"):
        resolve_config("map-elites", {"evaluation": {"redraw": True}})
    with pytest.raises(ConfigError, match=r"'evaluation\.redraw' must be"):
        resolve_config("map-elites", {"evaluation": {**given["evaluation"], "redraw": "sometimes"}})


def test_each_elite_of_a_redrawing_run_is_scored_in_its_generations_worlds(tmp_path: Path) -> None:
    """With `redraw`, every elite's fitness is the statistic of its distances in the K worlds of the generation
    it was simulated in (not another generation's), whatever the workers; `evaluate` of a cell
    says which and gives the recorded fitness back."""
    from modbot.config.schema import resolve_config as resolve
    from modbot.storage import open_archive

    dist = tmp_path / "d.yaml"
    dist.write_text(yaml.safe_dump(DIST))
    cfg = write_config(tmp_path / "c.yaml", evaluations=48, evaluation={**TINY["evaluation"], "redraw": True})
    common = ("--algorithm", "map-elites", "--config", cfg, "--seed", "6", "--worlds", dist, "--robust", "2")
    evolve_ok(*common, "--out", tmp_path / "run", "--workers", "2")
    evolve_ok(*common, "--out", tmp_path / "serial", "--workers", "1")
    assert store_contents(tmp_path / "run") == store_contents(tmp_path / "serial")
    with RunStore.open(tmp_path / "run") as store:
        evaluation = resolve(store.algorithm, store.config()).evaluation
    assert evaluation.redraw
    archive = open_archive(tmp_path / "run")
    elites = [archive.elite(c) for c in archive.filled()]
    later = [e for e in elites if e.generation > 0]
    assert later  # elites of later generations, scored in other worlds than the first's
    elsewhere = 0
    for e in elites:
        assert evaluate(e.genome, evaluation.settings(e.generation)).fitness == e.fitness
        other = evaluate(e.genome, evaluation.settings(e.generation + 1)).fitness
        elsewhere += other != e.fitness
    assert elsewhere  # another generation's worlds score them otherwise
    e = max(later, key=lambda e: e.fitness)
    said = run_main("evaluate", f"{e.cell[0]},{e.cell[1]}", "--run", tmp_path / "run")
    assert said.returncode == 0, said.stderr
    assert f"fitness {e.fitness:.4f} m" in said.stdout
    assert f"in its run's 2 worlds of generation {e.generation}, where it was scored" in said.stdout
