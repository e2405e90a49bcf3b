"""`modbot emulator`: serve an emulated Dynamixel bus on a pty, to try modbot without a robot."""

from __future__ import annotations

import argparse

from modbot.hardware.emulator.serve import parse_ids, serve


def register(subparsers: argparse._SubParsersAction[argparse.ArgumentParser]) -> None:
    parser = subparsers.add_parser("emulator", help="emulate a Dynamixel bus on a pseudo-terminal (prints its path)")
    parser.add_argument("--ids", default="1", help="servo IDs, e.g. 1,2,3 or 1-10 (default 1)")
    parser.add_argument("--model", default="AX-18A", help="AX-12A, AX-18A (protocol 1.0), XL430-W250, XM430-W350 (2.0)")
    parser.set_defaults(func=lambda args: serve(parse_ids(args.ids), args.model))
