"""`modbot emulator`: serve an emulated Dynamixel bus on a pty, to try modbot without a robot."""

from __future__ import annotations

import argparse


def _emulator(args: argparse.Namespace) -> int:
    if args.robot is not None:
        from modbot.cli.twin import serve_twin_from_args

        return serve_twin_from_args(args)
    from modbot.hardware.emulator.serve import serve, settings_from_args

    return serve(settings_from_args(args))


def register(subparsers: argparse._SubParsersAction[argparse.ArgumentParser]) -> None:
    from modbot.cli.twin_args import add_twin_arguments
    from modbot.hardware.emulator_options import add_emulator_arguments

    parser = subparsers.add_parser(
        "emulator",
        help="emulate a Dynamixel bus on a pseudo-terminal (prints its path)",
        description="Emulate a Dynamixel bus on a pseudo-terminal: real packets, the wire's and a USB "
        "adapter's timing, servo motion, and injectable faults. Prints the pty's path, then serves "
        "until Ctrl-C. With --robot, the bench twin: the servos are the joints of the robot simulated "
        "under load (docs/twin.md).",
    )
    add_emulator_arguments(parser)
    add_twin_arguments(parser)
    parser.set_defaults(func=_emulator)
