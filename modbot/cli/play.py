"""`modbot play`: a robot (genome, robot file or cell) on the bench, or in MuJoCo with --sim."""

from __future__ import annotations

import argparse
import dataclasses
import datetime as dt
from pathlib import Path
from typing import TYPE_CHECKING

from modbot.cli import bench_args
from modbot.cli.lines import warn
from modbot.cli.robot_args import add_robot_arguments, robot_from_args
from modbot.cli.servo_args import add_servo_profile_argument, servo_profile_from_args
from modbot.errors import ModbotError

if TYPE_CHECKING:  # MuJoCo, Rerun and the serial stack load when a play starts, not for --help
    from modbot.assembly.robot_file import RobotFile
    from modbot.deploy.session import PlayOutcome
    from modbot.hardware.dynamixel.config import HardwareConfig

#: Seconds of wave on hardware when --duration is not given.
HARDWARE_DURATION = 20.0


def default_config(port: str, robot: RobotFile) -> HardwareConfig:
    """The bus a hardware config with only a port would describe (the loader's defaults:
    1 Mbps, 50 Hz, ...), with the robot file's own servo mapping and no bench calibration."""
    from modbot.assembly.robot_file import DEFAULT_MODEL
    from modbot.hardware.dynamixel.config import parse_hardware_config

    model = robot.joints[0].model if robot.joints else DEFAULT_MODEL
    servos = [{"id": j.servo_id, "inverted": j.inverted, "offset": j.offset} for j in robot.joints]
    return parse_hardware_config({"port": port, "model": model, "servos": servos}, "built-in defaults")


def _recording_path(args: argparse.Namespace, name: str, kind: str) -> Path:
    if args.rerun is not None:
        return Path(args.rerun)
    stamp = dt.datetime.now().strftime("%Y%m%d-%H%M%S")
    return Path("recordings") / f"{name}-{kind}-{stamp}.rrd"


def _warn(line: str) -> None:
    warn(line)


def _info(line: str) -> None:
    print(line, flush=True)


def _report(outcome: PlayOutcome, what: str) -> None:
    log = outcome.log
    for w in outcome.warnings:
        _warn(w)
    played = len(log.times) - log.failed_ticks
    timing = f"; {log.rate.summary()}" if log.rate is not None and outcome.plan is not None else ""
    print(
        f"{what}: {played} control ticks played ({log.failed_ticks} failed){timing}, ramp {log.ramp_duration:.1f} s, "
        f"torque released"
    )
    for joint in outcome.tracking:
        print(f"tracking {joint.text()}")
    for gap in outcome.sim_gap:
        print(f"sim vs real {gap.text()}")
    print(f"recording: {outcome.recording}  (view it with: rerun {outcome.recording})")
    if outcome.tracking_file is not None:
        print(f"tracking: {outcome.tracking_file}")


def _play(args: argparse.Namespace) -> int:
    from modbot.deploy.session import play_in_simulation, play_on_hardware
    from modbot.hardware.dynamixel.config import load_hardware_config
    from modbot.hardware.errors import PlaybackInterrupted

    if args.sim and args.port:
        raise ModbotError("--sim plays in MuJoCo; leave out --port")
    if args.sim and args.strict_rate:
        raise ModbotError("--strict-rate is about a bench's bus; leave it out with --sim")
    if args.sim and args.with_sim:
        raise ModbotError("--with-sim goes with a play on the bench (--port); --sim alone plays in MuJoCo")
    if args.servo_profile is not None and not (args.sim or args.with_sim):
        raise ModbotError("--servo-profile is the simulated servo: give it with --sim or --with-sim")
    profile = servo_profile_from_args(args)
    config = load_hardware_config(args.hardware) if args.hardware is not None and not args.sim else None
    choice = robot_from_args(args, model=config.model if config is not None else None)  # a cell takes the bench's model
    robot = choice.robot
    settings = choice.settings if profile is None else dataclasses.replace(choice.settings, servo=profile.actuator)
    servo_label = profile.label() if profile is not None else ("the run's servo" if settings.servo else None)
    if args.sim:
        duration = args.duration if args.duration is not None else settings.total
        recording = _recording_path(args, choice.name, "sim")
        try:
            outcome = play_in_simulation(
                robot,
                duration,
                recording,
                rate_hz=args.rate,
                warmup=settings.warmup,
                physics=settings.resolved_physics(),
                spawn=args.spawn,
                ramp_speed=args.ramp_speed,
                servo=settings.servo,
            )
        except KeyboardInterrupt:
            raise PlaybackInterrupted(f"interrupted; the recording of what was played is in {recording}") from None
        _report(outcome, f"simulated {robot.phenotype().size}-module robot")
        if outcome.root_displacement is not None:
            line = (
                f"root travelled {outcome.root_displacement:.4f} m from t = {settings.warmup:g} s to t = {duration:g} s"
            )
            if choice.recorded_fitness is not None:
                line += f" (fitness in the run: {choice.recorded_fitness:.4f} m)"
            print(line)
        return 0
    if config is None and not args.port:
        raise ModbotError("give --port /dev/ttyUSB0 (and/or --hardware CONFIG), or --sim to play in MuJoCo")
    if not robot.joints:
        raise ModbotError("this robot has no joints: there is nothing to play")
    if config is None:
        config = default_config(args.port, robot)
    if args.rate is not None:
        config = dataclasses.replace(config, control_rate_hz=args.rate)
    port = args.port or config.port
    duration = HARDWARE_DURATION if args.duration is None else args.duration
    recording = _recording_path(args, choice.name, "real")
    try:
        outcome = play_on_hardware(
            robot,
            port,
            config,
            duration,
            recording,
            spawn=args.spawn,
            ramp_speed=args.ramp_speed or 0.5,
            strict_rate=args.strict_rate,
            on_info=_info,
            on_warning=_warn,
            with_sim=args.with_sim,
            physics=settings.resolved_physics(),
            servo=settings.servo,
            servo_label=servo_label,
        )
    except KeyboardInterrupt:
        raise PlaybackInterrupted(
            f"interrupted; torque released; the recording of what was played is in {recording}"
        ) from None
    _report(outcome, f"robot on {port}")
    return 0


def register(sub: argparse._SubParsersAction[argparse.ArgumentParser]) -> None:
    p = sub.add_parser(
        "play",
        help="play a robot on the servo bus (--port) or in MuJoCo (--sim)",
        description="Play a robot time-true: setpoints follow the measured time, so a slow bus samples "
        "the gait more coarsely but never plays it slower. On a bench the bus budget is printed before "
        "anything moves, the bus is checked against the robot, torque is ramped to the start pose and released "
        "on every way out, and the tracking (commanded vs measured angle per joint: RMS, max, lag) is printed "
        "and written next to the recording; --with-sim also replays the play in MuJoCo and reports the "
        "sim-vs-real difference; --sim plays through the MuJoCo backend of the same servo layer; both are recorded "
        "to Rerun. Exit codes: 0 played, 2 bad input, 3 hardware problem, 4 the bus was lost "
        "(some servos may hold torque), 130 interrupted (torque released).",
    )
    add_robot_arguments(p)
    p.add_argument("--port", default=None, help="serial port of the bus, e.g. /dev/ttyUSB0 (default: the config's)")
    p.add_argument(
        "--hardware",
        type=Path,
        default=None,
        help="hardware config (hardware_configs/*.yaml); its servo model is used for a cell "
        "(default: the loader's defaults on --port with the robot file's servos)",
    )
    p.add_argument("--sim", action="store_true", help="play through the MuJoCo backend instead of hardware")
    p.add_argument(
        "--duration",
        type=bench_args.duration,
        default=None,
        help=f"seconds of wave, at most {bench_args.MAX_SECONDS:g} (default: {HARDWARE_DURATION:g} on hardware, "
        "the run's 2 + 20 s in --sim)",
    )
    p.add_argument(
        "--rate",
        type=bench_args.rate,
        default=None,
        help="control rate in Hz (default: the hardware config's control_rate_hz on a bench, the physics "
        "rate in --sim, as in the evaluation)",
    )
    p.add_argument(
        "--ramp-speed",
        type=bench_args.speed,
        default=None,
        help="rad/s of the ramp to the start pose (hardware default 0.5; --sim default: no ramp)",
    )
    p.add_argument(
        "--strict-rate",
        action="store_true",
        help="refuse to play when the bus cannot carry the config's control rate with every servo read "
        "back each tick (default: adapt, lowering the rate or reading a rotating subset)",
    )
    p.add_argument(
        "--rerun",
        type=Path,
        default=None,
        metavar="FILE.rrd",
        help="recording file, written in place at the end (default: ./recordings/<robot>-<real|sim>-<time>.rrd)",
    )
    p.add_argument("--spawn", action="store_true", help="also stream to a Rerun viewer (default: file only)")
    p.add_argument(
        "--with-sim",
        action="store_true",
        help="after a play on the bench, replay its goals on the same ticks in MuJoCo: a sim/ tree beside real/ "
        "in the recording and the RMS sim-vs-real difference per joint (default: off)",
    )
    add_servo_profile_argument(p, default="the run's servo for a cell or its robot file, else the shipped one")
    p.set_defaults(func=_play)
