"""Load the run stores under the folders a user names, each into numpy arrays.

A folder with no run, or a store that cannot be read (not a modbot run, newer schema,
corrupted or truncated), is skipped with a warning so one bad run never costs the report.
Stores are opened read-only; nothing is ever written into a run folder. A run still in
progress is read up to its last committed generation (every table is cut at that
generation, so a generation committed while we read is ignored consistently).
"""

from __future__ import annotations

from collections.abc import Callable, Iterable, Sequence
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from modbot.errors import ModbotError, StoreError
from modbot.repertoire import Recheck, cell_count
from modbot.storage import ENDED, STALLED, RunStore, Skipped, find_stores

#: Algorithms in the order figures and tables list them; others follow alphabetically.
ALGORITHM_ORDER = ("ea", "nsga2", "map-elites")
DISPLAY_NAMES = {"ea": "EA", "nsga2": "NSGA-II", "map-elites": "MAP-Elites"}


class NoUsableRunsError(ModbotError):
    """None of the given folders held a readable run."""


def display_name(algorithm: str) -> str:
    return DISPLAY_NAMES.get(algorithm, algorithm)


def sort_algorithms(names: Iterable[str]) -> list[str]:
    """Paper order (EA, NSGA-II, MAP-Elites), then any other algorithm alphabetically."""
    known = [a for a in ALGORITHM_ORDER if a in set(names)]
    return known + sorted(set(names) - set(ALGORITHM_ORDER))


@dataclass
class RunData:
    """One run as arrays: everything the report needs, nothing that needs the store again.

    Per-generation arrays are aligned (index i is generation ``gens[i]``). ``best_so_far``
    is the running max of the batch maxima (the best fitness found up to that generation).
    Population rows and elite rows are (gen, m, j, value) arrays cut at the last generation.

    ``simulations`` is the exact cumulative count of robots simulated (what the budget
    counts); ``evaluations`` is where each generation sits on the report's evaluation axis:
    the same, except that the generation that crossed the budget is placed at the budget.
    A run asks whole batches, so its last generation overshoots by less than one batch;
    counting that generation at the budget lets runs of one budget meet at their ends.
    ``simulated`` and ``reused`` are each generation's counts of children.
    """

    path: Path
    algorithm: str
    seed: int
    status: str
    budget: int
    max_modules: int
    gens: np.ndarray
    evaluations: np.ndarray
    simulations: np.ndarray
    simulated: np.ndarray
    reused: np.ndarray
    batch_max: np.ndarray
    best_so_far: np.ndarray
    qd_score: np.ndarray
    coverage: np.ndarray
    filled: np.ndarray
    population: np.ndarray = field(repr=False)  # (n, 4) int: gen, m, j, count
    elite_rows: np.ndarray = field(repr=False)  # (n, 3) int gen, m, j
    elite_fitness: np.ndarray = field(repr=False)  # (n,) float
    stop_reason: str | None = None
    recheck: Recheck | None = None  # the run's recheck of its best (search/recheck.py)

    @property
    def finished(self) -> bool:
        """True once the run has ended (spent its budget, reached max_generations or stalled)."""
        return self.status in ENDED

    @property
    def last_gen(self) -> int:
        return int(self.gens[-1])

    @property
    def evaluations_done(self) -> int:
        """Robots simulated (exact)."""
        return int(self.simulations[-1])

    @property
    def axis_end(self) -> float:
        """Where the run ends on the evaluation axis (its budget once it has spent it)."""
        return float(self.evaluations[-1])

    @property
    def children(self) -> int:
        """Every child the run made, simulated or reused."""
        return int(self.simulated.sum() + self.reused.sum())

    @property
    def status_text(self) -> str:
        """ "finished", "stalled", or "running (up to generation N)" for a run still being written."""
        if self.status == STALLED:
            return "stalled (no new robot)"
        return "finished" if self.finished else f"{self.status} (up to generation {self.last_gen})"

    @property
    def label(self) -> str:
        """How the page names the run: its algorithm, seed and folder."""
        return f"{display_name(self.algorithm)} seed {self.seed} ({self.path})"

    def gen_at(self, evaluations: float) -> int | None:
        """The last generation whose cumulative evaluation count is <= ``evaluations``."""
        i = int(np.searchsorted(self.evaluations, evaluations, side="right")) - 1
        return None if i < 0 else int(self.gens[i])

    def repertoire(self, up_to_gen: int | None = None) -> dict[tuple[int, int], float]:
        """Best fitness per filled cell as of a generation (default: the last one)."""
        g = self.last_gen if up_to_gen is None else up_to_gen
        keep = self.elite_rows[:, 0] <= g
        out: dict[tuple[int, int], float] = {}
        # Rows are sorted by (m, j, gen): the last row of a cell is its best elite.
        for (m, j), f in zip(self.elite_rows[keep, 1:].tolist(), self.elite_fitness[keep].tolist()):
            out[(m, j)] = f
        return out

    @property
    def n_cells(self) -> int:
        return cell_count(self.max_modules)


def load_run(path: str | Path) -> RunData:
    """Read one store into a RunData (StoreError if it is unreadable or holds no generation)."""
    with RunStore.open(path, readonly=True) as store:
        info = store.info()
        if info.budget is None:
            raise StoreError(f"{store.path}: run store metadata is incomplete (no evaluation budget)")
        g = store.generation_arrays()
        if not len(g):
            raise StoreError(f"{store.path}: the run has not committed any generation yet")
        last = int(g.gen[-1])
        pop = store.population_array(up_to_gen=last)
        elites = store.elite_arrays(up_to_gen=last)
        recheck = store.recheck()
    best = np.fmax.accumulate(g.max_fitness)  # nan only until the first valid robot
    return RunData(
        path=Path(path),
        algorithm=info.algorithm,
        seed=info.seed,
        status=info.status,
        budget=info.budget,
        max_modules=info.max_modules,
        gens=g.gen,
        evaluations=np.minimum(g.evaluations, info.budget),
        simulations=g.evaluations,
        simulated=g.simulated,
        reused=g.reused,
        batch_max=g.max_fitness,
        best_so_far=best,
        qd_score=g.qd_score,
        coverage=g.coverage,
        filled=g.filled,
        population=pop,
        elite_rows=elites.rows,
        elite_fitness=elites.fitness,
        stop_reason=info.stop_reason,
        recheck=recheck,
    )


def load_runs(
    dirs: Sequence[str | Path],
    warn: Callable[[str], None],
    progress: Callable[[int, int], None] | None = None,
) -> tuple[list[RunData], list[Skipped]]:
    """Every readable run under ``dirs``; each skipped folder or store is passed to ``warn``,
    and ``progress(done, total)`` is called after each store is read.

    Raises NoUsableRunsError when nothing readable remains: one line that says why when a
    single folder or store was skipped (no warning before it), else after the warnings.
    """
    paths, skipped = find_stores(dirs)
    warnings = [f"skipped {s.path}: {s.reason}" for s in skipped]
    runs: list[RunData] = []
    for k, p in enumerate(paths, 1):
        if progress:
            progress(k - 1, len(paths))
        try:
            runs.append(load_run(p))
        except StoreError as exc:
            reason = str(exc)
            skipped.append(Skipped(p, reason))
            warnings.append(f"skipped {p}: {reason}" if str(p) not in reason else f"skipped: {reason}")
    if progress and paths:
        progress(len(paths), len(paths))
    names = ", ".join(str(d) for d in dirs)
    if not runs and len(skipped) == 1:
        raise NoUsableRunsError(f"no readable modbot run in {names}: {warnings[0]}")
    for line in warnings:
        warn(line)
    if not runs:
        raise NoUsableRunsError(
            f"no readable modbot run in {names}" + (f" ({len(skipped)} skipped, see warnings above)" if skipped else "")
        )
    order = sort_algorithms({r.algorithm for r in runs})
    runs.sort(key=lambda r: (order.index(r.algorithm), r.seed, str(r.path)))
    return runs, skipped


def by_algorithm(runs: Sequence[RunData]) -> dict[str, list[RunData]]:
    """Runs grouped per algorithm, in paper order."""
    out: dict[str, list[RunData]] = {a: [] for a in sort_algorithms({r.algorithm for r in runs})}
    for r in runs:
        out[r.algorithm].append(r)
    return out
