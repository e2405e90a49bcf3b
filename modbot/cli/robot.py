"""`modbot random`, `modbot evaluate`, `modbot export-mjcf`: one robot at a time, each a
request that `modbot.robot.evaluation` runs (as `modbot.Robot.evaluate` / `.mjcf` do)."""

from __future__ import annotations

import argparse
from pathlib import Path

from modbot.cli import bench_args
from modbot.cli.robot_args import WARNINGS, add_robot_arguments, robot_name
from modbot.cli.servo_args import add_servo_profile_argument
from modbot.cli.world_args import add_world_argument
from modbot.userfiles import is_stdout


def _random(args: argparse.Namespace) -> int:
    from modbot.robot.evaluation import RandomRequest, write_random_genome

    drawn = write_random_genome(RandomRequest(seed=args.seed, output=args.output))
    if not drawn.to_stdout:  # on standard output the genome is all there is
        m, j = drawn.descriptors
        print(f"wrote {args.output}: {drawn.genome.size()} modules in the genome, realised (m, j) = ({m}, {j})")
    return 0


def _evaluate(args: argparse.Namespace) -> int:
    from modbot.robot.evaluation import EvaluateRequest, evaluate_robot

    request = EvaluateRequest(robot=robot_name(args), servo_profile=args.servo_profile, world=args.world)
    done = evaluate_robot(request, WARNINGS)
    result, choice = done.result, done.choice
    m, j = result.m, result.j
    if result.valid:
        print(f"fitness {result.fitness:.4f} m  descriptors (m, j) = ({m}, {j})  realised modules {result.size}")
        if result.reason:
            print(f"  note: {result.reason}")
        if done.settings.worlds:
            worlds = done.settings.worlds
            gen = choice.worlds_generation
            where = "" if gen is None else f" of generation {gen}, where it was scored (drawn afresh every generation)"
            print(f"  the {done.settings.statistic} of its distances in its run's {len(worlds)} worlds{where}")
    else:
        print(f"fitness invalid ({result.reason})  descriptors (m, j) = ({m}, {j})  realised modules {result.size}")
    for path, why in done.phenotype.dropped:
        print(f"  not realised: {path} ({why})")
    if done.profile is not None:
        print(f"  servo: {done.profile.label()}")
    elif done.settings.servo is not None:
        print("  servo: the calibrated profile of its run")
    if done.settings.world is not None:
        own = " (its run's)" if done.runs_world else ""
        print(f"  {done.settings.world.label()}{own}")
    if choice.recorded_fitness is not None:
        s = choice.settings
        servo = "" if done.runs_servo else ", with the run's own servo"
        if s.start is not None:
            servo = ", from the bench's start" + servo
        if not done.runs_world:
            servo += ", in the run's own world"
        print(
            f"  fitness recorded by its run: {choice.recorded_fitness:.4f} m "
            f"(evaluated as in the run: {s.warmup:g} s warm-up + {s.duration:g} s{servo})"
        )
    return 0 if result.valid else 1


def _export(args: argparse.Namespace) -> int:
    from modbot.robot.evaluation import MjcfRequest, export_mjcf
    from modbot.simulation.builder import START_KEY

    written = export_mjcf(MjcfRequest(robot=robot_name(args), output=args.output), WARNINGS)
    if is_stdout(written):
        return 0
    print(
        f"wrote {written} with the keyframe {START_KEY!r} (open it with: python -m mujoco.viewer "
        f"--mjcf {written}, or watch it move with: modbot view ...)"
    )
    return 0


def register(sub: argparse._SubParsersAction[argparse.ArgumentParser]) -> None:
    p = sub.add_parser(
        "random",
        help="write a random robot genome",
        description="Write a random genome (paper §III-A: size uniform in [1, 20], modules at random free "
        "sockets, random wave parameters) to a JSON genome file, and print what it realises as.",
    )
    p.add_argument("--seed", type=bench_args.seed, default=0, help="random seed, 0..2**32-1")
    p.add_argument("-o", "--output", type=Path, required=True, help="genome file (JSON) to write; - for stdout")
    p.set_defaults(func=_random)

    p = sub.add_parser(
        "evaluate",
        help="simulate a robot: fitness, descriptors (m, j), size",
        description="Simulate a robot the way a run evaluates it (2 s warm-up, then 20 s; or the run's "
        "own settings for a cell or a robot file of a run) and print its fitness (XY distance of the "
        "root over the window), its descriptors and the modules that are not realised. Exit code 1 "
        "when the simulation is invalid (unstable).",
    )
    add_robot_arguments(p)
    add_servo_profile_argument(p, default="the run's servo for a cell or its robot file, else the shipped one")
    add_world_argument(p, default="the run's world for a cell or its robot file, else the shipped physics")
    p.set_defaults(func=_evaluate)

    p = sub.add_parser(
        "export-mjcf",
        help="write a robot's MuJoCo model (MJCF XML)",
        description="Write the MuJoCo model of a robot as MJCF XML, with a keyframe 'start_pose' (every "
        "joint at its controller's t = 0 setpoint), for MuJoCo's own tools.",
    )
    add_robot_arguments(p)
    p.add_argument("-o", "--output", type=Path, required=True, help="MJCF file to write; - for standard output")
    p.set_defaults(func=_export)
