"""Play a robot file: on the Dynamixel bus of a bench, or through the MuJoCo backend.

Both go through the same playback loop and the same clamped wave controller; both record
the same joint streams to Rerun. On a bench the bus budget is worked out and said before
anything moves (baud, return delay, the adapter's latency, protocol, servos): the play
then runs at the rate and read-back the bus can carry, or is refused with --strict-rate.
The recording is closed (flushed and renamed into place) on every exit path, so a play cut
short by Ctrl-C, SIGTERM or a fault leaves a valid file of what happened; the stop signals
are held off while it closes.
"""

from __future__ import annotations

import dataclasses
import json
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from modbot.control.wave import WaveController
from modbot.deploy.camera import CameraOutcome, PlayWatcher
from modbot.deploy.plays import BenchPlay, SimPlay
from modbot.deploy.recording import PlayRecorder
from modbot.deploy.sim_replay import (
    JointGap,
    SimReplay,
    TwinReplayError,
    fetch_twin_start,
    replay_log,
    sim_vs_real,
)
from modbot.errors import ModbotError
from modbot.events import SILENT, Events
from modbot.hardware.bus import JointState, ServoBus
from modbot.hardware.channels import ServoChannel
from modbot.hardware.config import HardwareConfig
from modbot.hardware.dynamixel.adapter import read_latency_timer
from modbot.hardware.dynamixel.port import SerialFactory
from modbot.hardware.pacing import Clock
from modbot.hardware.playback.budget import RatePlan, bus_budget, plan_rate
from modbot.hardware.playback.clipping import gait_clipping
from modbot.hardware.playback.loop import PlaybackLog, PlayOptions
from modbot.hardware.playback.loop import play as run_playback
from modbot.hardware.playback.signals import StopSignals
from modbot.hardware.playback.tracking import JointTracking, errors, track
from modbot.hardware.twin_control import TwinControlError
from modbot.robot.channels import expected_models, robot_channels
from modbot.robot.file import RobotFile
from modbot.simulation.bench_start import slumped_state
from modbot.simulation.builder import build_model
from modbot.simulation.bus import MujocoBus
from modbot.simulation.physics import default_physics
from modbot.userfiles import check_output_path, write_output

Say = Callable[[str], None]


@dataclass(frozen=True)
class PlayOutcome:
    """How a play went and where its recording is."""

    log: PlaybackLog
    recording: Path
    warnings: tuple[str, ...]
    root_displacement: float | None = None  # simulation: XY distance from warm-up end to the end
    plan: RatePlan | None = None
    tracking: tuple[JointTracking, ...] = ()  # hardware: commanded vs measured, per joint
    sim_gap: tuple[JointGap, ...] = ()  # --with-sim: simulated vs measured, per joint
    tracking_file: Path | None = None  # the JSON of both, next to the recording
    camera: CameraOutcome | None = None  # --camera: the distance the camera measured (or why not)
    replay: SimReplay | None = None  # --with-sim: the simulated play itself
    transfer_log: Path | None = None  # --camera: the run's transfer log its distance was logged in


def tracking_path(recording: Path) -> Path:
    """Where the tracking of a play goes: next to its recording, `<name>.tracking.json`."""
    return recording.with_name(recording.stem + ".tracking.json")


def _tracking_doc(
    recording: Path,
    tracking: tuple[JointTracking, ...],
    gap: tuple[JointGap, ...],
    servo: str | None,
    replay: SimReplay | None,
) -> dict[str, object]:
    doc: dict[str, object] = {"recording": recording.name, "tracking": [j.to_dict() for j in tracking]}
    if gap:
        sim: dict[str, object] = {"servo": servo or "shipped", "joints": [g.to_dict() for g in gap]}
        if replay is not None:
            sim["start"] = replay.start_dict()  # where the replay started: the measured pose or the twin's
        doc["sim_vs_real"] = sim
    return doc


def _summary(tracking: tuple[JointTracking, ...], gap: tuple[JointGap, ...]) -> str:
    lines = ["| servo | samples | RMS error (rad) | max error (rad) | lag (ms) |", "|---|---|---|---|---|"]
    for j in tracking:
        lag = "-" if j.lag is None else f"{1000 * j.lag:.0f}"
        lines.append(f"| ID {j.servo_id} | {j.samples} | {j.rms:.4f} | {j.max:.4f} | {lag} |")
    if gap:
        lines += ["", "Simulated vs measured:", "", "| servo | samples | RMS (rad) | max (rad) |", "|---|---|---|---|"]
        lines += [f"| ID {g.servo_id} | {g.samples} | {g.rms:.4f} | {g.max:.4f} |" for g in gap]
    return "\n".join(lines)


@dataclass(frozen=True)
class BenchPlan:
    """What a play on a bench will do, worked out before the bus is opened."""

    channels: tuple[ServoChannel, ...]
    plan: RatePlan
    info: tuple[str, ...]
    warnings: tuple[str, ...]


def plan_bench_play(
    robot: RobotFile, port: str, config: HardwareConfig, duration: float, *, strict_rate: bool = False
) -> BenchPlan:
    """The bus budget, the rate plan and what the bench clips of the gait (nothing is opened).

    The adapter's real latency timer is used when the system shows it (Linux, FTDI).
    Raises RateBudgetError under strict_rate when the requested rate does not fit.
    """
    channels = tuple(robot_channels(robot, config))
    warnings: list[str] = []
    latency_ms = config.latency_ms
    timer = read_latency_timer(port)
    if timer is not None and timer != latency_ms:
        warnings.append(
            f"the adapter's latency timer is {timer} ms but {config.source} says latency_ms: {latency_ms:g}; "
            f"planning with {timer} ms"
        )
        latency_ms = float(timer)
    budget = bus_budget(
        protocol=config.protocol,
        baudrate=config.baudrate,
        n_servos=len(channels),
        return_delay_s=config.return_delay_us * 1e-6,
        latency_s=latency_ms / 1000.0,
    )
    plan = plan_rate(budget, config.control_rate_hz, strict=strict_rate)
    controller = WaveController(robot.wave_params())
    warnings += [c.message() for c in gait_clipping(channels, controller, duration)]
    return BenchPlan(channels, plan, tuple(budget.lines() + plan.lines()), tuple(warnings))


def play_on_hardware(
    play: BenchPlay,
    *,
    events: Events = SILENT,
    serial_factory: SerialFactory | None = None,
    clock: Clock | None = None,
    camera: PlayWatcher | None = None,
) -> PlayOutcome:
    """Plan (budget, said through `events.info` before anything moves), verify, set up, ramp,
    play, release torque; record to Rerun; work out the tracking (recorded, and written to
    `<recording>.tracking.json`). A `camera` (opened by the caller) tracks the robot from
    before the ramp to the end and adds its measured distance (deploy/camera.py); whatever
    it does, the play and the torque release go on.

    The bus is the config's (make_bus: baud, retries, latency, return delay, speed and
    torque limits) on the play's port, driving the robot's joints with the bench's
    calibration; the config's safety limits stop the play. `play.with_sim` then replays the
    play's goals in MuJoCo into a `sim/` tree of the same recording and compares the
    simulated with the measured angles; from the bench twin's own state with
    `play.twin_control` (HOST:PORT); a twin that does not answer then is a TwinReplayError
    once torque is released and the outputs are written: replay skipped.
    """
    bench = plan_bench_play(play.robot, play.port, play.config, play.duration, strict_rate=play.strict_rate)
    for line in bench.info:
        events.info(line)
    for line in bench.warnings:
        events.warning(line)
    check_output_path(tracking_path(play.recording), "tracking file", ModbotError)  # before anything moves
    with StopSignals():
        recorder = PlayRecorder(play.robot, "real", play.recording, spawn=play.spawn, wall_clock=True)
        bus = play.config.make_bus(play.port, serial_factory, channels=bench.channels, clock=clock)
        seen: CameraOutcome | None = None
        try:
            if camera is not None:
                camera.start()  # before the ramp: the board is found while the robot gets ready
            with bus:
                log = _drive(bus, play, bench, recorder, camera, events)
            examined = _examine(play, bench, log, recorder)
        finally:
            StopSignals.hold()
            if camera is not None:
                seen = camera.finish(recorder)
            recorder.close()
    return _conclude(play, bench, log, recorder, examined, seen, events)


def _on_tick(recorder: PlayRecorder, camera: PlayWatcher | None) -> Callable[[float, np.ndarray, JointState], None]:
    """What every control tick is handed to: the recorder, and the camera's clock beside it."""
    if camera is None:
        return recorder.joint_tick

    def on_tick(t: float, commanded: np.ndarray, state: JointState) -> None:
        camera.on_tick(t)
        recorder.joint_tick(t, commanded, state)

    return on_tick


def _drive(
    bus: ServoBus,
    play: BenchPlay,
    bench: BenchPlan,
    recorder: PlayRecorder,
    camera: PlayWatcher | None,
    events: Events,
) -> PlaybackLog:
    """The play itself on the open bus: checked against the robot, set up, ramped, played at
    the planned rate and read-back, stopped by the config's safety limits."""
    return run_playback(
        bus,
        WaveController(play.robot.wave_params()),
        PlayOptions(
            duration=play.duration,
            control_rate_hz=bench.plan.rate_hz,
            reads_per_tick=bench.plan.reads_per_tick,
            ramp_speed=play.ramp_speed,
            expected=expected_models(play.robot),
            on_tick=_on_tick(recorder, camera),
            on_gap=recorder.gap,
            limits=play.config.safety_limits,
            on_warning=events.warning,
            on_info=events.info,
        ),
    )


@dataclass(frozen=True)
class _Examined:
    """What the play's log says once it is over: the tracking per joint, the simulated replay
    (--with-sim) and its gap per joint, or why the replay was skipped."""

    tracking: tuple[JointTracking, ...]
    gap: tuple[JointGap, ...] = ()
    replay: SimReplay | None = None
    skipped: str | None = None


def _examine(play: BenchPlay, bench: BenchPlan, log: PlaybackLog, recorder: PlayRecorder) -> _Examined:
    """The tracking and the --with-sim replay, recorded beside the play (before it closes)."""
    ids = [c.servo_id for c in bench.channels]
    examined = _Examined(track(log, ids))
    if play.with_sim is not None:
        replay, skipped = _replay(play, log, bench.channels)
        examined = dataclasses.replace(examined, replay=replay, skipped=skipped)
        if replay is not None:
            examined = dataclasses.replace(examined, gap=sim_vs_real(log, replay, ids))
            _record_replay(recorder.companion("sim"), log, replay)
    recorder.log_tracking(log.times, errors(log), _summary(examined.tracking, examined.gap))
    speed_limit, torque_limit = play.config.register_limits()
    recorder.log_play(log, speed_limit=speed_limit, torque_limit=torque_limit)
    return examined


def _conclude(
    play: BenchPlay,
    bench: BenchPlan,
    log: PlaybackLog,
    recorder: PlayRecorder,
    examined: _Examined,
    seen: CameraOutcome | None,
    events: Events,
) -> PlayOutcome:
    """The tracking JSON written (torque is released, the recording closed) and the outcome;
    a replay the twin could not give is a TwinReplayError now, the play's files kept."""
    label = play.with_sim.label if play.with_sim is not None else None
    doc = _tracking_doc(recorder.path, examined.tracking, examined.gap, label, examined.replay)
    if seen is not None:
        doc["camera"] = seen.to_dict()
    written = _write_tracking(recorder.path, doc, events.warning)
    if examined.skipped is not None:
        kept = f"{recorder.path}" + (f" and {written}" if written is not None else "")
        raise TwinReplayError(
            f"{examined.skipped}; the --with-sim replay was skipped (torque released; the play is in {kept})"
        )
    outcome = PlayOutcome(log, recorder.path, tuple(recorder.warnings), plan=bench.plan, tracking=examined.tracking)
    return dataclasses.replace(
        outcome, sim_gap=examined.gap, tracking_file=written, camera=seen, replay=examined.replay
    )


def _replay(
    play: BenchPlay, log: PlaybackLog, channels: tuple[ServoChannel, ...]
) -> tuple[SimReplay | None, str | None]:
    """(the simulated play, None), or (None, why it was skipped: the twin did not answer);
    with the speed and torque limits the config wrote to the servos."""
    assert play.with_sim is not None
    try:
        start = None if play.twin_control is None else fetch_twin_start(play.twin_control, log)
        limits = play.config.register_limits()
        return replay_log(play.robot, log, play.with_sim, twin=start, channels=channels, limits=limits), None
    except (TwinControlError, TwinReplayError) as exc:
        return None, str(exc)


def _write_tracking(recording: Path, doc: dict[str, object], on_warning: Say) -> Path | None:
    """The tracking JSON next to the recording; None (said) when it cannot be written: the
    recording is written, the play's outcome is kept."""
    try:
        write_output(tracking_path(recording), json.dumps(doc, indent=2) + "\n", "tracking file", ModbotError)
    except ModbotError as exc:
        on_warning(str(exc))
        return None
    return tracking_path(recording)


def _record_replay(sim: PlayRecorder, log: PlaybackLog, replay: SimReplay) -> None:
    """The simulated replay as the `sim/` tree: joints on the real ticks, module poses."""
    n = log.commanded.shape[1]
    for k, t in enumerate(log.times):
        nan = np.full(n, np.nan)
        sim.joint_tick(float(t), log.commanded[k], JointState(replay.angles[k], nan, nan, nan.copy(), float(t)))
        sim.pose_tick(float(t), replay.positions[k], replay.quats[k])
    sim.close()


def play_in_simulation(play: SimPlay) -> PlayOutcome:
    """Play through the MuJoCo backend and record joints, module poses and the root's path;
    `play.sim` says how the robot is simulated (a calibrated servo, a run's or --world's world).

    By default the control rate is the physics rate and the play starts as the run's
    evaluation does (`play.start`: slumped limp in the start pose, then ramped to it at the
    start's speed; None: the robot as built, no ramp), so the root's displacement between
    `warmup` and the end is the elite's fitness. A hardware-like play (e.g. 50 Hz with a
    ramp) is one option away.
    """
    ph = play.sim.physics or default_physics()
    robot_model = build_model(play.robot.phenotype(), ph, servo=play.sim.servo, world=play.sim.world)
    bus = MujocoBus(robot_model, robot_channels(play.robot))
    rate = play.rate_hz or 1.0 / ph.timestep
    roots: list[np.ndarray] = []
    with StopSignals():
        recorder = PlayRecorder(play.robot, "sim", play.recording, spawn=play.spawn)

        def on_tick(t: float, commanded: np.ndarray, state: JointState) -> None:
            recorder.joint_tick(t, commanded, state)
            positions, quats = bus.module_poses()
            recorder.pose_tick(t + 1.0 / rate, positions, quats)  # poses after this tick's period
            roots.append(positions[0])

        try:
            with bus:
                controller = WaveController(play.robot.wave_params())
                ramp = play.ramp_speed
                if play.start is not None:  # the run's start: where the evaluation's gait began
                    bus.set_state(slumped_state(robot_model.model, controller.setpoints(0.0), play.start.slump_s))
                    ramp = ramp or play.start.ramp_speed
                log = run_playback(
                    bus,
                    controller,
                    PlayOptions(
                        duration=play.duration,
                        control_rate_hz=rate,
                        ramp_speed=ramp or float("inf"),
                        expected=expected_models(play.robot),
                        on_tick=on_tick,
                    ),
                )
        finally:
            StopSignals.hold()
            recorder.close()
    start = int(round(play.warmup * rate)) - 1
    displacement = None
    if roots and 0 <= start < len(roots):
        displacement = float(np.linalg.norm(roots[-1][:2] - roots[start][:2]))
    return PlayOutcome(log, recorder.path, tuple(recorder.warnings), displacement)
