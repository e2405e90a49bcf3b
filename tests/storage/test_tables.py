"""A run's tables as rows (`modbot.storage.tables`): read in one snapshot of the store."""

from __future__ import annotations

from pathlib import Path

from helpers.store import RECORDS, write_store
from modbot.storage import RunStore
from modbot.storage.tables import run_tables


def test_a_snapshot_does_not_see_a_generation_committed_meanwhile(tmp_path: Path) -> None:
    run = write_store(tmp_path / "run", generations=2)
    with RunStore.open(run) as reader:
        with reader.snapshot():
            before = len(reader.generations())
            with RunStore.open(run, readonly=False) as writer:  # the run goes on
                writer.commit_generation(RECORDS[2])
            assert len(reader.generations()) == before == 2
        assert len(reader.generations()) == 3


def test_the_tables_of_a_hand_written_store(tmp_path: Path) -> None:
    run = write_store(tmp_path / "run")
    with RunStore.open(run) as store:
        generations, evaluations, elites = run_tables(store)
    assert [r["gen"] for r in generations.records()] == [0, 1, 2]
    assert generations.records()[2]["max_fitness"] is None  # an all-invalid generation
    assert [(r["gen"], r["fitness"]) for r in evaluations.records()][:2] == [(0, 0.5), (0, None)]
    assert [(r["m"], r["j"], r["fitness"], r["generation"]) for r in elites.records()] == [
        (1, 0, 0.3, 0),
        (2, 1, 0.9, 1),
        (3, 2, 0.1, 1),
    ]
    assert elites.kind("genome") == "str" and elites.kind("fitness") == "float" and elites.kind("m") == "int"
