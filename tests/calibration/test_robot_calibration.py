"""Robot-level calibration (issue 22): `calibrate --robot` fits the floor and the servo under
load to plays recorded on the bench twin in a world the test knows, and must recover it.

The plays are real `play_on_hardware` plays on the in-process twin (a virtual clock, so
nothing depends on the machine): the goals and measured angles are what the bus carried,
and the twin's ground truth stands in for the camera, written into the recording exactly
where the camera's track goes (`PlayRecorder.log_root_track`, at 15 frames a second). The
robot is a 2-joint inchworm; its gaits share its body, so they are plays of one robot.

The floor's friction shows only where the robot slips: with the genome's gaits (at most
2 rad/s) a 2-joint robot hardly slips in 3 s (its distance changes by a few per cent between
friction x 0.3 and x 1), so the friction is recovered from faster gaits (5 to 7 rad/s, outside
the genome's range, hence robots in memory and the Python API), and the command is tested on
gaits inside the range (a robot file), where it must recover the servo.

Tolerances: the twin holds its robot at rest on the floor before the play as a bench does,
but not in exactly the state the replay starts from (a second in the start pose), and a
walking robot's contacts amplify that difference (the replay with the true world itself is
off by 3 to 11 mm of path): the fit finds the true no-load speed to a few per cent, while the
floor's friction, which shows only through the path, comes out within the grid's step of
the truth (x 0.6 for x 0.5 here). So: no_load_speed within 10 %, friction within 40 %.
A dead time is fitted on the physics step grid (5 ms) and must come back within one step (it
comes back exact, 20 ms: the replay and the twin both act on a goal from the step boundary
nearest its arrival, so only the grid's quantisation is left), the modules' mass factor within
10 % (x 1.12 for x 1.2: a 2-joint robot's weight shows only in how its joints sag and lag).
"""

from __future__ import annotations

import dataclasses
import json
import math
from pathlib import Path

import numpy as np
import pytest

from helpers import assert_one_line_error, run_main
from modbot.calibration.robot import calibrate_from_recordings, split_plays, world_document
from modbot.calibration.robot_fit import RobotProblem, World, load_world, parse_world, play_errors
from modbot.deploy.camera import CameraOutcome, PlayCamera
from modbot.deploy.play_file import read_play
from modbot.deploy.plays import BenchPlay
from modbot.deploy.recording import PlayRecorder
from modbot.deploy.session import play_on_hardware
from modbot.genome.tree import Genome, rect, servo
from modbot.hardware.config import HardwareConfig, parse_hardware_config
from modbot.hardware.emulator import FakeSerialFactory
from modbot.hardware.pacing import VirtualClock
from modbot.robot.file import RobotFile, robot_from_genome, save_robot_file
from modbot.simulation.world_distribution import load_world_distribution
from modbot.twin.build import TwinBench, build_twin

KNOWN = {"floor": {"friction_scale": 0.5}, "servo": {"scale": {"no_load_speed": 0.7}}}
LATE_HEAVY = {"mass": {"scale": 1.2}, "servo": {"actuator": {"delay": 0.02}}}
FAST = (
    ((1.0, 6.0, 0.0, 0.0), (0.8, 6.0, 1.5, 0.0)),
    ((0.9, 5.0, 0.5, 0.2), (1.0, 5.0, 2.5, 0.0)),
    ((1.1, 7.0, 0.0, -0.1), (0.7, 7.0, 1.0, 0.1)),
)
#: Gaits inside the genome's ranges, on a body that does not tumble (the orientations 3, 1).
SLOW = (
    ((1.5, 2.0, 0.0, 0.0), (1.2, 2.0, 2.5, 0.0)),
    ((1.2, 2.0, 0.5, 0.2), (1.5, 2.0, 1.0, 0.0)),
)
SECONDS = 3.0
CONFIG = parse_hardware_config(
    {"port": "bench0", "model": "AX-18A", "latency_ms": 1, "servos": [{"id": 1}, {"id": 2}]}, "bench.yaml"
)


def inchworm(gait: int = 0, *, slow: bool = False) -> RobotFile:
    """A cube with a servo and a cube on each side along x (IDs 1, 2): it pushes itself along."""
    a, b = (SLOW if slow else FAST)[gait]
    o1, o2 = (3, 1) if slow else (1, 0)
    return robot_from_genome(
        Genome(rect(0, **{"+x": servo(a, o1, **{"+x": rect()}), "-x": servo(b, o2, **{"+x": rect()})}))
    )


class TruthCamera(PlayCamera):
    """The twin's ground truth as the camera's track: the root's XY at 15 frames a second, on
    the play's clock (the offset from the ticks, as a camera's)."""

    def __init__(self, bench: TwinBench, clock: VirtualClock) -> None:  # no video source to open
        self._clock, self._samples, self.source, self.bench = clock, [], "twin truth", bench
        self._last_tick = -math.inf

    def start(self) -> None:
        pass

    def finish(self, recorder: PlayRecorder | None = None) -> CameraOutcome:
        offset = min(self._samples)
        twin = self.bench.twin
        rows = np.array(twin.truth)
        assert twin.truth_start is not None
        t = rows[:, 0] + twin.truth_start + twin._origin - offset  # truth clock -> host clock -> play time
        frames = np.flatnonzero(t >= 0)[::7]  # 100 Hz -> ~15 fps
        assert recorder is not None
        recorder.log_root_track(t[frames], rows[frames, 1], rows[frames, 2], rows[frames, 4], np.ones(frames.size))
        return CameraOutcome(self.source, None, None, offset, 0.0, "twin truth", frames.size, frames.size, None)


#: A bench that writes a speed and a torque limit the slow gaits run into (up to 3 rad/s).
LIMITED = parse_hardware_config(
    {
        "port": "bench0", "model": "AX-18A", "latency_ms": 1, "servos": [{"id": 1}, {"id": 2}],
        "speed_limit": 1.5, "torque_limit": 0.5,
    },
    "limited.yaml",
)  # fmt: skip


def record(robot: RobotFile, world: World, path: Path, *, camera: bool = True, config: HardwareConfig = CONFIG) -> Path:
    """Play `robot` on the twin in `world` (at rest on the floor first, as on a bench)."""
    clock = VirtualClock(tick=1e-6)
    bench = build_twin(robot, world, clock)
    clock.advance(1.0)
    bench.twin.advance()
    play = BenchPlay(robot=robot, port="bench0", config=config, duration=SECONDS, recording=path, ramp_speed=5.0)
    play_on_hardware(
        play, serial_factory=FakeSerialFactory(bench.bus, clock=clock), clock=clock,
        camera=TruthCamera(bench, clock) if camera else None,
    )  # fmt: skip
    return path


@pytest.fixture(scope="module")
def known(tmp_path_factory: pytest.TempPathFactory) -> list[Path]:
    """Fast plays in the known world."""
    d = tmp_path_factory.mktemp("known")
    world = parse_world(KNOWN, "known")
    return [record(inchworm(k), world, d / f"play{k}.rrd") for k in range(len(FAST))]


@pytest.fixture(scope="module")
def genome_plays(tmp_path_factory: pytest.TempPathFactory) -> list[Path]:
    """Plays of gaits inside the genome's ranges in the known world."""
    d = tmp_path_factory.mktemp("genome")
    world = parse_world(KNOWN, "known")
    return [record(inchworm(k, slow=True), world, d / f"play{k}.rrd") for k in range(len(SLOW))]


def test_a_play_records_what_its_replay_needs(known: list[Path]) -> None:
    play = read_play(known[0], inchworm(0))
    assert play.has_sent and play.ramp_s is not None
    assert play.speed_limit is None and play.torque_limit is None  # CONFIG writes neither
    ticks = int(round(SECONDS * CONFIG.control_rate_hz))
    assert abs(play.times.size - ticks) <= 1 and play.commanded.shape == (play.times.size, 2)
    assert np.all(play.sent >= play.times) and np.all(play.sent - play.times < 0.02)  # written after computed
    assert [t.size for t in play.sample_times] == [play.times.size] * 2
    assert play.track is not None
    t, x, y = play.track
    assert t[0] >= 0 and t[-1] > SECONDS - 0.2 and 40 <= t.size <= 50  # 15 fps over the play
    assert float(np.hypot(x[-1] - x[0], y[-1] - y[0])) > 0.1  # the inchworm walked


@pytest.mark.slow
def test_the_fit_recovers_the_known_floor_and_servo(known: list[Path]) -> None:
    robots = [inchworm(k) for k in range(len(FAST))]
    calibration = calibrate_from_recordings(list(zip(robots[:2], known[:2])), [(robots[2], known[2])])
    values = calibration.fit.values
    assert 0.5 / 1.4 <= values["friction"] <= 0.5 * 1.4
    assert values["no_load_speed"] == pytest.approx(0.7, rel=0.1)
    assert 0.7 <= values["stall_torque"] <= 1.4
    held = calibration.plays[2]
    assert not held.fitted and held.after.joints_rms < held.before.joints_rms / 3  # the play the fit never saw
    assert calibration.fit.cost_after < calibration.fit.cost_before / 10
    # what it cannot tell apart (issue 31): every key's interval holds the twin's true value here
    spread = calibration.uncertainty
    assert spread is not None and set(spread.interval) == set(values)
    truth = {"friction": 0.5, "no_load_speed": 0.7, "stall_torque": 1.0, "mass": 1.0, "delay": 0.0, "deadband": 0.0}
    for key, (lo, hi) in spread.interval.items():
        assert lo <= values[key] <= hi and lo <= truth[key] <= hi, (key, lo, hi)
    assert ("mass", "stall_torque") in spread.correlation and all(-1 <= c <= 1 for c in spread.correlation.values())
    lines = spread.lines(values)
    assert lines[0].startswith("uncertainty (+-2 sd): friction ")


@pytest.fixture(scope="module")
def late_heavy(tmp_path_factory: pytest.TempPathFactory) -> list[Path]:
    """Plays of gaits inside the genome's ranges in a world with a dead time and heavier modules."""
    d = tmp_path_factory.mktemp("late")
    world = parse_world(LATE_HEAVY, "late and heavy")
    return [record(inchworm(k, slow=True), world, d / f"play{k}.rrd") for k in range(len(SLOW))]


@pytest.mark.slow
def test_the_fit_recovers_a_known_dead_time_and_mass(late_heavy: list[Path], tmp_path: Path) -> None:
    robots = [inchworm(k, slow=True) for k in range(len(SLOW))]
    calibration = calibrate_from_recordings(
        list(zip(robots[:1], late_heavy[:1])), [(robots[1], late_heavy[1])], keys=("mass", "delay"), max_evaluations=8
    )
    values = calibration.fit.values
    assert values["delay"] == pytest.approx(0.02, abs=0.005 + 1e-9)  # on the 5 ms step grid, within one step
    assert values["mass"] == pytest.approx(1.2, rel=0.1)
    held = calibration.plays[1]
    assert not held.fitted and held.after.joints_rms < held.before.joints_rms / 2
    doc = world_document(values)  # what calibrate --robot writes, read back as --world reads it
    world = parse_world(doc, "fitted")
    assert world.actuator["delay"] == pytest.approx(values["delay"]) and world.mass_scale == pytest.approx(
        values["mass"]
    )


@pytest.mark.slow
def test_calibrate_robot_writes_a_world_that_recovers_the_servo(genome_plays: list[Path], tmp_path: Path) -> None:
    robot = save_robot_file(inchworm(0, slow=True), tmp_path / "robot.yaml")
    out = tmp_path / "fitted" / "world.yaml"
    result = run_main("calibrate", "--robot", robot, "--plays", *genome_plays, "--out", out)
    assert result.returncode == 0, result.stderr
    assert "left out to check it: play1.rrd" in result.stdout
    world = load_world(out)  # what --world reads
    assert world.floor_friction is not None and world.servo_scale["no_load_speed"] == pytest.approx(0.7, rel=0.1)
    data = json.loads((tmp_path / "fitted" / "world.data.json").read_text())
    assert data["format"] == "modbot-robot-calibration-data"
    held = [p for p in data["plays"] if not p["fitted"]]
    assert [p["recording"] for p in held] == ["play1.rrd"]
    before, after = held[0]["before"], held[0]["after"]
    assert after["joints_rms_rad"] < before["joints_rms_rad"] / 2  # the play the fit never saw
    assert data["residual"]["cost_after"] < data["residual"]["cost_before"] / 5
    assert len(data["data"]) == 2 and data["data"][1]["track"] is not None
    assert "play1.rrd (held out): joints RMS" in result.stdout and f"--world {out}" in result.stdout
    # the fitted world as the centre of a distribution whose spread is its uncertainty (issue 31)
    assert (
        "uncertainty (+-2 sd): " in result.stdout and f"--worlds {out.with_name('world.worlds.yaml')}" in result.stdout
    )
    spread = load_world_distribution(out.with_name("world.worlds.yaml"))  # what --worlds reads
    assert spread.centre().servo_scale["no_load_speed"] == pytest.approx(world.servo_scale["no_load_speed"], rel=1e-5)
    assert "servo.scale.no_load_speed" in spread.varied() and data["uncertainty"]["interval"]["no_load_speed"]


@pytest.mark.slow
def test_the_shipped_world_fitted_to_plays_in_the_shipped_world_stays_near_one(tmp_path: Path) -> None:
    robots = [inchworm(k, slow=True) for k in (0, 1)]
    plays = [(r, record(r, World(), tmp_path / f"s{k}.rrd")) for k, r in enumerate(robots)]
    calibration = calibrate_from_recordings(plays[:1], plays[1:], max_evaluations=5)
    values = calibration.fit.values
    assert 0.75 <= values["friction"] <= 1.34
    # The replay holds each goal from its own physics-step grid, the twin from its: where the two
    # grids' phase falls (the play's set-up time decides it) moves the fitted no_load_speed
    # between 0.81 and 1.13 (measured over phases; 0.99 only where the goals reach the twin on
    # its step boundaries), a bias of the fit that the bound holds, not hides: a gross error fails
    assert 0.75 <= values["no_load_speed"] <= 1.25 and 0.8 <= values["stall_torque"] <= 1.25
    assert [r.fitted for r in calibration.plays] == [True, False]
    assert calibration.plays[1].before.joints_rms < 0.01  # the replay of the shipped world is the twin's


@pytest.mark.slow
def test_the_bench_registers_are_replayed_not_fitted_into_the_servo(tmp_path: Path) -> None:
    """Plays on a bench whose speed limit (1.5 rad/s; the gaits ask up to 3) binds, in the
    shipped world: the recording says what the bench wrote, the replay applies it (the shipped
    world then replays the twin's joints to under a degree; without the registers it is off
    by a quarter of a radian), and the fitted servo stays near the shipped one instead of
    taking the register's place. It comes out a little slow (x0.78): the twin latches Present
    Position at its last whole physics step, so the angles the bus reads lag the replay by up
    to a step, which the setpoint's steady slew turns into a lag the damping can fit."""
    robots = [inchworm(k, slow=True) for k in (0, 1)]
    plays = [(r, record(r, World(), tmp_path / f"l{k}.rrd", config=LIMITED)) for k, r in enumerate(robots)]
    played = [(r, read_play(p, r)) for r, p in plays]
    # as the AX-18A holds them: 129 units of 0.111 rpm, and 512 of the factory 983
    assert played[0][1].speed_limit == pytest.approx(1.4995, abs=1e-4)
    assert played[0][1].torque_limit == pytest.approx(512 / 983)
    with_registers = play_errors(RobotProblem(played, ("friction",)), World())
    stripped = [(r, dataclasses.replace(p, speed_limit=None, torque_limit=None)) for r, p in played]
    without = play_errors(RobotProblem(stripped, ("friction",)), World())
    assert all(e.joints_rms < 0.015 for e in with_registers)
    assert all(e.joints_rms > 0.1 for e in without)
    calibration = calibrate_from_recordings(plays[:1], plays[1:], max_evaluations=5)
    values = calibration.fit.values
    assert 0.7 <= values["no_load_speed"] <= 1.1 and 0.8 <= values["stall_torque"] <= 1.25


def test_a_play_without_a_camera_track_fits_the_joints_only(tmp_path: Path) -> None:
    blind = record(inchworm(1, slow=True), parse_world(KNOWN, "known"), tmp_path / "blind.rrd", camera=False)
    robot = save_robot_file(inchworm(0, slow=True), tmp_path / "robot.yaml")
    result = run_main(
        "calibrate", "--robot", robot, "--plays", blind, "--out", tmp_path / "w.yaml", "--fit-evaluations", "3"
    )
    assert result.returncode == 0, result.stderr
    assert "blind.rrd: no camera track of the root in the recording; fitting its joint angles only" in result.stdout
    world = load_world(tmp_path / "w.yaml")
    assert world.floor_friction is None and world.servo_scale["no_load_speed"] == pytest.approx(0.7, rel=0.1)


def test_a_recording_of_another_robot_is_refused(genome_plays: list[Path], tmp_path: Path) -> None:
    other = robot_from_genome(Genome(rect(0, **{"+x": servo((0.5, 1.0, 0.0, 0.0), 1, **{"+x": rect()})})))
    robot = save_robot_file(other, tmp_path / "other.yaml")
    result = run_main("calibrate", "--robot", robot, "--plays", genome_plays[0], "--out", tmp_path / "w.yaml")
    assert result.returncode == 2
    assert_one_line_error(result, "a recording of another robot")
    assert not (tmp_path / "w.yaml").exists()


@pytest.mark.slow
def test_plays_of_several_robots_fit_one_world(genome_plays: list[Path], tmp_path: Path) -> None:
    """`--robot A B`: each recording is matched to the robot it records (the inchworm and a
    one-servo robot), the fit sees the plays of both, and a play of a third is refused."""
    slow = save_robot_file(inchworm(0, slow=True), tmp_path / "slow.yaml")
    single = robot_from_genome(Genome(rect(0, **{"+x": servo((1.5, 2.0, 0.0, 0.0), 3, **{"+x": rect()})})))
    fast = save_robot_file(single, tmp_path / "single.yaml")
    (tmp_path / "single").mkdir()
    single_play = record(single, parse_world(KNOWN, "known"), tmp_path / "single" / "play0.rrd")
    out = tmp_path / "w.yaml"
    args = ("calibrate", "--robot", slow, fast, "--plays", genome_plays[0], single_play, "--validate", genome_plays[1])
    result = run_main(*args, "--out", out, "--fit-evaluations", "5")
    assert result.returncode == 0, result.stderr
    assert f"2 play(s) of robot file {slow}, robot file {fast}; left out to check it: play1.rrd" in result.stdout
    data = json.loads((tmp_path / "w.data.json").read_text())
    assert [(p["recording"], p["fitted"]) for p in data["plays"]] == [
        ("play0.rrd", True), ("play0.rrd", True), ("play1.rrd", False)
    ]  # fmt: skip
    assert load_world(out).servo_scale["no_load_speed"] == pytest.approx(0.7, rel=0.15)
    other = save_robot_file(
        robot_from_genome(Genome(rect(0, **{"+x": servo((0.5, 1.0, 0.0, 0.0), 1, **{"+x": rect()})}))),
        tmp_path / "other.yaml",
    )
    refused = run_main("calibrate", "--robot", slow, other, "--plays", single_play, "--out", tmp_path / "x.yaml")
    assert refused.returncode == 2
    assert_one_line_error(refused, f"a recording of another robot (none of robot file {slow}, robot file {other})")
    assert not (tmp_path / "x.yaml").exists()


def test_robot_mode_options_are_checked_before_any_work(genome_plays: list[Path], tmp_path: Path) -> None:
    known = genome_plays
    robot = save_robot_file(inchworm(0, slow=True), tmp_path / "robot.yaml")
    args = ("calibrate", "--robot", robot, "--plays", *known)
    for extra, words in (
        (("--id", "1"), "leave out --id"),
        (("--port", "/dev/ttyUSB0"), "leave out --port"),
        (("--holdout", "2"), "--holdout 2 leaves no play to fit"),
        (("--validate", known[0], "--holdout", "1"), "leave out --holdout"),
    ):
        result = run_main(*args, "--out", tmp_path / "w.yaml", *extra)
        assert result.returncode == 2, (extra, result.stderr)
        assert_one_line_error(result, words)
    result = run_main("calibrate", "--plays", *known, "--out", tmp_path / "w.yaml")
    assert result.returncode == 2
    assert_one_line_error(result, "go with --robot")
    assert not list(tmp_path.glob("w*"))


def test_the_command_line_fits_what_the_library_fits_by_default() -> None:
    from modbot.calibration.robot_fit import DEFAULT_KEYS
    from modbot.cli.calibrate import DEFAULT_ROBOT_KEYS  # kept apart so that the CLI starts without scipy

    assert DEFAULT_ROBOT_KEYS == DEFAULT_KEYS


def test_one_play_no_world_replays_does_not_decide_the_fit() -> None:
    """The per-play Cauchy loss: a well-replayed play weighs as its squares, a diverged one
    (cost 100, say) as about 4.6 instead of 100."""
    from modbot.calibration.robot_fit import ROBUST_SCALE, _robust

    assert ROBUST_SCALE == 1.0
    small = np.full(4, 0.05)
    np.testing.assert_allclose(np.sum(_robust(small) ** 2), np.log1p(np.sum(small**2)))
    assert np.sum(_robust(small) ** 2) == pytest.approx(np.sum(small**2), rel=0.01)
    big = np.full(4, 5.0)
    assert np.sum(_robust(big) ** 2) == pytest.approx(np.log1p(100.0))
    np.testing.assert_array_equal(_robust(np.zeros(3)), np.zeros(3))


def test_plays_left_out_are_the_last_or_the_validated_ones() -> None:
    a, b, c, v = (Path(n) for n in ("a.rrd", "b.rrd", "c.rrd", "v.rrd"))
    assert split_plays([a], [], None) == ([a], [])
    assert split_plays([a, b, c], [], None) == ([a, b], [c])
    assert split_plays([a, b, c], [], 2) == ([a], [b, c])
    assert split_plays([a, b], [], 0) == ([a, b], [])
    assert split_plays([a, b], [v], None) == ([a, b], [v])


@pytest.mark.parametrize(
    "facts",
    [
        '{"format": "modbot-play", "ramp_s": 1.0, "torque_limit": 1.5}',
        '{"format": "modbot-play", "ramp_s": 1.0, "speed_limit_rad_s": "fast"}',
        '{"format": "modbot-play", "ramp_s": 1.0, "speed_limit_rad_s": NaN}',
        '{"format": "modbot-play", "ramp_s": 1.0, "speed_limit_rad_s": true}',
        '["not", "a", "mapping"]',
        '{"format": "modbot-play", "ramp_s": 1.0, "last_tick_s": "late"}',
        '{"format": "modbot-play", "ramp_s": 1.0, "last_tick_s": Infinity}',
    ],
)
def test_a_play_whose_register_facts_are_not_numbers_in_range_is_one_line(facts: str) -> None:
    from modbot.deploy.play_file import _facts
    from modbot.errors import ModbotError

    with pytest.raises(ModbotError, match=r"^rec\.rrd: its real/play document is not a modbot play's$"):
        _facts(Path("rec.rrd"), {"real/play": facts}, "real")
    assert _facts(Path("rec.rrd"), {"real/play": '{"format": "modbot-play", "ramp_s": 1.0}'}, "real") == (
        1.0,
        None,
        None,
        None,
    )
    last = '{"format": "modbot-play", "ramp_s": 1.0, "last_tick_s": 3.9851809999948955}'
    assert _facts(Path("rec.rrd"), {"real/play": last}, "real")[3] == 3.9851809999948955


def test_a_recording_cut_short_is_one_modbot_warning_and_nothing_of_rerun_reaches_stderr(
    tmp_path: Path, capfd: pytest.CaptureFixture[str]
) -> None:
    """Issue 33: a truncated .rrd that still decodes is fitted with one `modbot: warning:` line;
    one cut inside a message is refused in one line, or (a newer reader) fitted as far as it
    decodes with that one warning; the reader's RerunWarning (with its source line) and the Rust
    SDK's log lines are silenced either way."""
    whole = record(inchworm(1, slow=True), World(), tmp_path / "whole.rrd", camera=False)
    robot = save_robot_file(inchworm(0, slow=True), tmp_path / "robot.yaml")
    data = whole.read_bytes()
    cut = tmp_path / "cut.rrd"
    for lost in range(4, 64, 4):  # the footer (its end) gone: what is left decodes
        cut.write_bytes(data[:-lost])
        try:
            read_play(cut, inchworm(0, slow=True))
            break
        except Exception:  # noqa: BLE001 - a cut inside the last message: try a longer one
            continue
    capfd.readouterr()
    args = ("calibrate", "--robot", robot, "--plays", cut, "--out", tmp_path / "w.yaml", "--fit-evaluations", "3")
    result = run_main(*args)
    assert result.returncode == 0, result.stderr
    lines = result.stderr.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("modbot: warning: ") and "cut short" in lines[0], result.stderr
    seen = capfd.readouterr()
    assert "RerunWarning" not in seen.err + seen.out and "WARN" not in seen.err and "\x1b[" not in seen.err
    half = tmp_path / "half.rrd"
    half.write_bytes(data[: len(data) // 2])
    result = run_main("calibrate", "--robot", robot, "--plays", half, "--out", tmp_path / "x.yaml")
    # rerun-sdk 0.41 cannot decode half a file; newer ones decode its chunks up to the cut, and
    # where the cut falls among them depends on when the recorder flushed (wall-clock batches):
    # without the play's own description it is refused, with it the part is fitted, cut short
    if result.returncode == 2:
        line = assert_one_line_error(result, "half.rrd: not a")
        assert "not a readable Rerun recording" in line or "not a recording of a bench play" in line, line
        assert not (tmp_path / "x.yaml").exists()
    else:
        assert result.returncode == 0, result.stderr
        (line,) = result.stderr.strip().splitlines()
        assert line.startswith("modbot: warning: ") and "half.rrd" in line and "cut short" in line, line
        assert (tmp_path / "x.yaml").exists()
    assert "RerunWarning" not in result.stderr and "\x1b[" not in result.stderr and "WARN" not in result.stderr
    seen = capfd.readouterr()
    assert "RerunWarning" not in seen.err and "\x1b[" not in seen.err


def test_a_folder_given_as_a_recording_is_one_line_saying_it_cannot_be_read(tmp_path: Path) -> None:
    robot = save_robot_file(inchworm(0, slow=True), tmp_path / "robot.yaml")
    (tmp_path / "plays").mkdir()
    result = run_main("calibrate", "--robot", robot, "--plays", tmp_path / "plays", "--out", tmp_path / "w.yaml")
    assert result.returncode == 2
    line = assert_one_line_error(result, "cannot read the recording", "plays: it is a folder, not a recording")
    assert "write" not in line
