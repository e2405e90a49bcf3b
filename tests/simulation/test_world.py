"""A world for the search (issue 22): `World` round-trips through `to_dict`, an empty world
is bitwise the shipped evaluation, a world changes a walker's fitness the way it should,
the twin and the evaluation build the same model from one function, a config without a
world keeps its stored form and result keys, and a world reaches pool workers intact."""

from __future__ import annotations

import dataclasses
import hashlib
import json
import math
import pickle

import mujoco
import numpy as np
import pytest

from modbot.config import resolve_config
from modbot.errors import ConfigError
from modbot.genome.tree import Genome, rect, servo
from modbot.search.evaluators import LocalPoolEvaluator
from modbot.search.reuse import canonical_settings
from modbot.simulation.builder import build_model
from modbot.simulation.evaluate import EvalSettings, evaluate, root_trajectory
from modbot.simulation.phenotype import realise
from modbot.simulation.physics import default_physics
from modbot.simulation.world import World, WorldError, parse_world
from modbot.twin.model import build_twin_model

SHORT = EvalSettings(warmup=0.5, duration=2.0)
FULL = {
    "floor": {"friction": [0.5, 0.004, 0.0002], "friction_scale": 0.8},
    "mass": {
        "scale": 1.2,
        "inertia_scale": 0.9,
        "modules": {"root": {"scale": 1.3}, "+x": {"inertia_scale": 2.0}},
        "one_module": {"scale": 1.25, "pick": 0.4},
    },
    "servo": {"actuator": {"delay": 0.02, "stall_torque": 1.5}, "scale": {"no_load_speed": 0.7}, "backlash": 0.01},
    "supply": {"voltage": 11.1, "resistance": 0.2},
    "start": {"x": 0.3, "y": -0.1, "heading": 33.3},
}
#: BLAKE2b of the default settings' canonical text, as modbot wrote it before worlds existed.
DEFAULT_SETTINGS_DIGEST = "909840d4e1d7a2bb58dc520227e04990"
#: BLAKE2b of map-elites' default stored config (sorted JSON), as written before worlds existed.
DEFAULT_CONFIG_DIGEST = "06909c2e94229c2ca9bd9ecdf644ea26"


def walker() -> Genome:
    return Genome(
        rect(
            **{
                "+x": servo((1.2, 1.5, 0, 0), orientation=1, **{"+x": rect()}),
                "-x": servo((1.2, 1.5, 1.57, 0), orientation=1, **{"+x": rect()}),
            }
        )
    )


def _evaluation_world(data: dict[str, object]) -> World:
    return parse_world(data, "w.yaml")


def test_a_world_round_trips_through_to_dict() -> None:
    world = parse_world(FULL, "w.yaml")
    again = parse_world(world.to_dict(), "elsewhere")
    assert again == world and again.source == "w.yaml"  # the stored copy names its file
    assert world.to_dict() == again.to_dict() and list(world.to_dict()) == list(again.to_dict())
    assert parse_world(World().to_dict(), "x") == World(source="x") and World().content() == {}
    assert parse_world({"start": {"heading": 0.1 + 0.2}}, "w").to_dict()["start"]["heading"] == pytest.approx(0.3)
    for heading in np.linspace(-360.0, 360.0, 97):
        w = parse_world({"start": {"heading": float(heading)}}, "w")
        assert parse_world(w.to_dict(), "w") == w


def test_an_empty_world_is_bitwise_the_shipped_evaluation() -> None:
    phenotype = realise(walker())
    plain = build_model(phenotype, default_physics())
    empty = build_model(phenotype, default_physics(), world=World())
    _, a, _ = root_trajectory(plain, SHORT)
    _, b, _ = root_trajectory(empty, SHORT)
    np.testing.assert_array_equal(a, b)
    assert evaluate(walker(), dataclasses.replace(SHORT, world=World())) == evaluate(walker(), SHORT)


def _fitness(world: dict[str, object]) -> float:
    result = evaluate(walker(), dataclasses.replace(SHORT, world=_evaluation_world(world)))
    assert result.fitness is not None, result.reason
    return result.fitness


def test_a_world_changes_the_fitness_the_way_it_should() -> None:
    nominal = evaluate(walker(), SHORT).fitness
    assert nominal is not None and nominal > 0.01
    assert _fitness({"floor": {"friction_scale": 0.3}}) != pytest.approx(nominal, rel=0.02)
    # without grip no horizontal force moves the body: on ice the walker stays where it is
    assert _fitness({"floor": {"friction_scale": 0.001}}) < 0.2 * nominal
    assert _fitness({"servo": {"scale": {"no_load_speed": 0.2}}}) != pytest.approx(nominal, rel=0.02)
    assert _fitness({"mass": {"scale": 3.0}}) != nominal


def test_the_evaluation_and_the_twin_build_the_same_model() -> None:
    world = _evaluation_world({k: v for k, v in FULL.items() if k not in ("servo", "start")})
    phenotype = realise(walker())
    search = build_model(phenotype, default_physics(), world=world).model
    twin = build_twin_model(phenotype, world).model
    for field in ("body_mass", "body_inertia", "geom_friction", "geom_priority", "dof_damping", "actuator_gainprm"):
        np.testing.assert_array_equal(getattr(search, field), getattr(twin, field), err_msg=field)
    floor = mujoco.mj_name2id(search, mujoco.mjtObj.mjOBJ_GEOM, "floor")
    np.testing.assert_allclose(search.geom_friction[floor], [0.4, 0.0032, 0.00016])
    assert search.body_mass.sum() > build_model(phenotype, default_physics()).model.body_mass.sum() * 1.2


def test_supply_and_start_are_read_and_bad_friction_refused() -> None:
    assert _evaluation_world({"supply": {"voltage": 9.0}, "start": {"x": 1.0}}).supply.voltage == 9.0
    with pytest.raises(WorldError, match=r"friction_scale.*beyond"):
        parse_world({"floor": {"friction": [4.0, 0.1, 0.1], "friction_scale": 2.0}}, "w")


def test_a_config_without_a_world_keeps_its_stored_form_and_keys() -> None:
    config = resolve_config("map-elites")
    stored = config.to_dict()
    assert "world" not in stored["evaluation"] and config.evaluation.world is None
    assert resolve_config("map-elites", stored).to_dict() == stored
    text = json.dumps(stored, sort_keys=True)
    assert hashlib.blake2b(text.encode(), digest_size=16).hexdigest() == DEFAULT_CONFIG_DIGEST
    text = canonical_settings(EvalSettings())
    assert '"world"' not in text
    assert hashlib.blake2b(text.encode(), digest_size=16).hexdigest() == DEFAULT_SETTINGS_DIGEST


def test_a_config_world_is_stored_as_content_and_keys_on_what_it_changes(tmp_path: object) -> None:
    from pathlib import Path

    path = Path(str(tmp_path)) / "w.yaml"
    path.write_text("floor: {friction_scale: 0.5}\nsupply: {voltage: 11}\n")
    config = resolve_config("ea", {"evaluation": {"world": str(path)}})
    stored = config.to_dict()
    assert stored["evaluation"]["world"]["source"] == str(path) and "friction" in stored["evaluation"]["world"]["floor"]
    path.unlink()  # a stored run needs the content, not the file
    assert resolve_config("ea", stored) == config
    settings = config.eval_settings
    assert settings.world is not None and canonical_settings(settings) != canonical_settings(EvalSettings())
    renamed = dataclasses.replace(settings, world=dataclasses.replace(settings.world, source="other.yaml"))
    assert canonical_settings(renamed) == canonical_settings(settings)  # the file's name is not physics
    with pytest.raises(ConfigError, match=r"evaluation\.world"):
        resolve_config("ea", {"evaluation": {"world": {"servo": {"deadband": 0.9}}}})
    with pytest.raises(ConfigError, match=r"evaluation\.world"):
        resolve_config("ea", {"evaluation": {"world": 3}})


def test_a_world_reaches_pool_workers_intact() -> None:
    settings = dataclasses.replace(
        SHORT, world=_evaluation_world({"floor": {"friction_scale": 0.3}, "mass": {"scale": 1.1}})
    )
    assert pickle.loads(pickle.dumps(settings)) == settings
    genomes = [walker(), Genome(rect(**{"+x": servo((1.0, 2.0, 0.5, 0.0))}))]
    serial = [evaluate(g, settings) for g in genomes]
    with LocalPoolEvaluator(2) as pool:
        assert pool.evaluate(genomes, settings) == serial
    assert all(r.fitness is not None and math.isfinite(r.fitness) for r in serial)


def test_a_video_job_carries_the_runs_servo_world_and_start() -> None:
    from pathlib import Path

    from modbot.simulation.bench_start import BenchStart
    from modbot.simulation.servo import shipped_servo
    from modbot.viewing.video import VideoSpec, video_job
    from modbot.viewing.video_worker import _settings

    world = _evaluation_world({"floor": {"friction_scale": 0.3}})
    servo = dataclasses.replace(shipped_servo(), delay=0.01)
    settings = dataclasses.replace(SHORT, servo=servo, world=world, start=BenchStart(ramp_speed=0.3))
    job = json.loads(
        json.dumps(
            video_job(walker(), settings, VideoSpec(seconds=1.0, fps=10, width=64, height=64), [Path("v.gif")], "t")
        )
    )
    assert _settings(job) == dataclasses.replace(settings, physics=settings.resolved_physics())
    plain = json.loads(
        json.dumps(
            video_job(walker(), SHORT, VideoSpec(seconds=1.0, fps=10, width=64, height=64), [Path("v.gif")], "t")
        )
    )
    assert "world" not in plain and "servo" not in plain and "start" not in plain


def test_the_transfer_risk_check_simulates_in_the_runs_world() -> None:
    from modbot.hardware.config import parse_hardware_config
    from modbot.repertoire import Elite
    from modbot.search.evaluators import SerialEvaluator
    from modbot.transfer.risk import assess

    bench = parse_hardware_config({"port": "-", "model": "AX-18A", "servos": [{"id": 1}]}, "defaults")
    world = _evaluation_world({"floor": {"friction_scale": 0.3}})
    genome = walker()
    nominal = evaluate(genome, SHORT).fitness
    assert nominal is not None
    elite = [Elite(cell=(3, 2), fitness=nominal, generation=0, genome=genome)]
    plain = assess(elite, SHORT, bench, SerialEvaluator())[0]
    slippery = assess(elite, dataclasses.replace(SHORT, world=world), bench, SerialEvaluator())[0]
    assert slippery.bench_ratio != pytest.approx(plain.bench_ratio, rel=1e-3)


@pytest.mark.parametrize("path", ["+y", "+x/+x/+x", "+x/-y"])
def test_a_mass_modules_path_the_robot_does_not_have_is_refused_naming_it(path: str) -> None:
    """Issue 33: never accepted and silently unused, in the evaluation's model and the twin's."""
    world = _evaluation_world({"mass": {"modules": {"+x/+x": {"scale": 1.1}, path: {"scale": 2.0}}}})
    phenotype = realise(walker())
    builds = (
        lambda: build_model(phenotype, default_physics(), world=world),
        lambda: build_twin_model(phenotype, world),
    )
    for build in builds:
        with pytest.raises(WorldError) as info:
            build()
        msg = str(info.value)
        assert info.value.exit_code == 2 and "\n" not in msg
        assert f"world w.yaml: mass.modules names {path!r} (no such module)" in msg and "'+x/+x'" in msg
    with pytest.raises(WorldError, match=r"mass\.modules names"):  # the search's evaluation too
        evaluate(walker(), dataclasses.replace(SHORT, world=world))
    # the robot's own paths (the root by its key) are taken
    fine = _evaluation_world({"mass": {"modules": {"root": {"scale": 1.3}, "-x/+x": {"scale": 1.1}}}})
    build_model(phenotype, default_physics(), world=fine)


def _module_masses(world: World) -> dict[str, tuple[float, np.ndarray]]:
    """Each module path's (mass, inertia) of its bodies in the evaluation's model of `world`."""
    phenotype = realise(walker())
    model = build_model(phenotype, default_physics(), world=world).model
    out = {}
    for pm in phenotype.modules:
        names = [f"m{pm.index}"] + ([f"m{pm.index}_moving"] if pm.movable else [])
        ids = [mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_BODY, n) for n in names]
        out[pm.path] = (float(model.body_mass[ids].sum()), model.body_inertia[ids].copy())
    return out


def test_one_module_makes_the_module_its_pick_names_heavier_on_any_robot() -> None:
    """`mass.one_module` is robot-independent: its pick, a share of the robot's modules in path
    order, names one module, which is heavier by its scale (inertia following), on top of the
    world's other mass factors; the twin's model is the same."""
    plain = _module_masses(World())
    paths = sorted(plain)
    assert len(paths) == 5 and paths[0] == ""
    for pick, expected in ((0.0, ""), (0.39, paths[1]), (0.5, paths[2]), (0.999, paths[-1]), (1.0, paths[-1])):
        world = _evaluation_world({"mass": {"scale": 1.1, "one_module": {"scale": 1.3, "pick": pick}}})
        assert world.picked_module(paths) == expected
        heavier = _module_masses(world)
        for path, (mass, inertia) in heavier.items():
            k = 1.1 * (1.3 if path == expected else 1.0)
            assert mass == pytest.approx(plain[path][0] * k, rel=1e-12), (pick, path)
            np.testing.assert_allclose(inertia, plain[path][1] * k, rtol=1e-12)
    world = _evaluation_world({"mass": {"one_module": {"scale": 1.3, "pick": 0.7}}})
    phenotype = realise(walker())
    twin = build_twin_model(phenotype, world).model
    search = build_model(phenotype, default_physics(), world=world).model
    np.testing.assert_array_equal(search.body_mass, twin.body_mass)
    stored = parse_world(world.to_dict(), "again")
    assert stored == world and world.content() == {"mass": {"one_module": {"scale": 1.3, "pick": 0.7}}}


@pytest.mark.parametrize(
    ("one_module", "message"),
    [
        ({"pick": 0.5}, r"mass\.one_module: gives the factor on one module's mass as `scale`"),
        ({"scale": 1.3, "pick": 1.5}, r"mass\.one_module\.pick: 1\.5 is outside \[0, 1\]"),
        ({"scale": 0.0}, r"mass\.one_module\.scale"),
        ({"scale": 1.3, "which": 2}, r"which"),
        (1.3, r"mass\.one_module: expected a mapping"),
    ],
)
def test_a_bad_one_module_is_one_line_naming_the_key(one_module: object, message: str) -> None:
    with pytest.raises(WorldError, match=message) as info:
        _evaluation_world({"mass": {"one_module": one_module}})
    assert "\n" not in str(info.value) and str(info.value).startswith("w.yaml: ")
