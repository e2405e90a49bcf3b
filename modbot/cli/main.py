"""`modbot` command line: one subcommand module per job, errors as one line and an exit code."""

from __future__ import annotations

import argparse
import importlib
import sys
from collections.abc import Sequence

from modbot import __version__
from modbot.errors import ModbotError

#: Subcommand modules under modbot.cli; each defines register(subparsers).
COMMAND_MODULES: tuple[str, ...] = (
    "robot",  # random, evaluate, export-mjcf
    "evolve",  # evolve
    "campaign",  # experiment, sweep
    "servos",  # scan, set-id, move (Dynamixel bench tools)
    "emulator",  # emulated Dynamixel bus on a pty
    "cells",  # list the filled cells of a run
    "assemble",  # build guide, robot file and pictures of a cell
    "report",  # report: figures and statistics across runs
    "show",  # show: one run in the terminal
    "play",  # play a cell's elite on the robot or in MuJoCo, logged to Rerun
    "pose",  # assembly check: one joint at a time, on the bench or as pictures
    "firmware",  # Arduino sketch for untethered playback
)


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(
        prog="modbot",
        description="Evolve modular robots in MuJoCo and play them on Dynamixel hardware.",
    )
    parser.add_argument("--version", action="version", version=f"modbot {__version__}")
    sub = parser.add_subparsers(dest="command", metavar="COMMAND")
    sub.required = True
    for name in COMMAND_MODULES:
        importlib.import_module(f"modbot.cli.{name}").register(sub)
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
