"""Line, distribution and module-count figures (matplotlib, Agg, PNG and SVG).

Algorithms are coloured with the Okabe-Ito palette (safe for the common colour-vision
deficiencies) and told apart by line style too; sequential data uses viridis/cividis.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from pathlib import Path

import matplotlib
import matplotlib.ticker

matplotlib.use("Agg")
import matplotlib.pyplot as plt
import numpy as np
from matplotlib.colors import Colormap, Normalize
from matplotlib.figure import Figure

from modbot.analysis.loading import RunData, display_name
from modbot.analysis.metrics import Band
from modbot.errors import ModbotError
from modbot.userfiles import output_file

OKABE_ITO = ["#E69F00", "#56B4E9", "#009E73", "#0072B2", "#D55E00", "#CC79A7", "#F0E442", "#000000"]
LINESTYLES = ["-", "--", "-.", ":"]
FIXED = {"ea": 0, "nsga2": 1, "map-elites": 2}

plt.rcParams.update(
    {
        "font.size": 10,
        "axes.grid": True,
        "grid.alpha": 0.3,
        "svg.hashsalt": "modbot",
        "savefig.dpi": 150,
        "axes.spines.top": False,
        "axes.spines.right": False,
    }
)


def style(algorithm: str, index: int) -> tuple[str, str]:
    """(colour, line style) of an algorithm; EA/NSGA-II/MAP-Elites always keep theirs."""
    k = FIXED.get(algorithm, 3 + index)
    return OKABE_ITO[k % len(OKABE_ITO)], LINESTYLES[k % len(LINESTYLES)]


def save(fig: Figure, out_dir: Path, name: str) -> list[Path]:
    """Write ``name``.png and ``name``.svg (reproducible: no timestamps; through modbot's one
    writer) and close the figure."""
    paths = [out_dir / f"{name}.png", out_dir / f"{name}.svg"]
    try:
        for path, fmt, metadata in ((paths[0], "png", {"Software": None}), (paths[1], "svg", {"Date": None})):
            with output_file(path, "figure", ModbotError, make_folder=True) as tmp:
                fig.savefig(tmp, format=fmt, metadata=metadata)
    finally:
        plt.close(fig)
    return paths


def band_figure(bands: Mapping[str, Band], ylabel: str, title: str, percent: bool = False) -> Figure:
    """Mean over runs with a shaded t-based 95 % CI, one line per algorithm."""
    fig, ax = plt.subplots(figsize=(7, 4.2), constrained_layout=True)
    scale = 100.0 if percent else 1.0
    for i, (alg, b) in enumerate(bands.items()):
        colour, ls = style(alg, i)
        ax.plot(
            b.evaluations,
            b.mean * scale,
            color=colour,
            linestyle=ls,
            linewidth=1.8,
            label=f"{display_name(alg)} (n = {b.n})",
            drawstyle="steps-post",
        )
        if b.n >= 2:
            ax.fill_between(
                b.evaluations, b.low * scale, b.high * scale, color=colour, alpha=0.25, linewidth=0, step="post"
            )
    ax.set_xlabel("Evaluations")
    ax.set_ylabel(ylabel + (" (%)" if percent else ""))
    ax.set_title(title)
    ax.ticklabel_format(axis="x", style="sci", scilimits=(-3, 4))
    ax.legend(frameon=False, loc="best")
    return fig


def distribution_figure(
    finals: Mapping[str, Sequence[float]], ylabel: str, title: str, seeds: Mapping[str, Sequence[int]]
) -> Figure:
    """Box plot per algorithm with every run drawn as a point (deterministic jitter)."""
    fig, ax = plt.subplots(figsize=(4.2, 4.2), constrained_layout=True)
    algs = list(finals)
    data = [np.asarray(finals[a], float) for a in algs]
    ax.boxplot(
        data, positions=range(len(algs)), widths=0.5, showfliers=False, medianprops={"color": "black", "linewidth": 1.5}
    )
    for i, (alg, d) in enumerate(zip(algs, data)):
        colour, _ = style(alg, i)
        jitter = np.random.default_rng(i).uniform(-0.15, 0.15, d.size)
        ax.scatter(i + jitter, d, s=18, color=colour, edgecolor="black", linewidth=0.4, zorder=3)
    ax.set_xticks(
        range(len(algs)),
        [f"{display_name(a)}\n" + (f"(n = {len(finals[a])})" if len(finals[a]) else "(no data)") for a in algs],
    )
    ax.set_ylabel(ylabel)
    ax.set_title(title)
    return fig


def stacked_image(frac: np.ndarray, cmap: Colormap, norm: Normalize, height: int = 400) -> np.ndarray:
    """Stacked normalised bars as one RGBA raster (bins x values -> height x bins x 4).

    Pixel row y of bar b shows the module count whose stacked interval of ``frac[b]``
    contains y; drawing thousands of bar patches instead is ~100x slower and no sharper.
    """
    ys = (np.arange(height) + 0.5) / height
    cum = np.cumsum(frac, axis=1)
    idx = np.stack([np.searchsorted(c, ys, side="right") for c in cum], axis=1)  # height x bins
    img = cmap(norm(np.clip(idx, 0, frac.shape[1] - 1)))
    img[:, frac.sum(axis=1) == 0] = (1.0, 1.0, 1.0, 1.0)
    return np.asarray(img)


def module_histograms(runs: Mapping[str, Sequence[RunData]], kinds: Sequence[str], n_bins: int = 50) -> Figure:
    """The paper's Fig. 6: per algorithm and module kind, stacked vertical histograms over time.

    Each bar pools the population snapshots of all runs of the algorithm whose generation
    ends within that interval of evaluations, and is normalised to sum to one; colour is
    the module count. ``kinds`` picks from "total" (m + j), "m" (non-movable), "j" (joints).
    """
    labels = {"total": "Total modules (m + j)", "m": "Non-movable modules (m)", "j": "Joint modules (j)"}
    algs = list(runs)
    width, height = 4.6 * len(kinds) + 1.6, 2.6 * len(algs) + 0.9
    fig, axes = plt.subplots(len(algs), len(kinds), figsize=(width, height), squeeze=False, sharey="col")
    right = 1 - 1.3 / width
    fig.subplots_adjust(
        left=1.0 / width, right=right, bottom=0.55 / height, top=1 - 0.35 / height, hspace=0.35, wspace=0.15
    )
    max_modules = max(r.max_modules for rs in runs.values() for r in rs)
    cmap = plt.get_cmap("viridis")
    norm = matplotlib.colors.Normalize(0, max_modules)
    for a, alg in enumerate(algs):
        rs = runs[alg]
        end = max(r.axis_end for r in rs)
        edges = np.linspace(0, end, min(n_bins, max(len(r.gens) for r in rs)) + 1)
        for k, kind in enumerate(kinds):
            hist = np.zeros((len(edges) - 1, max_modules + 1))
            for r in rs:
                p = r.population
                if not len(p):
                    continue
                evals = r.evaluations[np.searchsorted(r.gens, p[:, 0])]
                b = np.clip(np.searchsorted(edges, evals, side="left") - 1, 0, len(edges) - 2)
                value = {"total": p[:, 1] + p[:, 2], "m": p[:, 1], "j": p[:, 2]}[kind]
                np.add.at(hist, (b, np.clip(value, 0, max_modules)), p[:, 3])
            totals = hist.sum(axis=1, keepdims=True)
            frac = np.divide(hist, totals, out=np.zeros_like(hist), where=totals > 0)
            ax = axes[a, k]
            ax.imshow(
                stacked_image(frac, cmap, norm),
                origin="lower",
                aspect="auto",
                interpolation="nearest",
                extent=(0, end, 0, 1),
            )
            ax.set_xlim(0, end)
            ax.set_ylim(0, 1)
            ax.grid(False)
            ax.ticklabel_format(axis="x", style="sci", scilimits=(-3, 4))
            if a == 0:
                ax.set_title(labels[kind], fontsize=10)
            if a == len(algs) - 1:
                ax.set_xlabel("Evaluations")
            if k == 0:
                ax.set_ylabel(f"{display_name(alg)}\nfraction of population")
    sm = matplotlib.cm.ScalarMappable(norm=norm, cmap=cmap)
    cax = fig.add_axes((right + 0.2 / width, 0.55 / height, 0.15 / width, 1 - 0.9 / height))
    bar = fig.colorbar(sm, cax=cax, ticks=matplotlib.ticker.MaxNLocator(integer=True))  # counts: no 2.5
    bar.set_label("Number of modules")
    return fig
