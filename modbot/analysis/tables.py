"""The report's tables as rows, written as CSV (full precision) and Markdown (rounded)."""

from __future__ import annotations

import csv
import html
import io
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path

from modbot.analysis.loading import RunData, display_name
from modbot.analysis.metrics import METRICS
from modbot.analysis.statistics import Statistics, a12_magnitude
from modbot.errors import ModbotError
from modbot.userfiles import write_output


@dataclass(frozen=True)
class Table:
    """Named table: header and rows of plain values."""

    name: str
    caption: str
    header: list[str]
    rows: list[list[object]]

    def write(self, out_dir: Path) -> list[Path]:
        """`name`.csv and `name`.md in `out_dir`, through modbot's one writer."""
        csv_path, md_path = out_dir / f"{self.name}.csv", out_dir / f"{self.name}.md"
        text = io.StringIO(newline="")
        w = csv.writer(text)
        w.writerow(self.header)
        w.writerows(self.rows)
        write_output(csv_path, text.getvalue(), "table", ModbotError, make_folder=True)
        write_output(md_path, self.markdown() + "\n", "table", ModbotError, make_folder=True)
        return [csv_path, md_path]

    def markdown(self) -> str:
        lines = ["| " + " | ".join(self.header) + " |", "|" + "---|" * len(self.header)]
        lines += ["| " + " | ".join(_fmt(v).replace("|", "\\|") for v in row) + " |" for row in self.rows]
        if not self.rows:
            lines.append("| " + " | ".join(["–"] * len(self.header)) + " |")
        return "\n".join(lines)

    def html(self) -> str:
        head = "".join(f"<th>{html.escape(h)}</th>" for h in self.header)
        body = (
            "".join("<tr>" + "".join(f"<td>{html.escape(_fmt(v))}</td>" for v in row) + "</tr>" for row in self.rows)
            or f'<tr><td colspan="{len(self.header)}">none</td></tr>'
        )
        return f"<table><thead><tr>{head}</tr></thead><tbody>{body}</tbody></table>"


def _fmt(v: object) -> str:
    if isinstance(v, float):
        if v != v:
            return "–"
        return f"{v:.3g}" if (abs(v) < 1e-3 and v != 0) else f"{v:.4g}"
    return str(v)


def runs_table(runs: Sequence[RunData], at: int | None = None) -> Table:
    """One row per run: its numbers, status, whether it has data at the compared count and, when
    some run rechecked its best, what its recheck ranks first."""
    rows: list[list[object]] = []
    rechecked = any(r.recheck is not None for r in runs)
    for r in runs:
        row: list[object] = [
            str(r.path),
            display_name(r.algorithm),
            r.seed,
            f"{r.evaluations_done} / {r.budget}",
            int(r.simulated.sum()),
            int(r.reused.sum()),
            r.last_gen + 1,
            r.status_text,
        ]
        if at is not None:
            row.append("yes" if r.gen_at(at) is not None else f"no data at {at} evaluations")
        if rechecked:
            row.append(_rechecked_best(r))
        rows.append(row)
    header = ["path", "algorithm", "seed", "evaluations (done / budget)", "simulated", "reused"]
    header += ["generations", "status"]
    if at is not None:
        header.append(f"data at {at} evaluations")
    caption = (
        "The runs this report was made from. Evaluations are simulations (a robust run simulates each "
        "robot once in each of its worlds); simulated and reused count children: simulated, or given "
        "the result of an identical robot already evaluated."
    )
    if rechecked:
        header.append("rechecked best (at the run's end)")
        caption += (
            " Rechecked best: the elite a run's recheck ranks first, its fitness in the recheck's unseen "
            "worlds and (in brackets) the search's; the recheck's simulations are not in the evaluations."
        )
    return Table("runs", caption, header, rows)


def _rechecked_best(r: RunData) -> str:
    """The recheck's first as `4,6 0.3839 m (search 0.3539) in 8 worlds`, or why there is none."""
    if r.recheck is None:
        return "-"
    best = r.recheck.best
    if best is None:
        return "no elite rechecked"
    got = "invalid" if best.rechecked is None else f"{best.rechecked:.4f} m"
    return f"{best.cell[0]},{best.cell[1]} {got} (search {best.fitness:.4f}) in {r.recheck.worlds} worlds"


def statistics_tables(st: Statistics, at: int, absent: Mapping[str, int] | None = None) -> list[Table]:
    """Summary, pairwise and Fligner-Killeen tables; ``absent[algorithm]`` = its runs with no
    data at ``at`` (an algorithm with none at all gets a row saying so, not a missing row)."""
    return [summary_table(st, at, absent or {}), pairwise_table(st, at), fligner_table(st, at)]


def summary_table(st: Statistics, at: int, absent: Mapping[str, int]) -> Table:
    """Per metric and algorithm: n, median, quartiles, IQR, mean, sd, and the runs without data."""
    label = dict(METRICS.items())
    rows: list[list[object]] = []
    for metric in METRICS:
        have = {s.algorithm for s in st.summaries if s.metric == metric}
        for s in st.summaries:
            if s.metric == metric:
                note = f"{absent[s.algorithm]} run(s): no data at {at} evaluations" if s.algorithm in absent else ""
                rows.append(
                    [label[metric], display_name(s.algorithm), s.n, s.median, s.q1, s.q3, s.iqr, s.mean, s.sd, note]
                )
        for alg, n in absent.items():
            if alg not in have:
                none = [float("nan")] * 6
                rows.append([label[metric], display_name(alg), 0, *none, f"{n} run(s): no data at {at} evaluations"])
    return Table(
        "stats_summary",
        f"Per-algorithm median and inter-quartile range at {at} evaluations.",
        ["metric", "algorithm", "n", "median", "Q1", "Q3", "IQR", "mean", "sd", "note"],
        rows,
    )


def pairwise_table(st: Statistics, at: int) -> Table:
    """Every pair of algorithms per metric: the Wilcoxon rank-sum test, Holm-corrected, and A12."""
    label = dict(METRICS.items())
    return Table(
        "stats_pairwise",
        f"Pairwise Wilcoxon rank-sum (two-sided Mann-Whitney U) at {at} evaluations, Holm-corrected "
        "per metric; A12 = P(A > B).",
        ["metric", "A", "B", "n A", "n B", "U", "p", "p (Holm)", "A12", "effect", "significant (0.05)"],
        [
            [
                label[p.metric],
                display_name(p.a),
                display_name(p.b),
                p.n_a,
                p.n_b,
                p.u,
                p.p,
                p.p_holm,
                p.a12,
                a12_magnitude(p.a12),
                "yes" if p.significant else "no",
            ]
            for p in st.pairwise
        ],
    )


def fligner_table(st: Statistics, at: int) -> Table:
    """Per metric: the Fligner-Killeen test of equal variances across the algorithms."""
    label = dict(METRICS.items())
    return Table(
        "stats_fligner",
        f"Fligner-Killeen test of equal variances across algorithms at {at} evaluations.",
        ["metric", "algorithms", "statistic", "p", "significant (0.05)"],
        [
            [
                label[f.metric],
                ", ".join(display_name(a) for a in f.algorithms),
                f.statistic,
                f.p,
                "yes" if f.p < 0.05 else "no",
            ]
            for f in st.fligner
        ],
    )
