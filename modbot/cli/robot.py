"""`modbot random`, `modbot evaluate`, `modbot export-mjcf`: one robot at a time."""

from __future__ import annotations

import argparse
from pathlib import Path

import numpy as np

from modbot.errors import ModbotError
from modbot.genome.io import load_genome, save_genome
from modbot.genome.operators import random_genome
from modbot.simulation.builder import to_mjcf
from modbot.simulation.evaluate import evaluate_phenotype
from modbot.simulation.phenotype import realise


def _random(args: argparse.Namespace) -> int:
    genome = random_genome(np.random.default_rng(args.seed))
    _write_checked(args.output, lambda p: save_genome(genome, p, meta={"seed": args.seed}))
    m, j = realise(genome).descriptors
    print(f"wrote {args.output}: {genome.size()} modules in the genome, realised (m, j) = ({m}, {j})")
    return 0


def _evaluate(args: argparse.Namespace) -> int:
    phenotype = realise(load_genome(args.genome))
    result = evaluate_phenotype(phenotype)
    m, j = result.m, result.j
    if result.valid:
        print(f"fitness {result.fitness:.4f} m  descriptors (m, j) = ({m}, {j})  realised modules {result.size}")
    else:
        print(f"fitness invalid ({result.reason})  descriptors (m, j) = ({m}, {j})  realised modules {result.size}")
    for path, why in phenotype.dropped:
        print(f"  not realised: {path} ({why})")
    return 0 if result.valid else 1


def _export(args: argparse.Namespace) -> int:
    xml = to_mjcf(realise(load_genome(args.genome)))
    _write_checked(args.output, lambda p: Path(p).write_text(xml, encoding="utf-8"))
    print(f"wrote {args.output} (open it with: python -m mujoco.viewer --mjcf {args.output})")
    return 0


def _write_checked(path: Path, write) -> None:  # type: ignore[no-untyped-def]
    try:
        write(path)
    except OSError as exc:
        raise ModbotError(f"cannot write {path}: {exc.strerror or exc}") from None


def register(sub: argparse._SubParsersAction[argparse.ArgumentParser]) -> None:
    p = sub.add_parser("random", help="write a random robot genome")
    p.add_argument("--seed", type=int, default=0, help="random seed (default 0)")
    p.add_argument("-o", "--output", type=Path, required=True, help="genome file to write (JSON)")
    p.set_defaults(func=_random)

    p = sub.add_parser("evaluate", help="simulate a genome: fitness, descriptors (m, j), size")
    p.add_argument("genome", type=Path, help="genome file (JSON)")
    p.set_defaults(func=_evaluate)

    p = sub.add_parser("export-mjcf", help="write a genome's MuJoCo model (MJCF XML)")
    p.add_argument("genome", type=Path, help="genome file (JSON)")
    p.add_argument("-o", "--output", type=Path, required=True, help="MJCF file to write")
    p.set_defaults(func=_export)
