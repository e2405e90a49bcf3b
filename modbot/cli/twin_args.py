"""The options `modbot emulator` takes for the bench twin (--robot and friends), import-light."""

from __future__ import annotations

import argparse
from pathlib import Path


def _size(text: str) -> tuple[int, int]:
    try:
        w, h = (int(v) for v in text.lower().split("x"))
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected WIDTHxHEIGHT, e.g. 640x480, got {text!r}") from None
    return w, h


def add_twin_arguments(parser: argparse.ArgumentParser) -> None:
    """--robot ROBOT [--run DIR] [--world FILE] [--camera PORT ...] [--truth FILE] [--control PORT]."""
    g = parser.add_argument_group("bench twin (docs/twin.md)")
    g.add_argument(
        "--robot",
        default=None,
        metavar="ROBOT",
        help="emulate this robot's servos as the joints of its simulation: a genome file, a robot file "
        "(its ID map) or a cell M,J of --run (default: plain servos, --ids)",
    )
    g.add_argument("--run", type=Path, default=None, metavar="DIR", help="the run a cell M,J is taken from")
    g.add_argument("--world", type=Path, default=None, metavar="FILE", help="a world file (default: the search's)")
    g.add_argument("--truth", type=Path, default=None, metavar="FILE", help="write the root's pose to this CSV")
    g.add_argument("--camera", type=int, default=None, metavar="PORT", help="serve an overhead MJPEG camera")
    g.add_argument(
        "--camera-size", type=_size, default=(640, 480), metavar="WxH", help="camera frame size (default 640x480)"
    )
    g.add_argument("--camera-fps", type=float, default=15.0, metavar="FPS", help="camera frame rate (default 15)")
    g.add_argument(
        "--control", type=int, default=0, metavar="PORT", help="control channel port on 127.0.0.1 (default: any free)"
    )
