"""Final-generation statistics between algorithms: summaries, pairwise tests, variances.

Pairwise Wilcoxon rank-sum tests are scipy's two-sided Mann-Whitney U (the same test),
p-values Holm-corrected with statsmodels over the pairs of one metric (one family per
metric); the effect size is Vargha-Delaney A12 = P(X > Y) + 0.5 P(X = Y). Homogeneity of
variances across all algorithms is scipy's Fligner-Killeen test. A test that cannot run
(an algorithm with fewer than 2 runs, a single algorithm, all values identical) is left
out with a note instead of failing the report.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from itertools import combinations

import numpy as np
from scipy import stats
from statsmodels.stats.multitest import multipletests

ALPHA = 0.05


def a12(x: Sequence[float] | np.ndarray, y: Sequence[float] | np.ndarray) -> float:
    """Vargha-Delaney A12: probability that a value of x beats one of y (ties count half)."""
    xa, ya = np.asarray(x, float)[:, None], np.asarray(y, float)[None, :]
    if xa.size == 0 or ya.size == 0:
        raise ValueError("A12 needs two non-empty samples")
    return float(((xa > ya).sum() + 0.5 * (xa == ya).sum()) / (xa.size * ya.size))


def a12_magnitude(a: float) -> str:
    """Vargha & Delaney's (2000) thresholds on |A12 - 0.5|."""
    d = abs(a - 0.5)
    return "negligible" if d < 0.06 else "small" if d < 0.14 else "medium" if d < 0.21 else "large"


def holm(pvalues: Sequence[float]) -> np.ndarray:
    """Holm-adjusted p-values (statsmodels)."""
    if len(pvalues) == 0:
        return np.array([])
    return np.asarray(multipletests(np.asarray(pvalues, float), alpha=ALPHA, method="holm")[1], dtype=float)


@dataclass(frozen=True)
class Summary:
    metric: str
    algorithm: str
    n: int
    median: float
    q1: float
    q3: float
    mean: float
    sd: float

    @property
    def iqr(self) -> float:
        return self.q3 - self.q1


@dataclass(frozen=True)
class Pairwise:
    metric: str
    a: str
    b: str
    n_a: int
    n_b: int
    u: float
    p: float
    p_holm: float
    a12: float

    @property
    def significant(self) -> bool:
        return bool(self.p_holm < ALPHA)


@dataclass(frozen=True)
class Fligner:
    metric: str
    algorithms: tuple[str, ...]
    statistic: float
    p: float


@dataclass
class Statistics:
    """All tables of one report; ``notes`` say which tests were skipped and why."""

    summaries: list[Summary]
    pairwise: list[Pairwise]
    fligner: list[Fligner]
    notes: list[str]


def summarise(metric: str, samples: Mapping[str, Sequence[float]]) -> list[Summary]:
    out = []
    for alg, vals in samples.items():
        v = np.asarray(vals, float)
        if v.size == 0:
            continue
        q1, med, q3 = np.percentile(v, [25, 50, 75])
        out.append(
            Summary(
                metric,
                alg,
                int(v.size),
                float(med),
                float(q1),
                float(q3),
                float(v.mean()),
                float(v.std(ddof=1)) if v.size > 1 else float("nan"),
            )
        )
    return out


def compare(
    metric: str, samples: Mapping[str, Sequence[float]], names: Mapping[str, str] | None = None
) -> tuple[list[Pairwise], Fligner | None, list[str]]:
    """Pairwise rank-sum tests (Holm) and Fligner-Killeen for one metric."""
    label = (names or {}).get
    notes: list[str] = []
    usable = {a: np.asarray(v, float) for a, v in samples.items() if len(v) >= 2}
    for a, v in samples.items():
        if len(v) < 2:
            notes.append(
                f"{metric}: {label(a) or a} has {len(v)} run(s); it needs at least 2 for the tests, "
                "so it is left out of them"
            )
    if len(usable) < 2:
        notes.append(f"{metric}: fewer than 2 algorithms with at least 2 runs; no tests between algorithms")
        return [], None, notes
    raw = []
    for a, b in combinations(usable, 2):
        x, y = usable[a], usable[b]
        res = stats.mannwhitneyu(x, y, alternative="two-sided")
        raw.append((a, b, x, y, float(res.statistic), float(res.pvalue)))
    adj = holm([r[5] for r in raw])
    pairs = [
        Pairwise(metric, a, b, len(x), len(y), u, p, float(ph), a12(x, y)) for (a, b, x, y, u, p), ph in zip(raw, adj)
    ]
    groups = list(usable.values())
    fl: Fligner | None = None
    if all(np.ptp(g) == 0 for g in groups):
        notes.append(f"{metric}: every algorithm's runs have identical values; Fligner-Killeen is undefined")
    else:
        with np.errstate(all="ignore"):
            res = stats.fligner(*groups)
        if np.isfinite(res.pvalue):
            fl = Fligner(metric, tuple(usable), float(res.statistic), float(res.pvalue))
        else:
            notes.append(f"{metric}: Fligner-Killeen is undefined for these samples")
    return pairs, fl, notes


def compute_statistics(
    final: Mapping[str, Mapping[str, Sequence[float]]], names: Mapping[str, str] | None = None
) -> Statistics:
    """``final[metric][algorithm]`` = final values of the runs -> every table."""
    result = Statistics([], [], [], [])
    for metric, samples in final.items():
        result.summaries += summarise(metric, samples)
        pairs, fl, notes = compare(metric, samples, names)
        result.pairwise += pairs
        if fl is not None:
            result.fligner.append(fl)
        result.notes += notes
    return result
