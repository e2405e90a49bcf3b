"""A store edited or damaged behind modbot's back: every typed read raises StoreError naming
the store, the table row and the column, and the CLI prints it as one line."""

from __future__ import annotations

import json
import zlib
from collections.abc import Callable
from pathlib import Path
from typing import Any

import numpy as np
import pytest

from helpers import assert_one_line_error, run_main
from helpers.store import genome, store_with_checkpoint, write_store
from modbot.cli.main import main
from modbot.config import resolve_config
from modbot.errors import StoreError
from modbot.genome.io import genome_to_dict
from modbot.search.runner import EvolutionRun
from modbot.storage import RunStore, open_archive

Read = Callable[[RunStore], Any]
Damage = Callable[..., Path]

#: (SQL that damages the store, the reads it must break, what the message says)
CASES: dict[str, tuple[str, list[Read], str]] = {
    "elite fitness is text": (
        "UPDATE elites SET fitness = 'fast' WHERE m = 3",
        [lambda s: s.elites(), lambda s: s.elite_arrays(), lambda s: s.repertoire(), lambda s: s.elite_history()],
        "elites row (m=3, j=2, gen=1): fitness is 'fast', expected a number",
    ),
    "elite fitness is infinite": (
        "UPDATE elites SET fitness = 9e999 WHERE m = 3",
        [lambda s: s.elites(), lambda s: s.elite_arrays(), lambda s: s.repertoire()],
        "elites row (m=3, j=2, gen=1): fitness is inf, expected a finite number",
    ),
    "elite cell is fractional": (
        "UPDATE elites SET m = 2.5 WHERE m = 3",
        [lambda s: s.elites(), lambda s: s.elite_arrays()],
        "elites row (m=2.5, j=2, gen=1): m is 2.5, expected an integer",
    ),
    "elite outside the run's grid": (
        "UPDATE elites SET m = 4, j = 4 WHERE m = 3",
        [lambda s: s.repertoire()],
        "cell 4,4 is outside the repertoire",
    ),
    "elite genome is not zlib": (
        "UPDATE elites SET genome = x'00ff00' WHERE m = 3",
        [lambda s: s.elites(), lambda s: s.repertoire()],
        "corrupted elite genome of cell (3, 2)",
    ),
    "elite genome is not a genome": (
        "UPDATE elites SET genome = ? WHERE m = 3",
        [lambda s: s.elites()],
        "elite genome of cell (3, 2): not a modbot genome",
    ),
    "generation statistic is text": (
        "UPDATE generations SET qd_score = 'lots' WHERE gen = 1",
        [lambda s: s.generations(), lambda s: s.generation_arrays()],
        "generations row (gen=1): qd_score is 'lots', expected a number",
    ),
    "generation count is fractional": (
        "UPDATE generations SET batch = 2.5 WHERE gen = 0",
        [lambda s: s.generations(), lambda s: s.generation_arrays()],
        "generations row (gen=0): batch is 2.5, expected an integer",
    ),
    "evaluation cell is text": (
        "UPDATE evaluations SET j = 'two' WHERE gen = 1 AND idx = 1",
        [lambda s: s.evaluations()],
        "evaluations row (gen=1, idx=1): j is 'two', expected a number",
    ),
    "population count is a blob": (
        "UPDATE population SET count = x'01' WHERE gen = 0 AND m = 1",
        [lambda s: s.population(), lambda s: s.population_array()],
        "population row (gen=0, m=1, j=0): count is b'\\x01', expected a number",
    ),
    "checkpoint is garbage": (
        "UPDATE checkpoint SET state = x'1234'",
        [lambda s: s.checkpoint()],
        "corrupted checkpoint",
    ),
    "checkpoint is not a mapping": (
        "UPDATE checkpoint SET state = ?",
        [lambda s: s.checkpoint()],
        "the checkpoint is not a mapping",
    ),
    "seed is text": (
        "UPDATE meta SET value = 'lucky' WHERE key = 'seed'",
        [lambda s: s.seed, lambda s: s.info()],
        "seed is 'lucky', expected an integer",
    ),
    "max_modules is text": (
        'UPDATE meta SET value = \'{"evaluations": 6, "limits": {"max_modules": "five"}}\' WHERE key = \'config\'',
        [lambda s: s.max_modules, lambda s: s.info(), lambda s: s.repertoire()],
        "limits.max_modules is 'five', expected an integer >= 1",
    ),
    "config is not JSON": (
        "UPDATE meta SET value = '{oops' WHERE key = 'config'",
        [lambda s: s.config(), lambda s: s.info()],
        "the stored config is not JSON",
    ),
    "algorithm is missing": (
        "DELETE FROM meta WHERE key = 'algorithm'",
        [lambda s: s.algorithm, lambda s: s.info()],
        "run store metadata is incomplete (no 'algorithm')",
    ),
}

_PARAMS = {
    "elite genome is not a genome": (zlib.compress(json.dumps({"format": "other"}).encode()),),
    "checkpoint is not a mapping": (zlib.compress(b"[1, 2]"),),
}


@pytest.mark.parametrize("case", sorted(CASES))
def test_damaged_rows_raise_store_error(damage: Damage, case: str) -> None:
    sql, reads, message = CASES[case]
    with RunStore.open(damage(sql, _PARAMS.get(case, ()))) as store:
        for read in reads:
            with pytest.raises(StoreError) as info:
                read(store)
            text = str(info.value)
            assert message in text and str(store.path) in text and "\n" not in text


def test_a_damaged_genome_only_breaks_the_reads_that_need_it(damage: Damage) -> None:
    with RunStore.open(damage("UPDATE elites SET genome = x'00' WHERE m = 3")) as store:
        assert store.elite_arrays().rows.shape == (4, 3)  # the analysis reads no genome
        assert set(store.elites(up_to_gen=0)) == {(1, 0), (2, 1)}  # the bad row is from generation 1
        assert len(store.generations()) == 3


def test_the_cli_reports_a_damaged_row_in_one_line(damage: Damage, capsys: pytest.CaptureFixture[str]) -> None:
    damage("UPDATE elites SET fitness = 'fast' WHERE m = 3")
    store_dir = damage("UPDATE generations SET coverage = 'all' WHERE gen = 2")
    with pytest.raises(StoreError, match="run store is damaged"):
        open_archive(store_dir)
    for argv in (
        ["cells", "--run", str(store_dir)],
        ["show", str(store_dir)],
        ["assemble", "1,0", "--run", str(store_dir)],
    ):
        result = run_main(*argv)
        assert result.returncode != 0
        assert_one_line_error(result, "run store is damaged")


def test_the_report_skips_a_damaged_run_with_a_warning(
    damage: Damage, tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    store_dir = damage("UPDATE population SET m = 'x' WHERE gen = 0 AND m = 1")
    # the only run is damaged: one line (issue 18), which says why
    result = run_main("report", store_dir, "--out", tmp_path / "rep")
    assert result.returncode != 0 and not (tmp_path / "rep").exists()
    assert_one_line_error(result, "no readable modbot run", "population row (gen=0, m='x', j=0): m is 'x'")
    # beside a readable run it is skipped with a warning, and the report is written
    write_store(tmp_path / "good")
    assert main(["report", str(store_dir), str(tmp_path / "good"), "--out", str(tmp_path / "rep"), "--no-gifs"]) == 0
    err = capsys.readouterr().err
    assert "modbot: warning: skipped" in err and "Traceback" not in err
    assert "population row (gen=0, m='x', j=0): m is 'x', expected a number" in err


@pytest.mark.parametrize(
    "row, problem",
    [
        ([9, 9, 0, 0.5, "GENOME"], "cell 9,9 is outside the repertoire"),
        ([1, 0, 0, "fast", "GENOME"], "fitness: expected a number"),
        ([1, 0, 0, 0.5, {"format": "other"}], "not a modbot genome"),
    ],
)
def test_a_damaged_checkpoint_repertoire_is_an_unreadable_checkpoint(tmp_path: Path, row: list, problem: str) -> None:
    cfg = resolve_config("map-elites", {"evaluations": 10, "limits": {"max_modules": 5}})
    good = [1, 0, 0, 0.5, genome_to_dict(genome())]
    state = {
        "rng": np.random.default_rng(1).bit_generator.state,
        "evaluations": 3,
        "algorithm": {"started": True},
        "repertoire": [good],
    }
    bad = [genome_to_dict(genome()) if v == "GENOME" else v for v in row]
    for name, rep in (("good", [good]), ("bad", [bad])):
        store_with_checkpoint(tmp_path / name, cfg.to_dict(), {**state, "repertoire": rep})
    with RunStore.open(tmp_path / "good") as store:
        run = EvolutionRun(cfg, 1, store)
        assert run.resumed_from == 0 and run.repertoire.state() == [good] and run.repertoire.max_modules == 5
    with RunStore.open(tmp_path / "bad") as store, pytest.raises(StoreError) as info:
        EvolutionRun(cfg, 1, store)
    assert "checkpoint of generation 0 is unreadable" in str(info.value) and problem in str(info.value)


def test_text_from_a_store_reaches_the_terminal_as_one_line(damage: Damage, capsys: pytest.CaptureFixture[str]) -> None:
    """SQLite keeps line breaks in text (an edited stop_reason, an error message with the
    offending SQL on its own line): the terminal gets one line per message."""
    from modbot.cli.lines import say, warn

    damage("UPDATE meta SET value = 'finished' WHERE key = 'status'")
    run = damage("INSERT INTO meta VALUES ('stop_reason', 'reached\nmodbot: error: forged')")
    result = run_main("show", run)
    assert result.returncode == 0, result.stderr
    assert "stopped    reached modbot: error: forged" in result.stdout
    assert not any(line.startswith("modbot: error") for line in result.stdout.splitlines())
    say("modbot: error: near line 1:\nSELECT x\n^")
    warn("skipped r: malformed\nschema")
    assert (
        capsys.readouterr().err
        == "modbot: error: near line 1: SELECT x ^\nmodbot: warning: skipped r: malformed schema\n"
    )
