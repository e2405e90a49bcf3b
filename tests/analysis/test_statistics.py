"""Statistics against hand-computed values and scipy's own results."""

from __future__ import annotations

import numpy as np
import pytest
from scipy import stats

from modbot.analysis.statistics import a12, compare, compute_statistics, holm, summarise


def test_holm_matches_hand_computation() -> None:
    # sorted: 0.005*4 = 0.02, 0.01*3 = 0.03, 0.03*2 = 0.06, 0.04*1 = 0.04 -> max-so-far 0.06
    assert holm([0.01, 0.04, 0.03, 0.005]) == pytest.approx([0.03, 0.06, 0.06, 0.02])
    assert holm([0.5, 0.9]) == pytest.approx([1.0, 1.0])  # 0.5*2 = 1; 0.9*1 kept monotone at 1


def test_a12_hand_example_and_relation_to_u() -> None:
    # 3 beats 1, 2 and ties 3 (2.5); 4 and 5 beat all three -> 8.5 / 9
    assert a12([3, 4, 5], [1, 2, 3]) == pytest.approx(8.5 / 9)
    assert a12([1, 2, 3], [3, 4, 5]) == pytest.approx(0.5 / 9)
    assert a12([1, 1], [1, 1]) == 0.5
    x, y = [0.3, 1.2, 2.2, 0.9, 1.1], [0.1, 0.2, 1.0, 0.4]
    u = stats.mannwhitneyu(x, y, alternative="two-sided").statistic
    assert a12(x, y) == pytest.approx(u / (len(x) * len(y)))


SAMPLES = {
    "ea": [5.1, 4.8, 6.0, 5.5, 5.2, 4.9],
    "nsga2": [3.9, 4.1, 4.4, 3.7, 4.0, 4.6],
    "map-elites": [5.0, 5.05, 4.95, 5.1, 5.02, 4.98],
}


def test_pairwise_and_fligner_are_scipys_with_holm() -> None:
    pairs, fl, notes = compare("best_so_far", SAMPLES)
    assert notes == [] and len(pairs) == 3
    raw = [stats.mannwhitneyu(SAMPLES[p.a], SAMPLES[p.b], alternative="two-sided") for p in pairs]
    assert [(p.a, p.b) for p in pairs] == [("ea", "nsga2"), ("ea", "map-elites"), ("nsga2", "map-elites")]
    for p, r in zip(pairs, raw):
        assert p.u == pytest.approx(r.statistic) and p.p == pytest.approx(r.pvalue)
    assert [p.p_holm for p in pairs] == pytest.approx(holm([r.pvalue for r in raw]))
    assert pairs[0].a12 == 1.0 and pairs[0].significant  # every EA run beats every NSGA-II run
    ref = stats.fligner(*SAMPLES.values())
    assert fl is not None and fl.statistic == pytest.approx(ref.statistic) and fl.p == pytest.approx(ref.pvalue)


def test_summary_median_and_iqr() -> None:
    (s,) = summarise("qd_score", {"ea": [1.0, 2.0, 3.0, 4.0]})
    assert (s.n, s.median, s.q1, s.q3, s.iqr) == (4, 2.5, 1.75, 3.25, 1.5)


def test_too_few_runs_or_algorithms_are_notes_not_crashes() -> None:
    pairs, fl, notes = compare("coverage", {"ea": [0.1, 0.2], "nsga2": [0.3]})
    assert pairs == [] and fl is None
    assert any("NSGA" in n or "nsga2" in n for n in notes) and any("fewer than 2 algorithms" in n for n in notes)
    st = compute_statistics({"coverage": {"ea": [0.1, 0.2, 0.3]}})
    assert st.pairwise == [] and st.fligner == [] and len(st.summaries) == 1 and st.notes
    pairs, fl, notes = compare("coverage", {"ea": [1.0, 1.0], "nsga2": [1.0, 1.0]})
    assert fl is None and any("identical" in n for n in notes)
    assert all(np.isfinite(p.p) for p in pairs)
