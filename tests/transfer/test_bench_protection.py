"""The bench's protection in the evaluation (issue 31, item 3): a sagging supply and the servos'
overload alarm beside the heat, each by the rule the twin and the emulated servo follow, and
what a run's config says about them."""

from __future__ import annotations

import dataclasses
import re
from pathlib import Path

import numpy as np
import pytest

from helpers import VirtualClock
from helpers.gaits import SLUMPED, two_legs
from modbot.config.schema import resolve_config
from modbot.errors import ConfigError
from modbot.hardware.emulator.dynamics import OVERLOAD_AT_LIMIT
from modbot.robot.file import robot_from_genome
from modbot.search.reuse import canonical_settings
from modbot.simulation.control_path import ControlPath
from modbot.simulation.evaluate import EvalSettings, evaluate
from modbot.simulation.protection import SETTLE_S, BenchProtection, default_protection, stop_step
from modbot.simulation.servo import shipped_servo
from modbot.simulation.world import Supply, World, parse_world
from modbot.twin.build import build_twin

ROOT = Path(__file__).resolve().parents[2]
DT = 0.005
PROTECTION = default_protection("AX-18A")  # 9 V minimum, 1 s overload alarm, the duty's supply
#: A run stored before the duty's supply: every servo draws its |load| of its stall current (the
#: window's and the alarm's arithmetic below is that law's, the simplest to follow).
BY_LOAD = dataclasses.replace(PROTECTION, supply_law="load")
SERVO = shipped_servo()  # 1.8 N·m stall torque, 10 rad/s no-load speed
NO_LOAD = SERVO.no_load_speed
LIMITS = np.array([1.8, 1.8, 1.8])


def readings(loads: np.ndarray, speeds: np.ndarray | float = 0.5) -> np.ndarray:
    """Sensor columns (torques, then speeds) for loads as fractions of the 1.8 N·m limit."""
    speed = np.broadcast_to(np.asarray(speeds, dtype=float), loads.shape)
    return np.hstack([loads * LIMITS, speed])


SHIPPED = Supply()


def stop(
    loads: np.ndarray, speeds: np.ndarray | float = 0.5, supply: Supply = SHIPPED, protection: BenchProtection = BY_LOAD
) -> tuple[int, str] | None:
    return stop_step(protection, readings(loads, speeds), LIMITS, SERVO, dt=DT, supply=supply)


@pytest.mark.parametrize(
    ("duty", "speed", "draw"),
    [
        (1.0, 0.0, 1.0),  # a stall: the datasheet's stall current
        (0.5, 0.0, 0.25),  # a half load held at rest: a quarter of it
        (-0.5, 0.0, 0.25),  # either way
        (1.0, 1.0, 0.0),  # full duty at the no-load speed: the back-EMF cancels it
        (0.5, 0.2, 0.15),  # driving a horn that moves its way
        (0.5, -0.5, 0.5),  # braking a horn driven back: more than its duty
        (-0.5, 0.5, 0.5),
        (0.5, 0.8, 0.0),  # faster than its duty drives: it would give back, counted as nothing
        (1.4, 0.0, 1.0),  # a duty is at most full
    ],
)
def test_a_servo_draws_its_duty_times_its_motors_current(duty: float, speed: float, draw: float) -> None:
    assert float(Supply.draw(np.array(duty), np.array(speed))) == pytest.approx(draw)


def test_a_stance_held_at_rest_draws_less_than_its_load_says_and_braking_more() -> None:
    """The shipped protection counts each servo's duty x its motor's current: the same held
    loads that stopped a run stored before it (|load| of the stall current) run on, and the
    same loads braking horns that are driven back at the no-load speed stop it sooner."""
    weak = Supply(voltage=11.0, resistance=0.5)
    held = np.full((2000, 3), 0.6)  # 1.8 of load, 8.95 V by the load; 1.08 of draw, 9.74 V by the duty
    assert (stop(held, 0.0, weak) or (0, ""))[0] == int(SETTLE_S / DT) + 200  # a whole second under 9 V
    assert stop(held, 0.0, weak, PROTECTION) is None
    step, why = stop(held, -NO_LOAD, weak, PROTECTION) or (None, "")  # 2.88 of draw: 7.76 V
    assert step == int(SETTLE_S / DT) + 200 and "averaged 7.76 V over 1 s" in why
    assert "drawing 6.5 A through 0.5 Ω" in why  # 0.15 A idle + 3 x 2.2 A x 0.6 x 1.6
    by_load = stop(held, -NO_LOAD, weak)
    assert by_load is not None and "7.76" not in by_load[1]


def test_the_supply_stops_once_it_averages_below_its_minimum_for_a_second() -> None:
    weak = Supply(voltage=11.0, resistance=0.5)  # 9 V at 4 A: the idle 0.15 A plus 2.2 A x 1.8 of load
    loads = np.full((2000, 3), 0.3)
    assert stop(loads, supply=weak) is None  # 0.9 of load: 9.94 V
    loads[1200:, :] = 0.6  # 1.8 of load: 8.95 V from step 1200 on
    step, why = stop(loads, supply=weak) or (None, "")
    # the 1 s window (200 steps) averages below 9 V once 189 of its steps are at 8.95 V
    high, low = (float(weak.bus_voltage(3, x)) for x in (0.9, 1.8))
    needed = int(np.floor(200 * (high - 9.0) / (high - low))) + 1
    assert needed == 189 and step == 1200 + needed - 1
    assert "low-voltage stop at t = 6.9 s: the supply averaged 9.00 V over 1 s (minimum 9 V)" in why
    assert "4.1 A through 0.5 Ω" in why and why.endswith("fitness: the distance until then")
    assert stop(loads, supply=Supply()) is None  # the shipped supply: 11.6 V
    early = np.full((2000, 3), 0.3)
    early[: int(SETTLE_S / DT)] = 1.0  # the evaluation's start (servos jumping to the first goals)
    assert stop(early, supply=weak) is None
    older = dataclasses.replace(BY_LOAD, sag_window_s=None)  # a run stored before the window
    assert (stop(loads, supply=weak, protection=older) or (0, ""))[0] == 1200


def test_a_stance_dips_the_supply_without_a_stop_but_not_below_the_servos_own_alarm() -> None:
    weak = Supply(voltage=11.0, resistance=0.5)
    loads = np.full((2000, 3), 0.3)
    steps = np.arange(2000)
    loads[(steps % 200) < 60, :] = 0.8  # 0.3 s of every second at 2.4 of load: 8.3 V
    assert float(weak.bus_voltage(3, 2.4)) < 9.0 and stop(loads, supply=weak) is None
    thin = Supply(voltage=11.0, resistance=1.5)  # the same dips reach 2.9 V, under the AX's 6.0 V alarm
    step, why = stop(loads, supply=thin) or (None, "")
    assert BY_LOAD.alarm_v == 6.0 and step == int(SETTLE_S / DT)  # the first dip watched
    assert "the supply sagged to 2.9 V (the servos' own alarm at 6 V)" in why


@pytest.mark.parametrize("seed", range(5))
def test_the_bench_and_the_evaluation_stop_on_the_same_read(seed: int) -> None:
    """One rule: the bench's per-read watch and the evaluation's whole-play search agree."""
    from modbot.hardware.supply_sag import SagWatch, first_sag

    rng = np.random.default_rng(seed)
    times = np.cumsum(rng.uniform(0.005, 0.05, 400))
    volts = 9.6 + 0.8 * np.sin(times * rng.uniform(0.5, 4.0)) + rng.normal(0.0, 0.3, times.size)
    volts[rng.integers(100, 400)] -= rng.uniform(0.0, 4.0)
    watch = SagWatch(9.0, 6.0, 1.0)
    per_read = next((k for k, (t, v) in enumerate(zip(times, volts, strict=True)) if watch.add(t, v)), None)
    assert per_read is not None  # each trace stops (seed 1 on the alarm): agreeing on "never" proves nothing
    assert per_read == first_sag(times, volts, 9.0, 6.0, 1.0)


def test_the_overload_alarm_trips_after_a_second_at_the_limit_without_moving() -> None:
    loads = np.full((2000, 3), 0.4)
    speeds = np.full((2000, 3), 0.5)
    loads[600:, 1], speeds[600:, 1] = 1.0, 0.0  # joint 2 stalls from step 600
    step, why = stop(loads, speeds) or (None, "")
    assert step == 600 + 200 - 1  # 200 steps of 5 ms at the limit
    assert "joint 2's overload alarm stops it at t = 4.0 s: it pushed at its torque limit without moving for 1 s" in why


@pytest.mark.parametrize(
    ("what", "at", "speed"),
    [
        ("a stance that pushes for 0.6 s and lets go", "stance", 0.0),
        ("a joint at its limit that still moves", "always", 0.01),
        ("a joint just under its limit", "under", 0.0),
    ],
)
def test_what_is_no_stall_never_trips_the_alarm(what: str, at: str, speed: float) -> None:
    loads = np.full((4000, 3), 0.2)
    steps = np.arange(4000)
    if at == "stance":
        loads[(steps % 200) < 120, 0] = 1.0  # 0.6 s of every second
    elif at == "always":
        loads[:, 0] = 1.0
    else:
        loads[:, 0] = OVERLOAD_AT_LIMIT - 1e-4
    assert stop(loads, np.full((4000, 3), speed)) is None, what


def test_a_limp_joint_pushes_nothing_and_the_earliest_cause_is_the_stop() -> None:
    torques = np.zeros((2000, 3))
    limits = np.array([0.0, 1.8, 1.8])  # joint 1 has no torque (limp): no stall
    found = stop_step(PROTECTION, np.hstack([torques, torques]), limits, SERVO, dt=DT, supply=Supply())
    assert found is None
    loads = np.full((2000, 3), 0.6)
    speeds = np.full((2000, 3), 0.5)
    loads[400:, 2], speeds[400:, 2] = 1.0, 0.0  # stalls at step 400 (alarm at 599)
    sagging = Supply(voltage=11.0, resistance=0.5)
    both = stop(loads, speeds, supply=sagging)
    assert both is not None and both[0] == int(SETTLE_S / DT) + 200 and "low-voltage" in both[1]  # a whole second
    assert (stop(loads, speeds) or (0, ""))[1].startswith("joint 3's overload alarm")


walker = two_legs


def test_a_gait_on_a_weak_supply_scores_its_distance_until_the_sag() -> None:
    settings = EvalSettings(warmup=0.5, duration=3.0, protection=PROTECTION)
    free = evaluate(walker(), settings)
    assert free.reason == "" and free.fitness is not None and free.fitness > 0.01
    # the walker's light gait draws little by its duty: a supply this weak stops it all the same
    weak = parse_world({"supply": {"voltage": 9.1, "resistance": 2.0}}, "w")
    sagged = evaluate(walker(), dataclasses.replace(settings, world=weak))
    assert sagged.noted and "the bench's low-voltage stop at t = 1.3 s" in sagged.reason  # 1 s after the start's
    assert sagged.fitness is not None and 0.0 < sagged.fitness < free.fitness / 2  # the window until the stop
    assert evaluate(walker(), dataclasses.replace(settings, world=weak, protection=None)) == free
    older = dataclasses.replace(PROTECTION, min_voltage_v=None, overload_s=None)  # a run stored before them
    assert evaluate(walker(), dataclasses.replace(settings, world=weak, protection=older)) == free


def test_score_stopped_zero_scores_a_stopped_gait_nothing_and_a_free_one_its_distance() -> None:
    """`evaluation.score_stopped: zero`: only a gait that runs to its end scores; in K worlds a
    stop in one of them is 0 m there (the lower half of two is then 0)."""
    settings = EvalSettings(warmup=0.5, duration=3.0, protection=PROTECTION)
    zero = dataclasses.replace(PROTECTION, score_stopped="zero")
    weak = parse_world({"supply": {"voltage": 9.1, "resistance": 2.0}}, "w")
    sagged = evaluate(walker(), dataclasses.replace(settings, world=weak, protection=zero))
    assert sagged.fitness == 0.0 and "the bench's low-voltage stop at t = 1.3 s" in sagged.reason
    assert sagged.reason.endswith("fitness: 0 m (score_stopped: zero, only a gait that runs to its end scores)")
    free = evaluate(walker(), settings)
    assert evaluate(walker(), dataclasses.replace(settings, protection=zero)) == free  # nothing stops it
    both = dataclasses.replace(settings, protection=zero, worlds=(World(), weak))
    robust = evaluate(walker(), both)
    assert robust.fitness == 0.0 and robust.reason.startswith("stopped in 1 of 2 worlds (world 2: ")
    kept = evaluate(walker(), dataclasses.replace(both, protection=PROTECTION))
    assert kept.fitness is not None and 0.0 < kept.fitness < free.fitness  # the distance until the sag


def test_score_stopped_is_stored_keyed_and_checked_where_it_enters() -> None:
    config = resolve_config("map-elites", {"evaluation": {"score_stopped": "zero"}}, new_run=True)
    p = config.evaluation.protection
    assert p is not None and p.score_stopped == "zero" and p.min_voltage_v == 9.0 and p.watch_ramp
    stored = config.to_dict()
    assert stored["evaluation"]["score_stopped"] == "zero"
    again = resolve_config("map-elites", stored, source="run.sqlite")
    assert again.to_dict() == stored and again.evaluation.protection == p
    default = resolve_config("map-elites", {}, new_run=True)
    assert "score_stopped" not in default.to_dict()["evaluation"]  # stored runs keep their form and keys
    assert default.evaluation.protection is not None and default.evaluation.protection.score_stopped == "distance"
    keys = [canonical_settings(c.evaluation.settings()) for c in (config, default)]
    assert '"score_stopped":"zero"' in keys[0] and "score_stopped" not in keys[1]
    for bad, words in (
        ({"score_stopped": "half"}, "'evaluation.score_stopped' must be one of distance, zero, got 'half'"),
        ({"score_stopped": True}, "'evaluation.score_stopped' must be one of distance, zero"),
        ({"score_stopped": "zero", "protection": False}, "this evaluation has no protection"),
    ):
        with pytest.raises(ConfigError) as info:
            resolve_config("map-elites", {"evaluation": bad}, source="c.yaml", new_run=True)
        assert words in str(info.value) and str(info.value).startswith("c.yaml: ") and "\n" not in str(info.value)


def test_the_twin_reads_the_supply_the_evaluation_stops_on() -> None:
    """The twin's bus voltage is the supply's law at the twin's own loads."""
    world = World(supply=Supply(voltage=10.0, resistance=0.4))
    clock = VirtualClock(tick=0.0)
    bench = build_twin(robot_from_genome(walker()), world, clock)
    servos, tw = bench.servos(), bench.twin
    for s in servos:
        address, size = s.model.field("torque_enable")
        s.write(address, (1).to_bytes(size, "little"))
    readings_v = []
    for _ in range(40):
        clock.advance(0.02)
        servos[0].update()
        duty = np.clip(tw.force / tw._stall, -1.0, 1.0)
        draw = Supply.draw(duty, tw.data.qvel[tw.built.dof_adr] / tw.built.servo.no_load_speed).sum()
        by_load = float(world.supply.bus_voltage(tw.n, np.abs(duty).sum()))
        readings_v.append((tw.bus_voltage, float(world.supply.bus_voltage(tw.n, draw)), by_load))
    assert all(abs(a - b) < 1e-12 for a, b, _ in readings_v)
    assert min(a for a, _, _ in readings_v) < 10.0 - 0.4 * 2 * 0.05  # it sagged under load, not only at idle
    assert max(a - c for a, _, c in readings_v) > 0.05  # and by the duty: less than every |load| would draw


def test_a_new_runs_config_has_the_whole_protection_and_an_older_one_keeps_its_own() -> None:
    config = resolve_config("map-elites", {}, new_run=True)
    p = config.evaluation.protection
    assert p is not None and (p.min_voltage_v, p.sag_window_s, p.overload_s) == (9.0, 1.0, 1.0)
    stored = config.to_dict()["evaluation"]["protection"]
    assert stored["min_voltage_v"] == 9.0 and stored["overload_s"] == 1.0 and stored["sag_window_s"] == 1.0
    single = {"evaluation": {"protection": {k: v for k, v in stored.items() if k != "sag_window_s"}}}
    stepwise = resolve_config("map-elites", single).evaluation.protection  # stored before the window
    assert stepwise is not None and stepwise.sag_window_s is None and stepwise.min_voltage_v == 9.0
    assert "sag_window_s" not in resolve_config("map-elites", single).to_dict()["evaluation"]["protection"]
    assert canonical_settings(EvalSettings(protection=stepwise)) != canonical_settings(EvalSettings(protection=p))
    older = {"evaluation": {"protection": {k: stored[k] for k in ("stop_c", "start_c", "rise_c", "time_s")}}}
    old = resolve_config("map-elites", older).evaluation.protection
    assert old is not None and old.min_voltage_v is None and old.overload_s is None
    assert "min_voltage_v" not in resolve_config("map-elites", older).to_dict()["evaluation"]["protection"]
    keys = {canonical_settings(EvalSettings(protection=q)) for q in (p, old)}
    assert len(keys) == 2  # results simulated with the voltage and the alarm are not reused without
    thermal_only = canonical_settings(EvalSettings(protection=old))
    assert '"protection":{"model":{"rise_c":225.0,"time_s":480.0},"start_c":32.0,"stop_c":70.0}' in thermal_only
    assert p.watch_ramp and stored["watch_ramp"] is True  # a new run watches the ramp too
    unwatched = {"evaluation": {"protection": {k: v for k, v in stored.items() if k != "watch_ramp"}}}
    before = resolve_config("map-elites", unwatched)
    q = before.evaluation.protection
    assert q is not None and not q.watch_ramp and "watch_ramp" not in before.to_dict()["evaluation"]["protection"]
    assert canonical_settings(EvalSettings(protection=q)) != canonical_settings(EvalSettings(protection=p))
    assert '"watch_ramp"' not in canonical_settings(EvalSettings(protection=q))  # its results keep their keys
    assert p.supply_law == "duty" and stored["supply_law"] == "duty"  # a new run's servos draw by their duty
    by_load = {"evaluation": {"protection": {k: v for k, v in stored.items() if k != "supply_law"}}}
    r = resolve_config("map-elites", by_load).evaluation.protection  # stored before it
    assert r is not None and r.supply_law == "load" and r.watch_ramp
    assert "supply_law" not in resolve_config("map-elites", by_load).to_dict()["evaluation"]["protection"]
    assert '"supply_law"' not in canonical_settings(EvalSettings(protection=r))  # its results keep their keys
    assert canonical_settings(EvalSettings(protection=r)) != canonical_settings(EvalSettings(protection=p))
    given = {"evaluation": {"protection": {**stored, "supply_law": "load"}}}
    assert resolve_config("map-elites", given).evaluation.protection == r  # how to go on as it began
    with pytest.raises(ConfigError) as info:
        resolve_config("map-elites", {"evaluation": {"protection": {**stored, "supply_law": "amps"}}}, source="c.yaml")
    assert "supply_law" in str(info.value) and "\n" not in str(info.value)


def watched(protection: BenchProtection, gait: np.ndarray, ramp: np.ndarray) -> tuple[int, str] | None:
    """The stop of these sensor columns after the bench's start (watched from the first read)."""
    return stop_step(protection, gait, LIMITS, SERVO, dt=DT, supply=SHIPPED, settle_s=0.0, ramp=ramp)


def test_the_overload_alarm_is_watched_through_the_benchs_ramp() -> None:
    """A servo's firmware raises its alarm whether or not the bench reads: a stall in the ramp
    stops the play at the gait's first step, and one that began there counts on into the gait."""
    ramp = readings(np.full((300, 3), 0.4))
    ramp[100:, 1], ramp[100:, 4] = LIMITS[1], 0.0  # joint 2 stalls 0.5 s into a 1.5 s ramp
    gait = readings(np.full((2000, 3), 0.4))
    found = watched(PROTECTION, gait, ramp)
    assert PROTECTION.watch_ramp and found is not None and found[0] == 0
    assert "joint 2's overload alarm stops it before its gait begins" in found[1]
    assert "without moving for 1 s, 1.5 s into the bench's ramp to the start pose" in found[1]
    late = ramp.copy()
    late[:250, 1], late[:250, 4] = 0.4 * LIMITS[1], 0.5  # the last 0.25 s of the ramp stalled
    stalled = gait.copy()
    stalled[:, 1], stalled[:, 4] = LIMITS[1], 0.0
    found = watched(PROTECTION, stalled, late)
    assert found is not None and found[0] == 200 - 50 - 1 and "at t = 0.8 s" in found[1]
    unwatched = dataclasses.replace(PROTECTION, watch_ramp=False)  # a run stored before it
    assert watched(unwatched, gait, ramp) is None


def test_a_robot_its_servos_cannot_lift_scores_nothing_as_the_twin_stops_it_after_the_ramp(tmp_path: Path) -> None:
    """The evaluation with the shipped bench's path and the twin with its config agree: the
    bench stops the play at its first write after the ramp, the evaluation before the gait."""
    import yaml

    from modbot.deploy.plays import BenchPlay
    from modbot.deploy.session import play_on_hardware
    from modbot.errors import HardwareError
    from modbot.genome.io import genome_from_dict
    from modbot.hardware.config import parse_hardware_config
    from modbot.hardware.emulator import FakeSerialFactory
    from modbot.hardware.emulator.timing import BusTiming
    from modbot.hardware.pacing import VirtualClock as PacingClock
    from modbot.simulation.bench_start import BenchStart

    genome = genome_from_dict({"format": "modbot-genome", "version": 1, "robot": SLUMPED})
    robot = robot_from_genome(genome)
    doc = yaml.safe_load((ROOT / "hardware_configs" / "emerge_ax18a_u2d2.yaml").read_text())
    doc.update(port="twin", servos=[{"id": j.servo_id} for j in robot.joints])
    config = parse_hardware_config(doc, "shipped")
    speed, torque = config.register_limits()
    world = parse_world({"servo": {"scale": {"stall_torque": 0.6}}}, "weak")
    settings = EvalSettings(
        warmup=2.0, duration=4.0, protection=PROTECTION, start=BenchStart(), world=world,
        control=ControlPath(config.control_rate_hz, 0.02, speed, torque),
    )  # fmt: skip
    result = evaluate(genome, settings)
    assert result.fitness == 0.0 and "overload alarm stops it before its gait begins" in result.reason
    unwatched = evaluate(
        genome, dataclasses.replace(settings, protection=dataclasses.replace(PROTECTION, watch_ramp=False))
    )
    assert unwatched.reason == "" and unwatched.fitness is not None and unwatched.fitness > 0.0
    clock = PacingClock()
    bench = build_twin(robot, world, clock, timing=BusTiming(latency_s=config.latency_ms / 1000.0))
    play = BenchPlay(robot=robot, port="twin", config=config, duration=2.0, recording=tmp_path / "r.rrd")
    with pytest.raises(HardwareError) as stopped:  # at the first write after the ramp
        play_on_hardware(play, serial_factory=FakeSerialFactory(bench.bus, clock=clock), clock=clock)
    assert not any(s.torque_enabled for s in bench.servos())
    words = str(stopped.value)
    assert re.search(
        r"ID \d reports overload \(write moving_speed\) during the ramp to the start pose: it pushed", words
    )
    assert "it cannot lift the robot there; set the robot in its start pose by hand" in words and "\n" not in words
