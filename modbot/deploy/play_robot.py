"""Playing a robot, the use case of `modbot play` and `modbot.play`: a `PlayRequest` in, a
`Played` out, on a bench's bus or in MuJoCo, with the command's defaults and checks.

    played = play_robot(PlayRequest(robot=RobotName("robot.yaml"), port="/dev/ttyUSB0"), events)

The request is read in the order that keeps a bad input from costing anything: the servo
profile and the hardware config, then the robot (a cell's built for the config's servo
model), its world, the camera (a source that cannot be opened is an error before anything
moves); then the play (deploy/session.py: the bus budget and the check of the bus against
the robot before anything moves, torque released on every way out). A bench play measured
by the camera is logged as a trial in the transfer log of the run the robot came from.
"""

from __future__ import annotations

import dataclasses
import datetime as dt
import os
from dataclasses import dataclass
from pathlib import Path

from modbot.config.servo_profile import ServoProfile, load_servo_profile
from modbot.deploy.camera import PlayCamera
from modbot.deploy.play_request import PlayRequest, as_path
from modbot.deploy.plays import BenchPlay, SimPlay, SimSetup
from modbot.deploy.session import PlayOutcome, play_in_simulation, play_on_hardware, tracking_path
from modbot.errors import ModbotError
from modbot.events import SILENT, Events
from modbot.hardware.config import HardwareConfig
from modbot.hardware.errors import PlaybackInterrupted, PlaybackStopped
from modbot.robot.channels import default_config, read_hardware
from modbot.robot.named import RobotName, resolve_robot, robot_inputs
from modbot.robot.origin import TransferTarget, transfer_target
from modbot.robot.source import RobotChoice
from modbot.simulation import interrupts
from modbot.simulation.evaluate import EvalSettings
from modbot.simulation.world import load_world
from modbot.userfiles import refuse_inputs

#: Seconds of wave on hardware when no duration is given; with a camera the run's whole
#: fitness window instead (its warm-up and duration: 2 + 20 s), so that the camera's
#: distance is over the fitness's window and can be logged.
HARDWARE_DURATION = 20.0


@dataclass(frozen=True)
class Played:
    """A finished play: how it went, which robot (`choice`) and what was played (`what`), for
    how long, from when the fitness window opens (`warmup`, a play in MuJoCo); for a bench
    play measured by a camera, the run and cell whose transfer log its distance went to
    (`logged`; the log is `outcome.transfer_log`), or why it went to none (`not_logged`)."""

    outcome: PlayOutcome
    choice: RobotChoice
    what: str
    duration: float
    warmup: float
    sim: bool
    logged: TransferTarget | None = None
    not_logged: str | None = None


def _stopped(rest: str) -> PlaybackInterrupted | PlaybackStopped:
    """A play a signal ended after its loop (in the replay, the tracking, the recording's close):
    Ctrl-C as PlaybackInterrupted, SIGTERM as PlaybackStopped, both saying what was kept."""
    words = interrupts.stop_words()
    error = PlaybackStopped if words.endswith("SIGTERM") else PlaybackInterrupted
    return error(f"{words}; {rest}")


def recording_path(given: Path | None, name: str, kind: str) -> Path:
    """The recording file: the one given, else ./recordings/<robot>-<real|sim>-<time>.rrd."""
    if given is not None:
        return Path(given)
    stamp = dt.datetime.now().strftime("%Y%m%d-%H%M%S")
    return Path("recordings") / f"{name}-{kind}-{stamp}.rrd"


def open_camera(request: PlayRequest, choice: RobotChoice, settings: EvalSettings, events: Events) -> PlayCamera:
    """The camera of a play, checked now (its frames decode, it sees the board and the marker
    where the robot carries it): a bad source is an error before anything moves (and OpenCV
    missing is one line saying how to install it)."""
    from modbot.deploy.camera import marker_mount
    from modbot.tracking.markers import require_cv2

    require_cv2()
    assert request.camera is not None
    mount = marker_mount(choice.robot)
    if mount is None:
        events.warning("this robot has no place for the marker (see `modbot assemble`): its track is the marker's own")
    camera = PlayCamera(
        request.camera,
        marker_mm=request.marker_mm,
        camera_file=as_path(request.camera_file),
        mount=mount,
        window=(settings.warmup, settings.total),
    )
    if camera.checked is not None:
        events.info(camera.checked.line())
        for line in camera.checked.warnings:
            events.warning(line)
    return camera


def play_robot(request: PlayRequest, events: Events = SILENT) -> Played:
    """Play the request's robot (see the module); Ctrl-C ends as PlaybackInterrupted, the
    recording of what was played kept (and on a bench, torque released)."""
    _refuse_inputs(request)
    given = as_path(request.servo_profile)
    profile = load_servo_profile(given) if given is not None else None
    config = read_hardware(request.hardware) if request.bench else None
    choice = resolve_robot(request.robot, config.model if config is not None else None, events)
    settings = _settings(choice.settings, request, profile)
    if request.sim:
        return _play_in_mujoco(request, choice, settings)
    camera = open_camera(request, choice, settings, events) if request.camera else None
    played = _play_on_bench(request, choice, settings, config, profile, camera, events)
    return _log_camera_trial(played, request, events)


def _refuse_inputs(request: PlayRequest) -> None:
    """A recording (or its tracking file) that is one of the play's inputs, refused first."""
    recording = as_path(request.recording)
    if recording is None:
        return
    hardware = request.hardware if isinstance(request.hardware, str | os.PathLike) else None
    inputs = (*robot_inputs(request.robot), request.servo_profile, request.world, request.camera_file, hardware)
    refuse_inputs(recording, "recording", inputs, ModbotError)
    refuse_inputs(tracking_path(recording), "tracking file", inputs, ModbotError)


def _settings(settings: EvalSettings, request: PlayRequest, profile: ServoProfile | None) -> EvalSettings:
    """The run's evaluation settings in the request's world and with its servo profile."""
    given = as_path(request.world)
    if given is not None:
        world = load_world(given)
        settings = dataclasses.replace(settings, world=world)
    return settings if profile is None else dataclasses.replace(settings, servo=profile.actuator)


def _play_in_mujoco(request: PlayRequest, choice: RobotChoice, settings: EvalSettings) -> Played:
    """The run's 2 + 20 s by default, at the physics rate, from the run's start: as the evaluation."""
    seconds = request.duration if request.duration is not None else settings.total
    path = recording_path(as_path(request.recording), choice.name, "sim")
    play = SimPlay(
        robot=choice.robot,
        duration=seconds,
        recording=path,
        rate_hz=request.rate,
        warmup=settings.warmup,
        spawn=request.spawn,
        ramp_speed=request.ramp_speed,
        sim=SimSetup(settings.resolved_physics(), settings.servo, settings.world),
        start=settings.start,
    )
    try:
        outcome = play_in_simulation(play)
    except KeyboardInterrupt:
        raise _stopped(f"the recording of what was played is in {path}") from None
    what = f"simulated {choice.robot.phenotype().size}-module robot"
    return Played(outcome, choice, what, seconds, settings.warmup, True)


def _play_on_bench(
    request: PlayRequest,
    choice: RobotChoice,
    settings: EvalSettings,
    config: HardwareConfig | None,
    profile: ServoProfile | None,
    camera: PlayCamera | None,
    events: Events,
) -> Played:
    """20 s by default on the bus of the request's port and/or config (the robot file's
    servos at 1 Mbps, 50 Hz without a config)."""
    robot = choice.robot
    if config is None and not request.port:
        raise ModbotError("give --port /dev/ttyUSB0 (and/or --hardware CONFIG), or --sim to play in MuJoCo")
    if not robot.joints:
        raise ModbotError("this robot has no joints: there is nothing to play")
    if config is None:
        assert request.port is not None
        config = default_config(request.port, robot)
    if request.rate is not None:
        config = dataclasses.replace(config, control_rate_hz=request.rate)
    port = request.port or config.port
    default = HARDWARE_DURATION if camera is None else settings.total
    seconds = default if request.duration is None else request.duration
    path = recording_path(as_path(request.recording), choice.name, "real")
    label = profile.label() if profile is not None else ("the run's servo" if settings.servo else None)
    sim = SimSetup(settings.resolved_physics(), settings.servo, settings.world, label)
    play = BenchPlay(
        robot=robot,
        port=port,
        config=config,
        duration=seconds,
        recording=path,
        spawn=request.spawn,
        ramp_speed=request.ramp_speed or 0.5,
        strict_rate=request.strict_rate,
        with_sim=sim if request.with_sim else None,
        twin_control=request.twin_control,
    )
    try:
        outcome = play_on_hardware(play, events=events, camera=camera)
    except KeyboardInterrupt:
        raise _stopped(f"torque released; the recording of what was played is in {path}") from None
    return Played(outcome, choice, f"robot on {port}", seconds, settings.warmup, False)


def _log_camera_trial(played: Played, request: PlayRequest, events: Events) -> Played:
    """The camera's distance as a trial in the transfer log of the run the robot came from,
    when it is over the whole fitness window (a shorter play's is not the fitness)."""
    camera = played.outcome.camera
    if camera is None or camera.distance_m is None or camera.window is None:
        return played
    if not camera.covers_fitness:
        lo, hi = camera.fitness_window
        why = (
            f"the play covered {camera.window.start:.2f}..{camera.window.end:.2f} s of the {lo:g}..{hi:g} s fitness "
            f"window (play --duration {hi:g} or longer, the default with --camera)"
        )
        return dataclasses.replace(played, not_logged=why)
    target = transfer_target(played.choice, _run_of(request))
    if target is None:
        return dataclasses.replace(played, not_logged="the robot names no run on this machine")
    note = f"play --camera {camera.source} ({played.outcome.recording.name})"
    simulated = played.choice.recorded_fitness
    try:
        path = target.log(played.choice.robot, [camera.distance_m], simulated=simulated, note=note, source="camera")
    except ModbotError as exc:
        events.warning(f"the camera's distance was not logged: {exc}")
        return played
    outcome = dataclasses.replace(played.outcome, transfer_log=path)
    return dataclasses.replace(played, outcome=outcome, logged=target)


def _run_of(request: PlayRequest) -> Path | None:
    """The --run a cell was named with (None: the newest run, as the robot was chosen; a
    chosen robot's cell names its run itself)."""
    return request.robot.run if isinstance(request.robot, RobotName) else None
