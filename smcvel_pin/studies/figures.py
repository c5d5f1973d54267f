"""Figures of a study (matplotlib ``Figure`` objects, no pyplot: no backend is chosen).

- :func:`ecdf_figure`: the empirical CDF of L2_T (eq. 58) per controller; diverged runs
  count as infinitely bad (the curve stays below 1 by the fraction diverged);
- :func:`heatmap_figure`: a value over two grid axes, one annotated cell per grid point
  (the median over the random draws and any other axis), with diverged cells marked.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence

import numpy as np
from matplotlib.colors import LogNorm, Normalize
from matplotlib.figure import Figure

COLORS = {"id": "tab:red", "smc": "tab:blue"}
#: The colours of the other controllers, in order: tab10 without id's and smc's.
OTHER_COLORS = (
    "tab:green",
    "tab:orange",
    "tab:purple",
    "tab:brown",
    "tab:pink",
    "tab:gray",
    "tab:olive",
    "tab:cyan",
    "black",
)


def colors(labels: Sequence[str]) -> dict[str, str]:
    """A distinct colour per controller (id red and smc blue, as in the paper's figures)."""
    others = iter(OTHER_COLORS * (1 + len(labels) // len(OTHER_COLORS)))
    return {lbl: COLORS[lbl] if lbl in COLORS else next(others) for lbl in labels}


def ecdf_figure(
    samples: Mapping[str, np.ndarray], diverged: Mapping[str, int], title: str
) -> Figure:
    """ECDF of L2_T per controller: ``samples[label]`` the L2_T [rad/s] of finished runs,
    ``diverged[label]`` how many runs diverged."""
    fig = Figure(figsize=(7, 4.2))
    ax = fig.subplots()
    color = colors(list(samples))
    for label, x in samples.items():
        x = np.sort(np.asarray(x, dtype=float))
        total = len(x) + diverged.get(label, 0)
        if total == 0 or not len(x):
            continue
        y = np.arange(1, len(x) + 1) / total
        frac = diverged.get(label, 0) / total
        name = f"{label} (n = {total}" + (f", {100 * frac:.1f} % diverged)" if frac else ")")
        ax.step(np.r_[x[0], x], np.r_[0.0, y], where="post", label=name, color=color[label])
    ax.set_xscale("log")
    ax.set_xlabel("L2_T [rad/s] (eq. 58)")
    ax.set_ylabel("fraction of runs")
    ax.set_ylim(0, 1.02)
    ax.grid(alpha=0.3, which="both")
    ax.legend(loc="lower right", fontsize=8)
    ax.set_title(title)
    fig.tight_layout()
    return fig


def heatmap_figure(
    values: np.ndarray,
    x: Sequence[float],
    y: Sequence[float],
    *,
    xlabel: str,
    ylabel: str,
    title: str,
    ratio: bool = False,
    failed: np.ndarray | None = None,
    unit: str = "",
) -> Figure:
    """A heatmap of ``values[i, j]`` at (x[j], y[i]); ``ratio`` centres a diverging map
    at 1 (red where the ratio is below 1); ``failed`` marks cells where a run diverged."""
    v = np.asarray(values, dtype=float)
    fig = Figure(figsize=(1.15 * len(x) + 2.6, 0.8 * len(y) + 1.9))
    ax = fig.subplots()
    finite = v[np.isfinite(v) & (v > 0)]
    shown = np.log10(np.where(v > 0, v, np.nan))
    if ratio:  # symmetric in log10 about 1: blue where the compensation helps, red where not
        m = max(float(np.max(np.abs(np.log10(finite)))) if finite.size else 0.0, 0.05)
        norm: Normalize = Normalize(-m, m)
        image = ax.imshow(shown, origin="lower", cmap="RdBu", norm=norm, aspect="auto")
        fig.colorbar(image, ax=ax).set_label("log10 of the ratio (0: equal)")
        level = np.abs(norm(shown) - 0.5) * 2  # 0 at the centre, 1 at the ends
    else:
        lo, hi = (float(finite.min()), float(finite.max())) if finite.size else (1.0, 10.0)
        norm = LogNorm(vmin=lo, vmax=hi if hi > lo else lo * 1.01)
        image = ax.imshow(
            np.where(v > 0, v, np.nan), origin="lower", cmap="viridis", norm=norm, aspect="auto"
        )
        fig.colorbar(image, ax=ax).set_label(unit)
        level = 1.0 - np.asarray(norm(np.where(v > 0, v, np.nan)))  # dark cells: light text
    for i in range(v.shape[0]):
        for j in range(v.shape[1]):
            bad = failed is not None and bool(failed[i, j])
            text = "div" if bad and not np.isfinite(v[i, j]) else f"{v[i, j]:.3g}"
            if bad and np.isfinite(v[i, j]):
                text += "*"
            dark = bool(np.isfinite(level[i, j]) and level[i, j] > 0.6)
            ax.text(j, i, text, ha="center", va="center", fontsize=8, color="w" if dark else "k")
    ax.set_xticks(range(len(x)), [f"{t:g}" for t in x])
    ax.set_yticks(range(len(y)), [f"{t:g}" for t in y])
    ax.set_xlabel(xlabel)
    ax.set_ylabel(ylabel)
    ax.set_title(title, fontsize=10)
    fig.tight_layout()
    return fig


__all__ = ["ecdf_figure", "heatmap_figure"]
