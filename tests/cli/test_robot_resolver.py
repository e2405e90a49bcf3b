"""One way to name a robot: a genome file, a robot file (YAML or JSON) or CELL --run RUN,
the same for evaluate, export-mjcf (with its start-pose keyframe) and the others."""

from __future__ import annotations

import json
import re
import shutil
from pathlib import Path

import mujoco
import numpy as np
import pytest

from helpers import assert_one_line_error, run_main
from modbot.cli.main import build_parser
from modbot.cli.parsing import command_parsers
from modbot.control.wave import wave_setpoints
from modbot.genome.io import genome_to_dict, save_genome
from modbot.genome.tree import Genome, rect, servo
from modbot.robot.file import robot_from_genome, save_robot_file
from modbot.robot.source import choose_robot
from modbot.simulation.builder import START_KEY
from modbot.simulation.phenotype import realise
from modbot.storage import open_archive

ROBOT_COMMANDS = ("evaluate", "export-mjcf", "view", "video", "play", "firmware")


def _joint_cell(run: Path) -> tuple[int, int]:
    archive = open_archive(run)
    return max((c for c in archive.entries if c[1] >= 1), key=lambda c: (c[1], c))


def _deep_genome() -> Genome:
    """Breadth-first (actuator) order differs from MuJoCo's depth-first joint order here."""
    return Genome(
        rect(
            **{
                "+x": servo((0.5, 1.0, 0.3, 0.1), 1, **{"+x": rect(**{"+z": servo((0.3, 1.0, 1.0, -0.2), 0)})}),
                "+z": servo((-0.3, 1.5, 0.2, 0.0), 0),
            }
        )
    )


def test_every_robot_command_takes_the_same_arguments() -> None:
    parsers = command_parsers(build_parser())
    for name in ROBOT_COMMANDS:
        dests = {a.dest for a in parsers[name]._actions}
        assert {"robot", "run", "robot_file"} <= dests, name


def test_genome_robot_file_and_cell_name_the_same_robot(tiny_run: Path, tmp_path: Path) -> None:
    cell = _joint_cell(tiny_run)
    from_cell = choose_robot(f"{cell[0]},{cell[1]}", tiny_run)
    assert from_cell.cell == cell and from_cell.recorded_fitness == open_archive(tiny_run).entries[cell].fitness
    assert from_cell.settings.warmup == 0.2 and from_cell.settings.duration == 0.5  # the run's own settings
    save_robot_file(from_cell.robot, tmp_path / "robot.yaml")
    save_robot_file(from_cell.robot, tmp_path / "robot.json")
    save_genome(from_cell.robot.genome, tmp_path / "genome.json")
    for name in ("robot.yaml", "robot.json", "genome.json"):
        choice = choose_robot(str(tmp_path / name), None)
        assert genome_to_dict(choice.robot.genome) == genome_to_dict(from_cell.robot.genome), name
        assert choice.robot.servo_ids == from_cell.robot.servo_ids
    assert choose_robot(str(tmp_path / "robot.yaml"), None).settings == from_cell.settings  # from provenance
    assert choose_robot(None, None, tmp_path / "robot.yaml").name == from_cell.name  # play's --robot FILE
    genome_choice = choose_robot(str(tmp_path / "genome.json"), None)
    assert genome_choice.recorded_fitness is None and genome_choice.settings.total == 22.0
    assert genome_choice.source == f"genome file {tmp_path / 'genome.json'}"


def test_evaluate_a_cell_reproduces_the_recorded_fitness(tiny_run: Path, tmp_path: Path) -> None:
    cell = _joint_cell(tiny_run)
    r = run_main("evaluate", f"{cell[0]},{cell[1]}", "--run", tiny_run)
    assert r.returncode == 0, r.stderr
    printed = float(re.match(r"fitness (\d+\.\d+) m", r.stdout).group(1))  # type: ignore[union-attr]
    recorded = open_archive(tiny_run).entries[cell].fitness
    assert printed == pytest.approx(recorded, abs=5e-5)
    assert f"fitness recorded by its run: {recorded:.4f} m" in r.stdout
    assert "0.2 s warm-up + 0.5 s, from the bench's start" in r.stdout  # a new run's evaluation
    # the robot file assemble writes evaluates the same
    robot = choose_robot(f"{cell[0]},{cell[1]}", tiny_run).robot
    save_robot_file(robot, tmp_path / "robot.yaml")
    again = run_main("evaluate", tmp_path / "robot.yaml")
    assert again.returncode == 0 and again.stdout == r.stdout


def test_a_robot_file_whose_run_is_gone_is_evaluated_with_a_warning(tiny_run: Path, tmp_path: Path) -> None:
    moved = tmp_path / "run"
    shutil.copytree(tiny_run, moved)
    cell = _joint_cell(moved)
    save_robot_file(choose_robot(f"{cell[0]},{cell[1]}", moved).robot, tmp_path / "robot.yaml")
    shutil.rmtree(moved)
    r = run_main("evaluate", tmp_path / "robot.yaml")
    assert r.returncode in (0, 1)
    assert r.stderr.startswith("modbot: warning: the robot's run") and "default evaluation settings" in r.stderr
    assert len(r.stderr.strip().splitlines()) == 1


def test_export_mjcf_of_a_robot_file_has_the_start_pose_keyframe(tmp_path: Path) -> None:
    genome = _deep_genome()
    robot = robot_from_genome(genome)
    save_robot_file(robot, tmp_path / "robot.yaml")
    r = run_main("export-mjcf", tmp_path / "robot.yaml", "-o", tmp_path / "robot.xml")
    assert r.returncode == 0, r.stderr
    model = mujoco.MjModel.from_xml_path(str(tmp_path / "robot.xml"))
    assert model.nkey == 1 and mujoco.mj_id2name(model, mujoco.mjtObj.mjOBJ_KEY, 0) == START_KEY
    start = wave_setpoints(realise(genome).wave_params(), 0.0)
    assert np.allclose(model.key_ctrl[0], start)  # actuators in joint order hold the start pose
    for k, pm in enumerate(realise(genome).joints):
        jid = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_JOINT, f"j{pm.index}")
        assert model.key_qpos[0][model.jnt_qposadr[jid]] == pytest.approx(start[k], abs=1e-6)
    assert np.allclose(model.key_qpos[0][:7], model.qpos0[:7])  # the root where it is built
    # joint qpos order is not actuator order in this body: the mapping above was needed
    qpos_order = [int(model.jnt_qposadr[model.actuator_trnid[a, 0]]) for a in range(model.nu)]
    assert qpos_order != sorted(qpos_order)
    data = mujoco.MjData(model)
    mujoco.mj_resetDataKeyframe(model, data, 0)
    assert np.allclose(data.ctrl, start)


def test_robot_argument_errors_are_one_line(tiny_run: Path, tmp_path: Path) -> None:
    save_genome(Genome(rect()), tmp_path / "g.json")
    line = assert_one_line_error(run_main("evaluate", tmp_path / "g.json", "--robot", tmp_path / "g.json"))
    assert "not both" in line
    line = assert_one_line_error(run_main("evaluate", tmp_path / "g.json", "--run", tiny_run))
    assert "--run goes with a cell" in line
    line = assert_one_line_error(run_main("evaluate", "nothing-here"))
    assert "no such file, and not a cell M,J" in line
    assert_one_line_error(run_main("evaluate", tmp_path / "nope.yaml"), "nope.yaml: no such robot file")
    assert_one_line_error(run_main("export-mjcf", "-o", tmp_path / "x.xml"), "say which robot")
    assert_one_line_error(run_main("evaluate", "three,two", "--run", tiny_run), "write it as M,J")
    (tmp_path / "bad.json").write_text(json.dumps({"format": "modbot-robot", "version": 1}))
    assert_one_line_error(run_main("evaluate", tmp_path / "bad.json"), "bad.json", "joints")
