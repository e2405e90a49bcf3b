"""`modbot random`, `modbot evaluate`, `modbot export-mjcf` end to end (subprocesses)."""

from __future__ import annotations

import json
import os
import re
from pathlib import Path

import mujoco
import pytest

from helpers import CliResult, assert_one_line_error, run_cli
from modbot.genome.io import load_genome, save_genome
from modbot.genome.tree import Genome, rect, servo
from modbot.simulation.builder import build_model
from modbot.simulation.evaluate import evaluate
from modbot.simulation.phenotype import realise


def modbot(*args: str, cwd: Path) -> CliResult:
    return run_cli(*args, cwd=cwd)


def test_random_then_evaluate(tmp_path: Path) -> None:
    p = modbot("random", "--seed", "12", "-o", "f.json", cwd=tmp_path)
    assert p.returncode == 0, p.stderr
    assert "wrote f.json" in p.stdout
    genome = load_genome(tmp_path / "f.json")
    assert json.loads((tmp_path / "f.json").read_text())["meta"] == {"seed": 12}
    p = modbot("evaluate", "f.json", cwd=tmp_path)
    assert p.returncode == 0, p.stderr
    first = p.stdout.splitlines()[0]
    m = re.fullmatch(
        r"fitness (\d+\.\d{4}) m  descriptors \(m, j\) = \((\d+), (\d+)\)  "
        r"realised modules (\d+)",
        first,
    )
    assert m, first
    r = evaluate(genome)
    assert float(m.group(1)) == pytest.approx(r.fitness, abs=5e-5)
    assert (int(m.group(2)), int(m.group(3)), int(m.group(4))) == (r.m, r.j, r.size)
    dropped = realise(genome).dropped
    assert len(p.stdout.splitlines()) == 1 + len(dropped)


def test_evaluate_lists_modules_not_realised(tmp_path: Path) -> None:
    g = Genome(rect(**{"+x": servo((0.5, 1.0, 0, 0), 0, **{"-z": rect()})}))
    save_genome(g, tmp_path / "g.json")
    p = modbot("evaluate", "g.json", cwd=tmp_path)
    assert p.returncode == 0, p.stderr
    assert "realised modules 2" in p.stdout
    assert "not realised: +x/-z (intersects the ground)" in p.stdout


def test_same_seed_same_file_other_seed_other_file(tmp_path: Path) -> None:
    for name, seed in (("a.json", "5"), ("b.json", "5"), ("c.json", "6")):
        assert modbot("random", "--seed", seed, "-o", name, cwd=tmp_path).returncode == 0
    a, b, c = ((tmp_path / n).read_bytes() for n in ("a.json", "b.json", "c.json"))
    assert a == b
    assert a != c


def test_export_mjcf_loads_with_the_same_model(tmp_path: Path) -> None:
    g = Genome(
        rect(
            **{
                "+x": servo((1.2, 1.5, 0, 0), orientation=1, **{"+x": rect()}),
                "-x": servo((1.2, 1.5, 1.57, 0), orientation=1, **{"+x": rect()}),
                "+z": rect(),
            }
        )
    )
    save_genome(g, tmp_path / "g.json")
    p = modbot("export-mjcf", "g.json", "-o", "robot.xml", cwd=tmp_path)
    assert p.returncode == 0, p.stderr
    assert "robot.xml" in p.stdout
    loaded = mujoco.MjModel.from_xml_path(str(tmp_path / "robot.xml"))
    built = build_model(realise(g)).model
    assert (loaded.nbody, loaded.nu, loaded.njnt, loaded.ngeom) == (built.nbody, built.nu, built.njnt, built.ngeom)
    assert loaded.opt.timestep == built.opt.timestep
    assert loaded.body_mass.sum() == pytest.approx(built.body_mass.sum())
    assert (loaded.actuator_forcerange == built.actuator_forcerange).all()


def assert_cannot_write(p: CliResult) -> None:
    assert_one_line_error(p, "modbot: error: cannot write")


def test_output_in_a_missing_directory_is_one_line_error(tmp_path: Path) -> None:
    assert_cannot_write(modbot("random", "--seed", "1", "-o", str(tmp_path / "missing" / "f.json"), cwd=tmp_path))
    assert not (tmp_path / "missing").exists()


@pytest.mark.skipif(os.name == "nt" or os.geteuid() == 0, reason="root can write anywhere")
def test_output_in_a_read_only_directory_is_one_line_error(tmp_path: Path) -> None:
    locked = tmp_path / "locked"
    locked.mkdir()
    locked.chmod(0o500)
    try:
        assert_cannot_write(modbot("random", "--seed", "1", "-o", str(locked / "f.json"), cwd=tmp_path))
    finally:
        locked.chmod(0o700)


def test_unwritable_mjcf_output_is_one_line_error(tmp_path: Path) -> None:
    save_genome(Genome(rect()), tmp_path / "g.json")
    # a path "under" a regular file cannot be created, whoever runs the test
    assert_cannot_write(modbot("export-mjcf", "g.json", "-o", str(tmp_path / "g.json" / "robot.xml"), cwd=tmp_path))


def test_export_of_a_malformed_file_is_one_line_error(tmp_path: Path) -> None:
    (tmp_path / "bad.json").write_text('{"format": "modbot-genome", "version": 9, "robot": {}}')
    p = modbot("export-mjcf", "bad.json", "-o", "robot.xml", cwd=tmp_path)
    assert_one_line_error(p, "newer")
    assert not (tmp_path / "robot.xml").exists()


def test_missing_genome_file(tmp_path: Path) -> None:
    p = modbot("evaluate", "nope.json", cwd=tmp_path)
    assert assert_one_line_error(p) == "modbot: error: nope.json: no such genome file"
