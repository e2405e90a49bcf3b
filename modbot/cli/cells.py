"""`modbot cells`: the filled cells of a run's repertoire, with the fitness of each elite
(`modbot.analysis.cells`), or with --risk their transfer-risk ranking (`modbot.transfer.run_risk`,
as `Run.risk` has it)."""

from __future__ import annotations

import argparse
from pathlib import Path
from typing import TYPE_CHECKING

from modbot.cli import bench_args
from modbot.errors import ModbotError

if TYPE_CHECKING:
    from modbot.hardware.config import HardwareConfig


def _cells(args: argparse.Namespace) -> int:
    extra = (args.hardware, args.workers, args.top, args.worlds, args.samples)
    if not args.risk and any(v is not None for v in extra):
        raise ModbotError("--hardware, --workers, --top, --worlds and --samples go with --risk")
    if args.risk:
        return _risk(args)
    from modbot.analysis.cells import cell_listing

    print("\n".join(cell_listing(args.run, args.sort)))
    return 0


def _risk(args: argparse.Namespace) -> int:
    """`--risk`: the elites re-evaluated as the bench plays them and ranked (modbot.transfer)."""
    from modbot.search.backend import Backend
    from modbot.transfer.risk import risk_lines
    from modbot.transfer.run_risk import RiskRequest, rank_run

    request = RiskRequest(
        run=args.run,
        hardware=args.hardware,
        top=args.top,
        seed=args.seed,
        worlds=args.worlds,
        samples=args.samples,
        backend=Backend(workers=args.workers),
    )
    ranking = rank_run(request)
    if not ranking.risks:
        print(f"run {ranking.run_dir}: no elites yet")
        return 0
    print("\n".join(risk_lines(ranking.risks, ranking.title, ranking.options)))
    return 0


def hardware_config(path: Path | None) -> HardwareConfig:
    """The bench's config (--hardware), else the loader's defaults (1 Mbps, 50 Hz, AX-18A)."""
    from modbot.transfer.run_risk import bench_config

    return bench_config(path)


def _add_risk_arguments(p: argparse.ArgumentParser) -> None:
    """--risk and the options that go with it."""
    p.add_argument("--risk", action="store_true", help="rank the elites by transfer risk (see above)")
    p.add_argument(
        "--hardware",
        type=Path,
        default=None,
        help="with --risk: the bench's hardware config (default: the loader's defaults, 1 Mbps, 50 Hz, AX-18A)",
    )
    p.add_argument(
        "--top",
        type=bench_args.integer("--top", lo=1, hi=100_000),
        default=None,
        help="with --risk: check only the N fittest elites (default: all)",
    )
    p.add_argument(
        "--seed",
        type=bench_args.seed,
        default=0,
        help="with --risk: seed of the worlds drawn (default 0; the same seed gives the same ranking)",
    )
    p.add_argument(
        "--worlds",
        type=Path,
        default=None,
        metavar="FILE",
        help="with --risk: the world distribution to draw from (e.g. calibrate --robot's around your bench; "
        "default: sim_models/worlds/bench-spread.yaml)",
    )
    p.add_argument(
        "--samples",
        type=bench_args.integer("--samples", lo=1, hi=10_000),
        default=None,
        help="with --risk: worlds each elite is played in (default 16)",
    )
    p.add_argument(
        "--workers",
        type=bench_args.integer("worker processes", lo=1, hi=bench_args.MAX_WORKERS),
        default=None,
        help="with --risk: worker processes (default: one per core; the ranking does not depend on it)",
    )


def register(sub: argparse._SubParsersAction[argparse.ArgumentParser]) -> None:
    p = sub.add_parser(
        "cells",
        help="list the filled cells M,J of a run's repertoire with their fitness",
        description="List the filled cells M,J of a run's repertoire (M non-movable modules, the root "
        "included, and J joints), the fitness and generation of each elite, the best one marked. Any "
        "cell can then be built (modbot assemble M,J), watched (modbot view M,J / modbot video M,J) or "
        "played (modbot play M,J). --risk ranks the elites by transfer risk instead: each is "
        "re-evaluated as the bench plays it (the wave held at the rate the bus budget of --hardware allows, "
        "a tick of bus time late, its speed and torque limits) in worlds drawn from a world distribution "
        "(default sim_models/worlds/bench-spread.yaml: floor, masses, servo strength and speed, dead time, "
        "backlash, dead band, supply), with each elite's predicted ratio and its interval, safest first "
        "(docs/assembly.md).",
    )
    p.add_argument(
        "--run",
        type=Path,
        default=None,
        help="run folder (default: the newest run under ./runs/); for an experiment name one run, "
        "e.g. OUT/map-elites/rep-03",
    )
    p.add_argument(
        "--sort",
        choices=("cell", "fitness", "rechecked"),
        default="cell",
        help="order of the listing: by cell, by fitness, or a rechecked run's recheck first (default: by cell)",
    )
    _add_risk_arguments(p)
    p.set_defaults(func=_cells)
