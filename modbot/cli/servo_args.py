"""`--servo-profile FILE`, the same option for every command that simulates a servo.

    add_servo_profile_argument(parser, default="...")   # --servo-profile FILE
    profile = servo_profile_from_args(args)             # ServoProfile or None

A profile is what `modbot calibrate` writes (docs/calibration.md); it is validated when
the command starts, before anything is simulated or moved.
"""

from __future__ import annotations

import argparse
from pathlib import Path
from typing import TYPE_CHECKING

if TYPE_CHECKING:
    from modbot.config.servo_profile import ServoProfile


def add_servo_profile_argument(parser: argparse.ArgumentParser, *, default: str) -> None:
    parser.add_argument(
        "--servo-profile",
        type=Path,
        default=None,
        metavar="FILE",
        help=f"simulate every joint with this calibrated servo (a profile from modbot calibrate) (default: {default})",
    )


def servo_profile_from_args(args: argparse.Namespace) -> ServoProfile | None:
    """The profile --servo-profile names, read and checked (of the simulated modules' servo
    model); None without the option."""
    if args.servo_profile is None:
        return None
    from modbot.config.servo_profile import load_simulated_profile

    return load_simulated_profile(args.servo_profile)
