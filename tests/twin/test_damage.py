"""Damage keys of a world file: parsed and refused, and simulated the same by the evaluation and the twin."""

from __future__ import annotations

import math
from typing import Any

import mujoco
import numpy as np
import pytest
from mujoco import rollout

from helpers import VirtualClock
from modbot.control.wave import wave_setpoints
from modbot.errors import ConfigError
from modbot.genome.tree import Genome, rect, servo
from modbot.robot.file import RobotFile, robot_from_genome
from modbot.simulation.builder import build_model
from modbot.simulation.damage import DamageError
from modbot.simulation.dead_band import actuator_controls
from modbot.simulation.physics import default_physics
from modbot.simulation.replay import goal_controls, initial_state, rollout_qpos
from modbot.simulation.world import World, WorldError, parse_world
from modbot.twin.build import build_twin
from modbot.twin.servo import TwinServo


def walker() -> RobotFile:
    """A cube with a servo on +x carrying a cube, and one on +z (two joints, IDs 1, 2)."""
    g = Genome(
        rect(0, **{"+x": servo((0.5, 1.0, 0.0, 0.1), 1, **{"+x": rect()}), "+z": servo((-0.3, 1.5, 0.2, 0.0), 0)})
    )
    return robot_from_genome(g)


def write(s: TwinServo, name: str, value: int) -> None:
    address, size = s.model.field(name)
    s.write(address, int(value).to_bytes(size, "little"))


def run(clock: VirtualClock, s: TwinServo, seconds: float, dt: float = 0.02) -> None:
    for _ in range(int(round(seconds / dt))):
        clock.advance(dt)
        s.update()


DAMAGES: dict[str, list[dict[str, Any]]] = {
    "weak": [{"kind": "weak", "joint": "+x", "factor": 0.3}],
    "limp": [{"kind": "limp", "joint": "+z"}],
    "seized": [{"kind": "seized", "joint": "+x", "angle": 20.0}],
    "slip": [{"kind": "slip", "joint": "+x", "offset": 15.0}],
    "lost": [{"kind": "lost", "module": "+x"}],
    "two, with a dead band": [
        {"kind": "weak", "joint": "+z", "factor": 0.5},
        {"kind": "slip", "joint": "+x", "offset": -10},
    ],
}


def _twin_and_evaluation(world: World) -> tuple[float, float]:
    """Goals written at irregular times to the twin, and MuJoCo's rollout of the evaluation's
    model in the same world from the twin's state with the same goals: (the largest qpos
    difference, the largest movement of joint 0)."""
    robot = walker()
    clock = VirtualClock(tick=0.0)
    bench = build_twin(robot, world, clock)
    servos, tw = bench.servos(), bench.twin
    for s in servos:
        write(s, "torque_enable", 1)
    run(clock, servos[0], 0.3)
    t_state, state = tw.states[-1]
    rpt = servos[0].model.rad_per_tick
    goals = []
    for k in range(150):
        clock.advance(0.0123 if k % 2 else 0.0277)
        ticks = np.rint(512 + wave_setpoints(robot.wave_params(), 0.02 * k).reshape(-1) / rpt)
        for s, v in zip(servos, ticks, strict=True):
            write(s, "goal_position", int(v))
        goals.append((ticks - 512) * rpt)
    run(clock, servos[0], 0.1)
    model = build_model(robot.phenotype(), default_physics(), world=world).model
    dt = model.opt.timestep
    controls = goal_controls(np.array(tw.goal_times) - t_state, np.array(goals), dt, 3.0)
    n = mujoco.mj_stateSize(model, mujoco.mjtState.mjSTATE_FULLPHYSICS)
    out = np.empty((1, controls.shape[0], n))
    rollout.rollout(
        model,
        mujoco.MjData(model),
        state[None, :n],
        actuator_controls(model, controls)[None],
        initial_warmstart=state[None, n:],
        state=out,
    )
    simulated = {round(t_state + (k + 1) * dt, 6): out[0, k, 1 : 1 + model.nq] for k in range(controls.shape[0])}
    compared = [
        np.abs(simulated[round(t, 6)] - s[1 : 1 + model.nq]).max() for t, s in tw.states if round(t, 6) in simulated
    ]
    assert len(compared) > 400
    return max(compared), 0.0


def _joints_run(world: World) -> np.ndarray:
    """The joints' angles over 3 s of the walker's own gait in the evaluation's model."""
    robot = walker()
    m = build_model(robot.phenotype(), default_physics(), world=world).model
    times = np.arange(0, 3.0, m.opt.timestep)
    controls = np.array([wave_setpoints(robot.wave_params(), t).reshape(-1) for t in times])
    qpos = rollout_qpos([m], initial_state(m, m.qpos0, controls[0]), actuator_controls(m, controls))[0]
    return np.asarray(qpos[:, m.jnt_qposadr[m.actuator_trnid[: len(robot.joints), 0]]])


@pytest.mark.parametrize("name", list(DAMAGES))
def test_each_damage_is_simulated_the_same_by_the_twin_and_the_evaluation(name: str) -> None:
    doc: dict[str, Any] = {"damage": DAMAGES[name]}
    if name.endswith("dead band"):
        doc["servo"] = {"backlash": 0.04}
    world = parse_world(doc, "w")
    difference, _ = _twin_and_evaluation(world)
    assert difference < 1e-9


def test_each_damage_changes_the_joints_as_it_says() -> None:
    intact = _joints_run(World())
    runs = {name: _joints_run(parse_world({"damage": d}, "w")) for name, d in DAMAGES.items()}
    for name, q in runs.items():  # every damage moves the joints otherwise
        assert np.abs(q - intact).max() > 0.01, name
    seized = runs["seized"][:, 0]
    assert np.abs(seized[200:] - math.radians(20.0)).max() < 0.01  # held at its angle
    late = slice(len(intact) // 2, None)
    slip = runs["slip"][late, 0] - intact[late, 0]
    assert abs(float(np.median(slip)) - math.radians(15.0)) < 0.05  # sits 15 degrees off
    assert np.ptp(runs["weak"][late, 0]) < np.ptp(intact[late, 0])  # a weak servo swings less
    limp = runs["limp"][late, 1]
    target = intact[late, 1]
    assert np.abs(limp - target).mean() > 0.1  # the limp joint does not follow its goals
    m = build_model(walker().phenotype(), default_physics(), world=parse_world({"damage": DAMAGES["lost"]}, "w")).model
    assert m.body_mass.sum() < build_model(walker().phenotype(), default_physics()).model.body_mass.sum() - 0.01


def test_a_world_round_trips_its_damage() -> None:
    world = parse_world({"damage": DAMAGES["seized"] + DAMAGES["lost"] + DAMAGES["weak"][:0]}, "w")
    again = parse_world(world.to_dict(), "w")
    assert again == world
    assert again.damage[0].line() == "seized joint +x at 20 deg"


@pytest.mark.parametrize(
    ("damage", "words"),
    [
        ([{"kind": "broken", "joint": "+x"}], "kind"),
        ([{"joint": "+x"}], "needs a kind"),
        ([{"kind": "weak", "joint": "+x"}], "needs its factor"),
        ([{"kind": "weak", "joint": "+x", "factor": 0.0}], "factor"),
        ([{"kind": "weak", "joint": "+x", "factor": 1.5}], "factor"),
        ([{"kind": "weak", "joint": "+x", "factor": float("nan")}], "factor"),
        ([{"kind": "seized", "joint": "+x", "angle": 400}], "angle"),
        ([{"kind": "slip", "joint": "+x", "offset": "a"}], "offset"),
        ([{"kind": "limp", "joint": 3}], "module path"),
        ([{"kind": "limp", "joint": "+x", "factor": 0.2}], "factor"),
        ([{"kind": "lost", "module": "root"}], "root cannot be lost"),
        ([{"kind": "limp", "joint": "+x"}, {"kind": "weak", "joint": "+x", "factor": 0.2}], "twice"),
        ({"kind": "limp"}, "list"),
    ],
)
def test_bad_damage_is_refused_in_one_line(damage: object, words: str) -> None:
    with pytest.raises(WorldError) as info:
        parse_world({"damage": damage}, "w.yaml")
    text = str(info.value)
    assert "\n" not in text and "w.yaml" in text and words in text


@pytest.mark.parametrize(
    ("damage", "name"),
    [
        ({"kind": "limp", "joint": "-y"}, "'-y'"),
        ({"kind": "limp", "joint": "+x/+x"}, "'+x/+x'"),
        ({"kind": "lost", "module": "+y"}, "'+y'"),
    ],
)
def test_a_joint_or_module_the_robot_lacks_is_named(damage: dict[str, Any], name: str) -> None:
    world = parse_world({"damage": [damage]}, "w.yaml")
    for make in (
        lambda: build_model(walker().phenotype(), default_physics(), world=world),
        lambda: build_twin(walker(), world, VirtualClock(tick=0.0)),
    ):
        with pytest.raises(DamageError) as info:
            make()
        assert isinstance(info.value, ConfigError) and info.value.exit_code == 2
        assert "\n" not in str(info.value) and name in str(info.value) and "w.yaml" in str(info.value)


def test_a_weak_servo_that_cannot_move_its_limb_raises_its_overload_alarm() -> None:
    """At its output limit means at what this damaged motor can give (the evaluation's rule too):
    a servo at 5 % of its torque pushing its limb into the floor without moving trips after 1 s."""
    outcome = {}
    for factor in (0.05, 1.0):
        world = parse_world({"damage": [{"kind": "weak", "joint": "+x", "factor": factor}]}, "w")
        clock = VirtualClock(tick=0.0)
        servos = build_twin(walker(), world, clock).servos()
        for s in servos:
            write(s, "torque_enable", 1)
        write(servos[0], "goal_position", 312)
        run(clock, servos[0], 0.6)
        before = servos[0]._overloaded
        run(clock, servos[0], 1.0)
        outcome[factor] = (before, servos[0]._overloaded, servos[0]._pos)
    assert outcome[0.05][:2] == (False, True) and abs(outcome[0.05][2] - 512) < 2  # it never moved
    assert outcome[1.0][:2] == (False, False) and outcome[1.0][2] < 400  # the intact one got there
