"""Curves of many runs on one evaluation axis, and their mean with a 95 % confidence interval.

Runs are compared by evaluations spent (robots simulated), not by generation, so runs with
other batch sizes or budgets line up. Each run is a step function: its value at evaluation
count e is the value of its last generation with cumulative evaluations <= e (what the run
had achieved after spending e evaluations); before its first generation it has no value.
The generation that crossed a run's budget counts at the budget (`RunData.evaluations`). An algorithm's
curve stops at the largest count all of its runs reached, so every point averages the same
runs. The confidence interval is t-based: mean +- t(0.975, n-1) * sd / sqrt(n).
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
from scipy import stats

from modbot.analysis.loading import RunData

#: Metrics drawn over time and tested at the end: attribute of RunData -> label.
METRICS = {"best_so_far": "Max fitness (m)", "qd_score": "QD-score", "coverage": "Coverage"}


def evaluation_grid(runs: Sequence[RunData], max_points: int = 400) -> np.ndarray:
    """Shared evaluation counts: every generation boundary when few, else an even grid."""
    counts = np.unique(np.concatenate([r.evaluations for r in runs]))
    if len(counts) <= max_points:
        return counts.astype(float)
    return np.unique(np.concatenate([np.linspace(counts[0], counts[-1], max_points), [min(r.axis_end for r in runs)]]))


def step_values(run: RunData, values: np.ndarray, grid: np.ndarray) -> np.ndarray:
    """``values`` (per generation) of a run at each grid count; nan outside its data."""
    idx = np.searchsorted(run.evaluations, grid, side="right") - 1
    out = np.where(idx >= 0, values[np.clip(idx, 0, None)], np.nan)
    out[grid > run.axis_end] = np.nan
    return out


@dataclass(frozen=True)
class Band:
    """Mean and t-based 95 % CI of a metric over runs, on an evaluation grid."""

    evaluations: np.ndarray
    mean: np.ndarray
    low: np.ndarray
    high: np.ndarray
    n: int


def mean_ci(samples: np.ndarray, confidence: float = 0.95) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Column-wise mean and t-interval of (runs x points); the interval is the mean when n < 2."""
    n = samples.shape[0]
    mean = samples.mean(axis=0)
    if n < 2:
        return mean, mean.copy(), mean.copy()
    half = stats.t.ppf(0.5 + confidence / 2, n - 1) * samples.std(axis=0, ddof=1) / np.sqrt(n)
    return mean, mean - half, mean + half


def band(runs: Sequence[RunData], metric: str, grid: np.ndarray) -> Band:
    """The algorithm's curve for ``metric`` where all of ``runs`` have a value."""
    end = min(r.axis_end for r in runs)
    start = max(r.evaluations[0] for r in runs)
    g = grid[(grid >= start) & (grid <= end)]
    samples = np.vstack([step_values(r, getattr(r, metric), g) for r in runs]).reshape(len(runs), -1)
    keep = ~np.isnan(samples).any(axis=0)  # best_so_far is nan until a first valid robot
    g, samples = g[keep], samples[:, keep]
    if not g.size:  # the runs share no evaluation count with data (e.g. one ended early)
        empty = np.zeros(0)
        return Band(g, empty, empty, empty, len(runs))
    mean, low, high = mean_ci(samples)
    # every metric is >= 0 (a distance, a sum of distances, a fraction of cells): the t-interval
    # of a few runs would reach below 0 (n = 2), a value no run can have
    return Band(g, mean, np.maximum(low, 0.0), high, len(runs))


def common_evaluations(runs: Sequence[RunData]) -> int:
    """The largest evaluation count every run reached: where "final" values are compared."""
    return int(min(r.axis_end for r in runs))


def value_at(run: RunData, metric: str, evaluations: float) -> float:
    """A run's metric after ``evaluations`` evaluations (its last generation within them)."""
    v = step_values(run, getattr(run, metric), np.array([float(evaluations)]))[0]
    return float(v)
