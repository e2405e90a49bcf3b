"""How big a run store gets: runs the real run loop and store with a stand-in evaluator that
realises each robot (true descriptors) and scores it with a cheap deterministic function,
so a long run's worth of generations is written in minutes; then extrapolates the size of a
100,000-evaluation store from the measured growth per generation.

    python benchmarks/store_size.py [--algorithm map-elites] [--evaluations 20000]
"""

from __future__ import annotations

import argparse
import hashlib
import tempfile
import time
from collections.abc import Sequence
from pathlib import Path

from modbot.config import resolve_config
from modbot.genome.io import genome_to_json
from modbot.genome.tree import Genome
from modbot.search.evaluators import Evaluator, OnDone
from modbot.search.runner import EvolutionRun
from modbot.simulation.evaluate import EvalSettings, EvaluationResult
from modbot.simulation.phenotype import realise
from modbot.storage import RunStore


class StandInEvaluator(Evaluator):
    """Real descriptors, pseudo-random but deterministic fitness in [0, 1) (no physics)."""

    def evaluate(
        self, genomes: Sequence[Genome], settings: EvalSettings, on_done: OnDone | None = None
    ) -> list[EvaluationResult]:
        out = []
        for g in genomes:
            ph = realise(g)
            m, j = ph.descriptors
            h = int.from_bytes(hashlib.blake2b(genome_to_json(g).encode(), digest_size=8).digest(), "big")
            out.append(EvaluationResult(h / 2**64, m, j, ph.size))
        return out


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__)
    ap.add_argument("--algorithm", default="map-elites")
    ap.add_argument("--evaluations", type=int, default=20_000)
    args = ap.parse_args()
    cfg = resolve_config(args.algorithm, {"evaluations": args.evaluations})
    with tempfile.TemporaryDirectory() as tmp:
        out = Path(tmp) / "run"
        t0 = time.perf_counter()
        with RunStore.create(out, algorithm=cfg.algorithm, seed=1, config=cfg.to_dict()) as store:
            run = EvolutionRun(cfg, 1, store)
            sizes = []
            while not run.done:
                run.step(StandInEvaluator())
                store.truncate_wal()
                sizes.append((run.evaluations, (out / "run.sqlite").stat().st_size))
            store.mark_finished()
        elapsed = time.perf_counter() - t0
        half = len(sizes) // 2
        (e0, s0), (e1, s1) = sizes[half], sizes[-1]
        per_eval = (s1 - s0) / (e1 - e0)
        projected = s1 + per_eval * (100_000 - e1)
        print(f"{cfg.algorithm}: {e1} evaluations in {len(sizes)} generations, {elapsed:.0f} s")
        print(f"  store size {s1 / 1e6:.2f} MB; growth {per_eval:.1f} B per evaluation over the second half")
        print(f"  projected 100,000-evaluation store: {projected / 1e6:.1f} MB (limit 100 MB)")


if __name__ == "__main__":
    main()
