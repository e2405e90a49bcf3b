"""`modbot calibrate`: identify one servo (or several) on the bench and write a servo profile."""

from __future__ import annotations

import argparse
from pathlib import Path

from modbot.cli import bench_args
from modbot.errors import ConfigError, ModbotError

DEFAULT_SECONDS = 30.0
DEFAULT_EVALUATIONS = 40


def _describe(params: object, loaded: bool = True) -> str:
    from modbot.simulation.servo import ServoParams

    assert isinstance(params, ServoParams)
    torque = "" if loaded else " (the datasheet's x torque_limit: measured only with --load)"
    return (
        f"stall_torque {params.stall_torque:.3g} N·m{torque}, no_load_speed {params.no_load_speed:.3g} rad/s, "
        f"compliance_slope {params.compliance_slope:.3g} rad, armature {params.armature:.3g} kg·m², "
        f"frictionloss {params.frictionloss:.3g} N·m, delay {1000 * params.delay:.0f} ms"
    )


def _combine(args: argparse.Namespace) -> int:
    from modbot.calibration.bench import write_profile
    from modbot.config.servo_profile import load_servo_profile, median_profile

    if args.port or args.ids or args.load:
        raise ModbotError("--combine merges profiles already written; leave out --port, --id and --load")
    profiles = [load_servo_profile(p) for p in args.combine]
    combined = median_profile(profiles)
    write_profile(combined, args.out)
    print(f"combined {len(profiles)} profiles (median of every parameter): {_describe(combined.actuator)}")
    print(f"profile: {args.out}  (use it with: --servo-profile {args.out})")
    return 0


def _calibrate(args: argparse.Namespace) -> int:
    if args.combine:
        return _combine(args)
    from modbot.calibration.bench import calibrate, check_bench_limits, check_calibration_outputs
    from modbot.hardware.dynamixel.config import load_hardware_config
    from modbot.hardware.errors import PlaybackInterrupted
    from modbot.simulation.servo_bench import Load

    if not args.ids:
        raise ModbotError("say which servo to calibrate: --id N (or --id 1,2,3 for several, one after another)")
    if args.hardware is None:
        raise ConfigError(
            "a calibration needs the bench's limits: give --hardware CONFIG with speed_limit and torque_limit "
            "(docs/calibration.md)"
        )
    if args.out.is_dir():
        raise ModbotError(f"--out {args.out} is a folder; give a file name such as {args.out}/servo-profile.yaml")
    check_calibration_outputs(args.out)  # the profile and its data file, before the port is opened
    config = load_hardware_config(args.hardware)
    check_bench_limits(config)  # before the port is opened
    port = args.port or config.port
    load = None if args.load is None else Load(*args.load)
    try:
        result = calibrate(
            config,
            port,
            args.ids,
            args.out,
            seconds=args.seconds,
            load=load,
            ramp_speed=args.ramp_speed,
            max_evaluations=args.fit_evaluations,
            on_info=lambda line: print(line, flush=True),
            on_warning=lambda line: print(f"modbot: warning: {line}", flush=True),
        )
    except KeyboardInterrupt:
        raise PlaybackInterrupted("interrupted; torque released; no profile was written") from None
    fit = result.profile.fit
    print(
        f"RMS sim-vs-bench over the excitation: {fit['rms_before']:.4f} rad with the shipped servo, "
        f"{fit['rms_after']:.4f} rad with the profile"
    )
    print(f"fitted: {_describe(result.profile.actuator, loaded=load is not None)}")
    print(f"profile: {result.path}  data: {result.data}  (use it with: --servo-profile {result.path})")
    return 0


def register(sub: argparse._SubParsersAction[argparse.ArgumentParser]) -> None:
    p = sub.add_parser(
        "calibrate",
        usage="modbot calibrate --id N --hardware CONFIG --out PROFILE [--port PORT] [--load KG@M] [--seconds S]\n"
        "                        [--ramp-speed RAD_S] [--fit-evaluations N]\n"
        "       modbot calibrate --combine PROFILE [PROFILE ...] --out PROFILE",
        help="measure a servo on the bench and fit the simulated servo to it (a servo profile)",
        description="Bench identification of a servo: with the servo alone on the bench (unloaded, horn axis "
        "vertical; or with --load, a known mass hanging on an arm), play a safe sequence of holds, steps and "
        "chirps inside its joint limits and the hardware config's speed and torque limits (torque released on "
        "every exit path, as in play), then fit the simulated servo (compliance slope, no-load speed, "
        "armature, dry friction, command delay; the stall torque too with a load) by simulating one servo "
        "module in MuJoCo under the same goals (scipy least squares). Writes the servo profile (the schema of "
        "the servo's actuator entry in sim_models/modules.yaml, with the fit's RMS error before and after) "
        "and the recorded data next to it. Several --id are calibrated one after another and combined (the "
        "median of every parameter); --combine merges profiles already written. Use a profile with "
        "--servo-profile on evolve, experiment, evaluate and play. Exit codes: 0 written, 2 bad input, "
        "3 hardware problem (missing servo, wheel mode, a fault), 4 the bus was lost, 130 interrupted "
        "(torque released). See docs/calibration.md.",
    )
    p.add_argument("--port", default=None, help="serial port of the bench, e.g. /dev/ttyUSB0 (default: the config's)")
    p.add_argument(
        "--id",
        dest="ids",
        type=bench_args.id_list,
        default=None,
        help="the servo(s) to calibrate: N, N,M,... or N-M, one after another (required to calibrate)",
    )
    p.add_argument(
        "--hardware",
        type=Path,
        default=None,
        help="hardware config with speed_limit and torque_limit (required to calibrate: a calibration "
        "refuses to run without the bench's limits)",
    )
    p.add_argument(
        "--load",
        type=bench_args.load,
        default=None,
        metavar="KG@M",
        help="a known mass hanging on an arm, e.g. 0.2@0.1 (0.2 kg at 0.1 m from the horn's axis, "
        "hanging straight down at angle 0); the fit then measures the stall torque too (default: unloaded)",
    )
    p.add_argument("--out", type=Path, required=True, help="the servo profile to write (YAML)")
    p.add_argument(
        "--seconds",
        type=bench_args.calibration_seconds,
        default=DEFAULT_SECONDS,
        help="length of each servo's excitation, 6..600 s",
    )
    p.add_argument(
        "--ramp-speed",
        type=bench_args.speed,
        default=0.5,
        help="rad/s of the ramp to the excitation's start pose",
    )
    p.add_argument(
        "--fit-evaluations",
        type=bench_args.fit_evaluations,
        default=DEFAULT_EVALUATIONS,
        help="budget of the local fit, in simulations of the recording (Jacobians not counted)",
    )
    p.add_argument(
        "--combine",
        type=Path,
        nargs="+",
        default=None,
        metavar="PROFILE",
        help="combine servo profiles already written into --out (median of every parameter) instead of "
        "calibrating (default: calibrate)",
    )
    p.set_defaults(func=_calibrate)
