"""Time `modbot report` on a paper-sized experiment: 3 algorithms x 30 runs x 500 generations.

The stores are synthetic (written directly with RunStore.create + commit_generation) but
shaped like real runs: 200 evaluations per generation, saturating best fitness, QD-score and
coverage curves that differ per algorithm, a population of descriptors per generation and a
handful of elites with small real genomes. Usage: python benchmarks/report.py [--keep DIR]
"""

from __future__ import annotations

import argparse
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

from modbot.genome.operators import random_genome
from modbot.repertoire import Elite, feasible_cells
from modbot.storage import GenerationRecord, RunStore

ALGS = {"ea": (1.2, 0.15, 0.35), "nsga2": (0.9, 0.35, 0.6), "map-elites": (1.0, 0.97, 0.9)}
GENS, BATCH, RUNS = 500, 200, 30


def write_run(run_dir: Path, alg: str, seed: int) -> None:
    top, cov_end, pop_spread = ALGS[alg]
    rng = np.random.default_rng(seed)
    cells = feasible_cells(20)
    store = RunStore.create(
        run_dir, algorithm=alg, seed=seed, config={"algorithm": alg, "evaluations": GENS * BATCH, "batch_size": BATCH}
    )
    genomes = [random_genome(rng) for _ in range(4)]
    t = np.arange(1, GENS + 1) / GENS
    best = top * (1 + 0.1 * rng.standard_normal()) * (1 - np.exp(-5 * t))
    cover = np.clip(cov_end * (1 + 0.05 * rng.standard_normal()) * (1 - np.exp(-8 * t)), 1 / 210, 1)
    for g in range(GENS):
        filled = max(1, int(round(cover[g] * len(cells))))
        centre = np.array([6 + 2 * np.sin(g / 40 + seed), 5 + 2 * np.cos(g / 55)])
        ms = np.clip(np.round(rng.normal(centre[0], 1 + 6 * pop_spread, BATCH)), 1, 19).astype(int)
        js = np.clip(np.round(rng.normal(centre[1], 1 + 5 * pop_spread, BATCH)), 0, 20 - ms).astype(int)
        pop: dict[tuple[int, int], int] = {}
        for m, j in zip(ms.tolist(), js.tolist()):
            pop[(m, j)] = pop.get((m, j), 0) + 1
        batch_max = float(best[g] * (0.9 + 0.1 * rng.random()))
        elites: list[Elite] = []
        if g % 100 == 0:  # a handful of elites over the run
            m, j = cells[int(rng.integers(len(cells)))]
            elites = [Elite(cell=(m, j), fitness=float(best[g]), generation=g, genome=genomes[g // 100 % len(genomes)])]
        store.commit_generation(
            GenerationRecord(
                gen=g,
                evaluations=(g + 1) * BATCH,
                max_fitness=batch_max,
                mean_fitness=batch_max / 3,
                qd_score=float(filled * best[g] * 0.4),
                coverage=filled / len(cells),
                filled=filled,
                invalid=0,
                batch=BATCH,
                wall_time=0.0,
                fitness_m_j=[],
                population=pop,
                new_elites=elites,
                checkpoint={"gen": g},
            )
        )
    store.mark_finished()
    store.close()


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__)
    ap.add_argument("--keep", type=Path, help="build the stores here (reused if present) instead of a temp dir")
    args = ap.parse_args()
    root = args.keep or Path(tempfile.mkdtemp(prefix="modbot-bench-"))
    exp = root / "experiment"
    if not exp.exists():
        t0 = time.perf_counter()
        for alg in ALGS:
            for rep in range(RUNS):
                write_run(exp / alg / f"rep-{rep:02d}", alg, seed=rep)
        print(f"built {len(ALGS) * RUNS} synthetic stores x {GENS} generations in {time.perf_counter() - t0:.1f} s")
    t0 = time.perf_counter()
    subprocess.run([sys.executable, "-m", "modbot", "report", str(exp), "--out", str(root / "report")], check=True)
    print(
        f"modbot report on {len(ALGS) * RUNS} runs x {GENS} generations: {time.perf_counter() - t0:.1f} s "
        f"(target <= 60 s); report in {root / 'report'}"
    )


if __name__ == "__main__":
    main()
