"""`modbot play`: the elite of a cell (or a robot file) on the bench, or in MuJoCo with --sim."""

from __future__ import annotations

import argparse
import datetime as dt
import sys
from pathlib import Path
from typing import TYPE_CHECKING

from modbot.cli.robot_args import add_robot_arguments, robot_from_args
from modbot.errors import ModbotError

if TYPE_CHECKING:  # MuJoCo, Rerun and the serial stack load when a play starts, not for --help
    from modbot.assembly.robot_file import RobotFile
    from modbot.deploy.session import PlayOutcome
    from modbot.hardware.hardware_config import HardwareConfig


def default_config(port: str, robot: RobotFile) -> HardwareConfig:
    """The bus a hardware config with only a port would describe (the loader's defaults:
    1 Mbps, 50 Hz, ...), with the robot file's own servo mapping and no bench calibration."""
    from modbot.assembly.robot_file import DEFAULT_MODEL
    from modbot.hardware.hardware_config import parse_hardware_config

    model = robot.joints[0].model if robot.joints else DEFAULT_MODEL
    servos = [{"id": j.servo_id, "inverted": j.inverted, "offset": j.offset} for j in robot.joints]
    return parse_hardware_config({"port": port, "model": model, "servos": servos}, "built-in defaults")


def _recording_path(args: argparse.Namespace, name: str, kind: str) -> Path:
    if args.rerun is not None:
        return Path(args.rerun)
    stamp = dt.datetime.now().strftime("%Y%m%d-%H%M%S")
    return Path("recordings") / f"{name}-{kind}-{stamp}.rrd"


def _report(outcome: PlayOutcome, what: str) -> None:
    log = outcome.log
    for w in outcome.warnings:
        print(f"modbot: warning: {w}", file=sys.stderr)
    played = len(log.times) - log.failed_ticks
    print(
        f"{what}: {played} control ticks played ({log.failed_ticks} failed), ramp {log.ramp_duration:.1f} s, "
        f"torque released"
    )
    print(f"recording: {outcome.recording}  (view it with: rerun {outcome.recording})")


def _play(args: argparse.Namespace) -> int:
    from modbot.deploy.session import play_in_simulation, play_on_hardware
    from modbot.hardware.hardware_config import load_hardware_config

    if args.sim and args.port:
        raise ModbotError("--sim plays in MuJoCo; leave out --port")
    choice = robot_from_args(args)
    robot = choice.robot
    if args.sim:
        settings = choice.settings
        duration = args.duration if args.duration is not None else settings.total
        try:
            outcome = play_in_simulation(
                robot,
                duration,
                _recording_path(args, choice.name, "sim"),
                rate_hz=args.rate,
                warmup=settings.warmup,
                physics=settings.resolved_physics(),
                spawn=args.spawn,
                ramp_speed=args.ramp_speed,
            )
        except KeyboardInterrupt:
            raise ModbotError("interrupted; the recording holds what was played") from None
        _report(outcome, f"simulated {robot.phenotype().size}-module robot")
        if outcome.root_displacement is not None:
            line = (
                f"root travelled {outcome.root_displacement:.4f} m from t = {settings.warmup:g} s to t = {duration:g} s"
            )
            if choice.recorded_fitness is not None:
                line += f" (fitness in the run: {choice.recorded_fitness:.4f} m)"
            print(line)
        return 0
    if args.hardware is None and not args.port:
        raise ModbotError("give --port /dev/ttyUSB0 (and/or --hardware CONFIG), or --sim to play in MuJoCo")
    if not robot.joints:
        raise ModbotError("this robot has no joints: there is nothing to play")
    config = load_hardware_config(args.hardware) if args.hardware is not None else default_config(args.port, robot)
    port = args.port or config.port
    duration = 20.0 if args.duration is None else args.duration
    recording = _recording_path(args, choice.name, "real")
    try:
        outcome = play_on_hardware(
            robot, port, config, duration, recording, spawn=args.spawn, ramp_speed=args.ramp_speed or 0.5
        )
    except KeyboardInterrupt:
        raise ModbotError(f"interrupted; torque released; the recording of what was played is in {recording}") from None
    _report(outcome, f"robot on {port}")
    return 0


def register(sub: argparse._SubParsersAction[argparse.ArgumentParser]) -> None:
    p = sub.add_parser(
        "play",
        help="play a robot on the servo bus (--port) or in MuJoCo (--sim)",
        description="Play a robot's wave controller on the Dynamixel bus of a bench (--port, with "
        "--hardware for its calibration): the bus is checked against the robot first, torque is "
        "ramped to the start pose, and released on every way out. With --sim it plays through the "
        "MuJoCo backend of the same servo layer. Both are recorded to a Rerun file.",
    )
    add_robot_arguments(p)
    p.add_argument("--port", default=None, help="serial port of the bus, e.g. /dev/ttyUSB0 (default: none)")
    p.add_argument(
        "--hardware",
        type=Path,
        default=None,
        help="hardware config (hardware_configs/*.yaml) (default: the built-in defaults for --port)",
    )
    p.add_argument("--sim", action="store_true", help="play through the MuJoCo backend instead of hardware")
    p.add_argument(
        "--duration",
        type=float,
        default=None,
        help="seconds of wave (default: 20 on hardware, the run's 2 + 20 s in --sim)",
    )
    p.add_argument(
        "--rate",
        type=float,
        default=None,
        help="--sim control rate in Hz (default: the physics rate, as in the evaluation)",
    )
    p.add_argument(
        "--ramp-speed",
        type=float,
        default=None,
        help="rad/s of the ramp to the start pose (hardware default 0.5; --sim default: no ramp)",
    )
    p.add_argument(
        "--rerun",
        type=Path,
        default=None,
        metavar="FILE.rrd",
        help="recording file (default: ./recordings/<robot>-<real|sim>-<time>.rrd)",
    )
    p.add_argument("--spawn", action="store_true", help="also stream to a Rerun viewer")
    p.set_defaults(func=_play)
