"""Which robot a command means: one resolver for every command that takes a robot.

A robot is named as a genome file (.json), a robot file written by `modbot assemble`
(robot.yaml, or .json with ``format: modbot-robot``), or a cell M,J of a run (the run
folder given with --run, default: the newest run under ./runs/). The answer carries the
robot file (a genome gets the default servo mapping), a short name for output files, the
evaluation settings of the run it came from and the fitness that run recorded.
"""

from __future__ import annotations

import os
import re
from dataclasses import dataclass
from pathlib import Path

from modbot.config.schema import resolve_config
from modbot.errors import ModbotError
from modbot.genome.io import load_genome
from modbot.repertoire import Cell, as_cell
from modbot.robot.file import (
    DEFAULT_MODEL,
    FORMAT,
    Provenance,
    RobotFile,
    load_robot_file,
    robot_from_genome,
)
from modbot.simulation.evaluate import EvalSettings
from modbot.storage import RUNNING, RunStore, is_run, open_archive
from modbot.userfiles import parse_json, read_user_file

#: Suffixes that make a ROBOT argument a file even when the file does not exist (so a typo
#: says "no such genome file", not "cannot read cell").
FILE_SUFFIXES = (".json", ".yaml", ".yml")
#: What a cell looks like before parse_cell checks it ("3,2", "(3, 2)", "3x2").
_CELL_LIKE = re.compile(r",|^\W*\d+\s*x\s*\d+")


class RobotChoiceError(ModbotError):
    """The arguments do not name exactly one robot."""


@dataclass(frozen=True)
class RobotChoice:
    """The robot, a short name for file names, how its run evaluated it, and where it is from.

    `warnings` are for the user (e.g. the run a robot file names is gone, so the paper's
    default evaluation settings are used); commands print them as warnings.
    """

    robot: RobotFile
    name: str
    settings: EvalSettings
    recorded_fitness: float | None
    source: str = ""
    cell: Cell | None = None
    warnings: tuple[str, ...] = ()
    #: the genome or robot file it was read from (None: a cell of a run)
    file: Path | None = None
    #: a run that draws its worlds afresh every generation: the generation whose K worlds
    #: `settings` holds, where the robot was scored (None: a run that draws them once, or none)
    worlds_generation: int | None = None

    def title(self) -> str:
        """One line saying which robot this is and the fitness its run recorded."""
        what = self.source or self.name
        if self.recorded_fitness is None:
            return what
        return f"{what}: fitness in the run {self.recorded_fitness:.4f} m"


def is_file_argument(text: str) -> bool:
    """True when ROBOT names a file (it exists, or ends in .json / .yaml / .yml)."""
    p = Path(text)
    return p.suffix.lower() in FILE_SUFFIXES or p.is_file()


def _run_settings(run_dir: str | Path, generation: int | None) -> tuple[EvalSettings, tuple[str, ...], int | None]:
    """The evaluation settings of the run a robot came from (a run that draws its worlds
    afresh every generation: the worlds of `generation`, where the robot was scored).

    A robot file outlives the run it was taken from: when that run is gone, the paper's
    defaults are used and a warning says so. A run that is there but cannot be read (a
    damaged store, a stored config that does not validate) is an error, never a silent
    fallback: the robot would be evaluated differently from how its run did.
    """
    if not is_run(Path(run_dir)):
        return (
            EvalSettings(),
            (f"the robot's run {run_dir} is not there: using the default evaluation settings (2 s + 20 s)",),
            None,
        )
    with RunStore.open(run_dir) as store:
        config = resolve_config(store.algorithm, store.config(), source=str(store.path))
    redrawn = generation if config.evaluation.redraw and config.evaluation.worlds is not None else None
    return config.evaluation.settings(generation), (), redrawn


def _is_robot_json(path: Path) -> bool:
    """A .json file is a robot file when its format says so (else it is read as a genome)."""
    try:
        data = parse_json(read_user_file(path, "file", ModbotError), None, ModbotError)
    except ModbotError:
        return False  # the genome reader reports what is wrong with it
    return isinstance(data, dict) and data.get("format") == FORMAT


def robot_from_file(path: Path, model: str = DEFAULT_MODEL) -> RobotChoice:
    """A genome file or a robot file (by content for .json, else a robot file)."""
    if path.suffix.lower() == ".json" and not _is_robot_json(path):
        genome = load_genome(path)
        robot = robot_from_genome(genome, model=model)
        return RobotChoice(robot, path.stem, EvalSettings(), None, f"genome file {path}", file=path)
    robot = load_robot_file(path)
    prov = robot.provenance
    if prov is None:
        return RobotChoice(robot, path.stem, EvalSettings(), None, f"robot file {path}", file=path)
    settings, warnings, redrawn = _run_settings(prov.run, prov.generation)
    return RobotChoice(
        robot,
        f"{Path(prov.run).name}-cell-{prov.cell[0]}-{prov.cell[1]}",
        settings,
        prov.fitness,
        f"robot file {path}",
        prov.cell,
        warnings,
        file=path,
        worlds_generation=redrawn,
    )


def robot_from_cell(
    cell: str | Cell, run: str | os.PathLike[str] | None, model: str = DEFAULT_MODEL, *, newest: bool = True
) -> RobotChoice:
    """The elite of a cell ("3,2" or (3, 2)) of a run; with ``run=None`` the newest run under
    ./runs/ (the command line's default) unless ``newest`` is False, then an error."""
    wanted = as_cell(cell)
    archive = open_archive(run, newest=newest)
    elite = archive.elite(wanted)
    prov = Provenance(
        str(archive.run_dir.resolve()), archive.algorithm, archive.seed, wanted, elite.fitness, elite.generation
    )
    robot = robot_from_genome(elite.genome, prov, model=model)
    settings, warnings, redrawn = _run_settings(archive.run_dir, elite.generation)
    if run is None and archive.status == RUNNING:  # the newest run was taken: say it is not done
        warnings += (f"no --run given: took the newest run, {archive.run_dir}, which is still running",)
    return RobotChoice(
        robot,
        f"{archive.name}-cell-{wanted[0]}-{wanted[1]}",
        settings,
        elite.fitness,
        f"cell {wanted[0]},{wanted[1]} of {archive.run_dir}",
        wanted,
        warnings,
        worlds_generation=redrawn,
    )


def choose_robot(
    robot: str | Path | None, run: Path | None, robot_file: Path | None = None, model: str = DEFAULT_MODEL
) -> RobotChoice:
    """The robot named by ROBOT (a file or a cell M,J), its --run, or --robot FILE.

    `robot_file` is `modbot play`'s older `--robot FILE`, kept working; it is the same as
    naming the file as ROBOT.
    """
    if robot_file is not None:
        if robot is not None:
            raise RobotChoiceError(f"give either ROBOT ({robot}) or --robot FILE, not both")
        robot = robot_file
    if robot is None:
        raise RobotChoiceError(
            "say which robot: a genome file (.json), a robot file (robot.yaml) or a cell M,J (of --run DIR)"
        )
    text = str(robot)
    if is_file_argument(text):
        if run is not None:
            raise RobotChoiceError(f"--run goes with a cell M,J; {text} is a file that names its robot itself")
        return robot_from_file(Path(text), model)
    if not _CELL_LIKE.search(text):
        raise RobotChoiceError(
            f"{text}: no such file, and not a cell M,J (a robot is a genome .json, a robot file .yaml or a cell)"
        )
    return robot_from_cell(text, run, model)
