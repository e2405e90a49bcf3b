"""`modbot emulator`: serve an emulated Dynamixel bus on a pty, to try modbot without a robot."""

from __future__ import annotations

import argparse


def _emulator(args: argparse.Namespace) -> int:
    from modbot.hardware.emulator.serve import parse_ids, serve

    return serve(parse_ids(args.ids), args.model)


def register(subparsers: argparse._SubParsersAction[argparse.ArgumentParser]) -> None:
    parser = subparsers.add_parser(
        "emulator",
        help="emulate a Dynamixel bus on a pseudo-terminal (prints its path)",
        description="Serve an emulated Dynamixel bus on a pseudo-terminal and print its path; give that "
        "path to --port of `modbot servos` or `modbot play`. It speaks protocol 1.0 and 2.0 with real "
        "packets and control tables. Ctrl-C stops it.",
    )
    parser.add_argument("--ids", default="1", help="servo IDs, e.g. 1,2,3 or 1-10 (default 1)")
    parser.add_argument(
        "--model",
        default="AX-18A",
        help="AX-12A, AX-18A (protocol 1.0), XL430-W250, XM430-W350 (2.0) (default AX-18A)",
    )
    parser.set_defaults(func=_emulator)
