"""Which robot to play: a robot file, or the elite of a cell of a run (with its evaluation)."""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

from modbot.assembly.robot_file import Provenance, RobotFile, load_robot_file, robot_from_genome
from modbot.config.schema import resolve_config
from modbot.errors import ModbotError, StoreError
from modbot.repertoire import parse_cell
from modbot.simulation.evaluate import EvalSettings
from modbot.storage import RunStore, open_archive


@dataclass(frozen=True)
class RobotChoice:
    """The robot, a short name for file names, and how its run evaluated it."""

    robot: RobotFile
    name: str
    settings: EvalSettings
    recorded_fitness: float | None


def _run_settings(run_dir: str | Path) -> EvalSettings:
    """The evaluation settings of the run a robot came from (defaults if it is gone)."""
    try:
        with RunStore.open(run_dir) as store:
            return resolve_config(store.algorithm, store.config()).eval_settings
    except (StoreError, ModbotError):
        return EvalSettings()


def choose_robot(cell: str | None, run: Path | None, robot_file: Path | None, model: str = "AX-18A") -> RobotChoice:
    """From --robot FILE, or from CELL of --run (default: the newest run under ./runs/)."""
    if robot_file is not None:
        if cell is not None:
            raise ModbotError("give either a cell or --robot FILE, not both")
        robot = load_robot_file(robot_file)
        prov = robot.provenance
        settings = _run_settings(prov.run) if prov else EvalSettings()
        return RobotChoice(
            robot,
            robot_file.stem if prov is None else f"{Path(prov.run).name}-cell-{prov.cell[0]}-{prov.cell[1]}",
            settings,
            prov.fitness if prov else None,
        )
    if cell is None:
        raise ModbotError("say which robot: a cell M,J (of --run DIR) or --robot FILE")
    wanted = parse_cell(cell)
    archive = open_archive(run)
    elite = archive.elite(wanted)
    prov = Provenance(
        str(archive.run_dir.resolve()), archive.algorithm, archive.seed, wanted, elite.fitness, elite.generation
    )
    robot = robot_from_genome(elite.genome, prov, model=model)
    return RobotChoice(
        robot, f"{archive.name}-cell-{wanted[0]}-{wanted[1]}", _run_settings(archive.run_dir), elite.fitness
    )
