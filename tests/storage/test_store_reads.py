"""The store's typed reads return exactly what was written, as rows or numpy columns."""

from __future__ import annotations

from dataclasses import replace
from pathlib import Path

import numpy as np
import pytest

from helpers.store import RECORDS, genome, write_store
from modbot.errors import StoreError
from modbot.genome.io import genome_to_dict
from modbot.storage import (
    FINISHED,
    RUNNING,
    EvaluationRow,
    GenerationRow,
    PopulationRow,
    RunInfo,
    RunStore,
)


def test_info_and_metadata(store_dir: Path) -> None:
    with RunStore.open(store_dir) as store:
        info = store.info()
        assert info == RunInfo(
            algorithm="map-elites",
            seed=7,
            status=RUNNING,
            created=1000.0,
            modbot_version=store.meta()["modbot_version"],
            budget=6,
            max_modules=5,
        )
        assert store.config()["limits"] == {"max_modules": 5, "max_depth": 4}
    with RunStore.open(store_dir, readonly=False) as store:
        store.mark_finished()
    with RunStore.open(store_dir) as store:
        assert store.status == FINISHED


def test_a_config_without_limits_gets_the_paper_grid(tmp_path: Path) -> None:
    with RunStore.open(write_store(tmp_path / "r", config={}, generations=0)) as store:
        assert store.max_modules == 20 and store.info().budget is None and store.repertoire().n_cells == 210


def test_generation_rows_and_columns(store_dir: Path) -> None:
    with RunStore.open(store_dir) as store:
        rows = store.generations()
        cols = store.generation_arrays()
        assert store.last_generation() == 2
    assert rows[0] == GenerationRow(
        gen=0,
        evaluations=3,
        max_fitness=0.5,
        mean_fitness=0.4,
        qd_score=0.8,
        coverage=2 / 15,
        filled=2,
        invalid=1,
        batch=3,
        wall_time=0.25,
    )
    assert rows[2]["max_fitness"] is None and rows[2]["mean_fitness"] is None
    assert [r["batch"] for r in rows] == [1 * 3, 2, 1]
    assert len(cols) == 3 and cols.gen.dtype == np.int64 and cols.filled.dtype == np.int64
    assert cols.evaluations.tolist() == [3, 5, 6] and cols.qd_score.tolist() == [0.8, 1.3, 1.3]
    assert cols.max_fitness[:2].tolist() == [0.5, 0.9] and np.isnan(cols.max_fitness[2])


def test_evaluations_and_population(store_dir: Path) -> None:
    with RunStore.open(store_dir) as store:
        evals = store.evaluations()
        pop = store.population()
        pop_cut = store.population(up_to_gen=0)
        arr = store.population_array(up_to_gen=1)
    assert evals[:2] == [EvaluationRow(0, 0, 0.5, 2, 1), EvaluationRow(0, 1, None, 1, 0)]
    assert [(e.gen, e.m, e.j) for e in evals] == [(r.gen, m, j) for r in RECORDS for _, m, j in r.fitness_m_j]
    assert pop_cut == [PopulationRow(0, 1, 0, 2), PopulationRow(0, 2, 1, 1)]
    assert len(pop) == 5 and pop[-1] == PopulationRow(2, 1, 0, 1)
    assert arr.dtype == np.int64 and arr.shape == (4, 4) and arr.tolist()[-1] == [1, 3, 2, 1]


def test_elites_latest_per_cell_and_as_of_a_generation(store_dir: Path) -> None:
    with RunStore.open(store_dir) as store:
        now = store.elites()
        then = store.elites(up_to_gen=0)
        history = store.elite_history()
        arrays = store.elite_arrays(up_to_gen=1)
        rep = store.repertoire()
    assert sorted(now) == [(1, 0), (2, 1), (3, 2)]
    assert now[(2, 1)].fitness == 0.9 and now[(2, 1)].generation == 1 and now[(2, 1)].cell == (2, 1)
    assert then[(2, 1)].fitness == 0.5 and (3, 2) not in then
    assert genome_to_dict(now[(3, 2)].genome) == genome_to_dict(genome(2))
    assert [(e.cell, e.generation) for e in history] == [((1, 0), 0), ((2, 1), 0), ((2, 1), 1), ((3, 2), 1)]
    assert arrays.rows.tolist() == [[0, 1, 0], [0, 2, 1], [1, 2, 1], [1, 3, 2]]  # by (m, j, gen)
    assert arrays.fitness.tolist() == [0.3, 0.5, 0.9, 0.1]
    assert rep.max_modules == 5 and rep.stats().qd_score == pytest.approx(1.3) and len(rep) == 3


def test_checkpoint_round_trip(tmp_path: Path) -> None:
    with RunStore.open(write_store(tmp_path / "r", generations=0)) as store:
        assert store.checkpoint() is None and store.last_generation() is None and store.generations() == []
        assert len(store.generation_arrays()) == 0 and store.elite_arrays().rows.shape == (0, 3)
        assert store.population_array().shape == (0, 4)
    with RunStore.open(write_store(tmp_path / "s", generations=2)) as store:
        assert store.checkpoint() == (1, {"at": 1})


def test_created_is_injected_and_recorded(tmp_path: Path) -> None:
    with RunStore.open(write_store(tmp_path / "r", generations=0, created=1234.5)) as store:
        assert store.created == 1234.5


def test_writes_are_refused_by_a_read_only_store(store_dir: Path) -> None:
    with RunStore.open(store_dir) as store, pytest.raises(StoreError, match="cannot write generation 3"):
        store.commit_generation(replace(RECORDS[0], gen=3))
