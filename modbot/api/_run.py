"""`Run`: one run folder, read-only; `open_run` opens one by its path.

run = modbot.open_run("runs/quickstart")
run.status, run.config.evaluations
run.history(as_frame=True)        # a pandas DataFrame, one row per generation
run.robot(run.best()).evaluate()
run.risk(hardware="hardware_configs/emerge_ax18a_u2d2.yaml", top=10)   # the transfer-risk ranking
run.recheck.best                  # a robust run's best, simulated again in worlds its search never saw
"""

from __future__ import annotations

import os
from collections.abc import Callable
from pathlib import Path
from typing import TYPE_CHECKING, Any, Literal, overload

from modbot.api._args import as_path

if TYPE_CHECKING:
    from modbot.api._robot import Robot
    from modbot.config.schema import RunConfig
    from modbot.repertoire import Elite, Recheck, RunArchive
    from modbot.search.runner import Progress
    from modbot.storage import RunStore
    from modbot.transfer.risk import EliteRisk


class Run:
    """A run folder (its run.sqlite), read-only. Every read opens the store afresh, so a run
    that is still going shows its latest committed generation. Made by `modbot.open_run`
    and `modbot.evolve`."""

    def __init__(self, path: Path) -> None:
        self._path = path

    def __repr__(self) -> str:
        return f"Run({str(self._path)!r})"

    def _store(self) -> RunStore:
        from modbot.storage import RunStore

        return RunStore.open(self._path)

    def _archive(self) -> RunArchive:
        from modbot.storage import open_archive

        return open_archive(self._path)

    @property
    def path(self) -> Path:
        """The run folder."""
        return self._path

    @property
    def algorithm(self) -> str:
        """``ea``, ``nsga2`` or ``map-elites``."""
        with self._store() as store:
            return store.algorithm

    @property
    def seed(self) -> int:
        """The run's random seed."""
        with self._store() as store:
            return store.seed

    @property
    def status(self) -> str:
        """``running`` (or stopped before its end: resumable), ``finished`` or ``stalled``."""
        with self._store() as store:
            return store.status

    @property
    def config(self) -> RunConfig:
        """The run's configuration (frozen): ``config.evaluations``, ``config.evaluation``..."""
        from modbot.search.stored import run_config

        return run_config(self._path)

    @overload
    def history(self, *, as_frame: Literal[False] = False) -> list[dict[str, Any]]: ...
    @overload
    def history(self, *, as_frame: Literal[True]) -> Any: ...
    def history(self, *, as_frame: bool = False) -> list[dict[str, Any]] | Any:
        """One record per committed generation (the columns of docs/export.md's
        generations table: gen, evaluations, max_fitness, mean_fitness, qd_score, coverage...).

            rows = run.history()                  # list of dicts
            frame = run.history(as_frame=True)    # pandas DataFrame (needs pandas)
        """
        from modbot.storage.tables import generations_table

        with self._store() as store:
            table = generations_table(store)
        if not as_frame:
            return table.records()
        return _frame(table.columns, table.rows)

    def export(self, out: str | os.PathLike[str], *, format: str = "csv") -> list[Path]:
        """Write the generations, evaluations and elites tables to ``out`` (docs/export.md),
        as `modbot export` does; the files written.

            run.export("tables")                       # tables/generations.csv, ...
            run.export("tables", format="parquet")     # needs pyarrow
        """
        from modbot.analysis.export import ExportRequest, export

        return export(ExportRequest(run=self._path, out=as_path(out, "out"), format=format))

    def resume(
        self,
        evaluations: int | None = None,
        *,
        workers: int | None = None,
        on_generation: Callable[[Progress], None] | None = None,
        on_info: Callable[[str], None] | None = None,
        on_warning: Callable[[str], None] | None = None,
    ) -> Run:
        """Continue the run to its budget (one stopped by Ctrl-C, a kill or a lost worker),
        or extend a finished one to a larger budget ``evaluations``, as `modbot evolve
        --resume` does: it ends exactly where an uninterrupted run would. Its stored config
        and seed win (a smaller budget is an error); a finished run with nothing left to do
        returns at once. Callbacks as `modbot.evolve`'s.

            run = modbot.open_run("runs/small").resume()            # after a Ctrl-C
            run = modbot.open_run("runs/small").resume(evaluations=400)
        """
        from modbot.api._args import events
        from modbot.api._requests import EvolveOptions, evolve_request
        from modbot.search.evolve import RunHooks, evolve

        options: EvolveOptions = {"evaluations": evaluations, "workers": workers, "out": self._path}
        request = evolve_request(None, options, resume=True)
        evolve(request, RunHooks(events(on_info, on_warning), on_generation=on_generation))
        return self

    def risk(
        self,
        *,
        hardware: str | os.PathLike[str] | None = None,
        top: int | None = None,
        seed: int = 0,
        worlds: str | os.PathLike[str] | None = None,
        samples: int | None = None,
        workers: int | None = None,
    ) -> list[EliteRisk]:
        """The elites ranked by transfer risk, safest first, as `modbot cells --risk` ranks
        them: each re-evaluated as the bench of ``hardware`` (a hardware config; default: 1
        Mbps, 50 Hz, AX-18A) plays it, in ``samples`` worlds (default 16) drawn with ``seed``
        from ``worlds`` (a world distribution; default: sim_models/worlds/bench-spread.yaml);
        only the ``top`` fittest when given. The same ranking whatever ``workers``. Each
        `EliteRisk` has the cell, ``predicted`` (the predicted ratio bench / run fitness),
        ``interval`` (10th to 90th percentile), ``bench_ratio`` and ``to_dict()``.

            for r in run.risk(top=5): print(r.cell, r.predicted, r.interval)
        """
        from modbot.search.backend import Backend
        from modbot.transfer.run_risk import RiskRequest, rank_run

        request = RiskRequest(
            run=self._path,
            hardware=None if hardware is None else as_path(hardware, "hardware"),
            top=top,
            seed=seed,
            worlds=None if worlds is None else as_path(worlds, "worlds"),
            samples=samples,
            backend=Backend(workers=workers),
        )
        return list(rank_run(request).risks)

    def cells(self) -> list[tuple[int, int]]:
        """The filled cells (m, j), sorted.

        for cell in run.cells(): print(cell, run.elite(cell).fitness)
        """
        return sorted(self._archive().entries)

    def best(self) -> tuple[int, int] | None:
        """The cell of the best elite, None when the run has none yet."""
        return self._archive().best()

    @property
    def recheck(self) -> Recheck | None:
        """What the run's recheck found (``evaluation.recheck``): its best simulated again in
        worlds its search never saw, best first, None when the run makes none or has not ended.

        first = run.recheck.best          # .cell, .fitness (the search's), .rechecked
        """
        with self._store() as store:
            return store.recheck()

    def elite(self, cell: tuple[int, int] | str) -> Elite:
        """The elite of a cell, ``(3, 2)`` or ``"3,2"``: fitness, generation, genome.

        CellError when the cell is infeasible or empty (naming the nearest filled cells).
        """
        from modbot.repertoire import as_cell

        return self._archive().elite(as_cell(cell))

    def robot(self, cell: tuple[int, int] | str, *, model: str | None = None) -> Robot:
        """The elite of a cell as a robot (servo IDs assigned, ``model`` servos: AX-18A by default).

        robot = run.robot((3, 2))
        """
        from modbot.api._robot import Robot
        from modbot.robot.source import robot_from_cell

        kwargs = {} if model is None else {"model": model}
        return Robot(robot_from_cell(cell, self._path, newest=False, **kwargs), run=self._path)


def _frame(columns: tuple[str, ...], rows: list[tuple[Any, ...]]) -> Any:
    """A pandas DataFrame of the rows; ModbotError naming the install when pandas is missing."""
    from modbot.errors import ModbotError

    try:
        import pandas as pd
    except ImportError:
        raise ModbotError("as_frame=True needs pandas: pip install pandas (or use the list of records)") from None
    return pd.DataFrame.from_records(rows, columns=list(columns))


def open_run(path: str | os.PathLike[str]) -> Run:
    """Open the run in ``path`` (a run folder or its run.sqlite), checking that it is an
    intact run; never a guess: an experiment folder or a folder without a run is an error.

        run = modbot.open_run("runs/quickstart")
    """
    from modbot.storage import NoRunError, RunStore, resolve_run

    if path is None:  # a typed call cannot, an untyped one may
        raise NoRunError("open_run needs the path of a run folder")
    run_dir = resolve_run(as_path(path, "open_run's path"))
    with RunStore.open(run_dir):
        pass
    return Run(run_dir)
