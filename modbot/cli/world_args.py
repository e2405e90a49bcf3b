"""`--world FILE`, the same option for every command that simulates a robot; `--worlds FILE`
`--robust K`, `--recheck M` and `--prune/--no-prune` for the commands that search (evolve, experiment).

    add_world_argument(parser, default="...")   # --world FILE
    world = world_from_args(args)               # World or None
    add_worlds_arguments(parser)                # --worlds FILE --robust K

A world file (docs/twin.md) changes the floor's friction, the masses and the servo the
evaluation simulates; a world distribution (docs/transfer.md) gives ranges or distributions
for its values, and a search evaluates every robot in K worlds drawn from it. Both are
validated when the command starts, before anything is simulated.
"""

from __future__ import annotations

import argparse
import dataclasses
from pathlib import Path
from typing import TYPE_CHECKING

if TYPE_CHECKING:
    from modbot.simulation.evaluate import EvalSettings
    from modbot.simulation.world import World


def add_world_argument(parser: argparse.ArgumentParser, *, default: str) -> None:
    parser.add_argument(
        "--world",
        type=Path,
        default=None,
        metavar="FILE",
        help="simulate in this world: floor friction, masses, servo values (a world file, e.g. from "
        f"modbot calibrate --robot; docs/twin.md) (default: {default})",
    )


def add_worlds_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument(
        "--worlds",
        type=Path,
        default=None,
        metavar="FILE",
        help="evaluate every robot in worlds drawn from this world distribution (a world file whose values "
        "may be ranges or distributions, e.g. from modbot calibrate --robot; docs/transfer.md), the same "
        "worlds for every robot, drawn from the run's seed (default: the config's evaluation.worlds, else one world)",
    )
    parser.add_argument(
        "--robust",
        type=int,
        default=None,
        metavar="K",
        help="with --worlds: how many worlds each robot is simulated in, K simulations a robot "
        "(default: the config's evaluation.robust, else 2)",
    )
    parser.add_argument(
        "--recheck",
        type=int,
        default=None,
        metavar="M",
        help="with --worlds: at the end, simulate the run's 20 best again in M worlds its search never saw, "
        "out of the same budget, and rank them by it (default: the config's evaluation.recheck, else none; "
        "docs/transfer.md)",
    )
    parser.add_argument(
        "--prune",
        action=argparse.BooleanOptionalAction,
        default=None,
        help="with --worlds, MAP-Elites under the lower-half or worst statistic: stop simulating a robot in more "
        "worlds once it cannot beat its cell's elite; the same run, fewer simulations a generation "
        "(default: the config's evaluation.prune, else on for a new run; docs/transfer.md)",
    )


def world_from_args(args: argparse.Namespace) -> World | None:
    """The world --world names, read and checked for the evaluation; None without the option."""
    if getattr(args, "world", None) is None:
        return None
    from modbot.simulation.world import load_world

    return load_world(args.world)


def with_world(settings: EvalSettings, args: argparse.Namespace) -> EvalSettings:
    """`settings` (a run's, or the defaults) in the world --world names, if it names one (in
    that one world: a robust run's K worlds give way to it)."""
    world = world_from_args(args)
    return settings if world is None else dataclasses.replace(settings, world=world, worlds=())
