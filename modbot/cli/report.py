"""`modbot report DIR [DIR ...] --out REPORT_DIR`: the paper's figures and statistics."""

from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path
from typing import Any

from modbot.cli.lines import warn


class _ReadingBar:
    """A progress bar over the stores being read, on a terminal only (logs stay clean)."""

    def __init__(self, enabled: bool) -> None:
        self.enabled = enabled
        self.bar: Any = None

    def __call__(self, done: int, total: int) -> None:
        if not self.enabled:
            return
        if self.bar is None:
            from tqdm import tqdm

            self.bar = tqdm(total=total, unit="run", desc="reading runs", file=sys.stderr, leave=False)
        self.bar.update(done - self.bar.n)
        if done == total:
            self.close()

    def close(self) -> None:
        if self.bar is not None:
            self.bar.close()
            self.bar = None


def _report(args: argparse.Namespace) -> int:
    from modbot.analysis.report import build_report  # matplotlib only when reporting

    t0 = time.perf_counter()
    bar = _ReadingBar(not args.quiet and sys.stderr.isatty())
    media = None
    if args.gifs:
        from modbot.viewing.report_media import best_elite_gifs

        media = best_elite_gifs
    try:
        rep = build_report(args.dirs, args.out, warn=warn, progress=bar, media=media)
    finally:
        bar.close()
    if not args.quiet:
        lost = sum(len(rs) for rs in rep.missing.values())
        no_data = f", {lost} with no data at {rep.at_evaluations} evaluations" if lost else ""
        print(
            f"report of {len(rep.runs)} runs ({len(rep.skipped)} skipped{no_data}) written to {rep.out_dir} "
            f"in {time.perf_counter() - t0:.1f} s: {rep.out_dir / 'report.html'}, {rep.out_dir / 'report.md'}"
        )
    return 0


def register(subparsers: argparse._SubParsersAction[argparse.ArgumentParser]) -> None:
    p = subparsers.add_parser(
        "report",
        help="figures and statistics across runs (md + self-contained html)",
        description="Collect every run.sqlite under the given run or experiment folders and write the "
        "paper's figures (PNG, SVG), statistics tables (CSV, Markdown) and a report page. "
        "Unreadable runs are skipped with a warning; run folders are only read.",
    )
    p.add_argument("dirs", nargs="+", metavar="DIR", type=Path, help="run folders or experiment folders")
    p.add_argument("--out", required=True, type=Path, metavar="REPORT_DIR", help="folder for the report (required)")
    p.add_argument(
        "--quiet",
        action="store_true",
        help="print nothing but warnings and errors (default: a summary line, and on a terminal a progress bar)",
    )
    p.add_argument(
        "--gifs",
        action=argparse.BooleanOptionalAction,
        default=True,
        help="a short GIF of the best elite of each algorithm on the page (rendered off-screen)",
    )
    p.set_defaults(func=_report)
