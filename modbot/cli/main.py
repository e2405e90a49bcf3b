"""`modbot` command line: one subcommand module per job, errors as one line and an exit code.

Building the parser imports only the command modules, and they import nothing heavy at
their top (MuJoCo, Rerun, the plotting and statistics stacks, Dask load inside the command
that needs them), so `modbot --help`, `modbot COMMAND --help` and argument errors answer at
once; tests/cli/test_startup.py keeps it so.
"""

from __future__ import annotations

import argparse
import importlib
import sys
from collections.abc import Sequence

from modbot import __version__
from modbot.cli.parsing import ModbotParser, describe_commands
from modbot.errors import ModbotError

#: Subcommand modules under modbot.cli; each defines register(subparsers).
COMMAND_MODULES: tuple[str, ...] = (
    "robot",  # random, evaluate, export-mjcf
    "evolve",  # evolve
    "campaign",  # experiment, sweep
    "config",  # config show
    "servos",  # scan, set-id, move (Dynamixel bench tools)
    "emulator",  # emulated Dynamixel bus on a pty
    "cells",  # list the filled cells of a run
    "assemble",  # build guide, robot file and pictures of a cell
    "report",  # report: figures and statistics across runs
    "show",  # show: one run in the terminal
    "view",  # view: a robot in MuJoCo's interactive viewer
    "video",  # video: MP4 / GIF of a robot, rendered off-screen
    "play",  # play a cell's elite on the robot or in MuJoCo, logged to Rerun
    "pose",  # assembly check: one joint at a time, on the bench or as pictures
    "calibrate",  # servo calibration on the bench: a servo profile
    "gap",  # the transfer log: measured distance against simulated fitness
    "firmware",  # Arduino sketch for untethered playback
)

DESCRIPTION = """\
Evolve modular robots in MuJoCo and play them on Dynamixel hardware.

A robot is named the same way by every command that takes one (evaluate, export-mjcf,
view, video, play, firmware): a genome file (.json), a robot file from `modbot assemble`
(robot.yaml / .json), or a cell M,J of a run (--run DIR, default: the newest under ./runs/).
Run `modbot COMMAND --help` for a command's options and defaults."""


def build_parser() -> argparse.ArgumentParser:
    parser = ModbotParser(prog="modbot", description=DESCRIPTION)
    parser.add_argument("--version", action="version", version=f"modbot {__version__}")
    sub = parser.add_subparsers(dest="command", metavar="COMMAND", parser_class=ModbotParser)
    sub.required = True
    for name in COMMAND_MODULES:
        importlib.import_module(f"modbot.cli.{name}").register(sub)
    describe_commands(parser)
    return parser


def main(argv: Sequence[str] | None = None) -> int:
    parser = build_parser()
    args = parser.parse_args(argv)
    try:
        return int(args.func(args) or 0)
    except ModbotError as exc:
        print(f"modbot: error: {exc}", file=sys.stderr)
        return exc.exit_code
    except KeyboardInterrupt:
        print("modbot: interrupted", file=sys.stderr)
        return 130
    except BrokenPipeError:
        return 0


if __name__ == "__main__":
    sys.exit(main())
