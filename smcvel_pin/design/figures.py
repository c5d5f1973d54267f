"""The figure of a design: Bode plots of the boundary-layer loop (python-control).

One panel pair (magnitude, phase) per design: the sampled loop L(z) inside the layer at
every extreme of the set with the designed δ, and, dashed, the paper's hand gains
(δ = 0.001) at the largest plant gain. Made as a ``matplotlib.figure.Figure`` without
pyplot; ``control.bode_plot`` draws into its axes.
"""

from __future__ import annotations

import math
import warnings
from collections.abc import Sequence
from pathlib import Path
from typing import Any

import control
import numpy as np
from matplotlib.figure import Figure

from .. import _validation as val
from .._io import atomic_open
from ..control import PAPER_SLIDING_MODE_GAINS, PAPER_VELOCITY_GAINS
from .gains import GainDesign
from .loop import LoopGains, loop_transfer


def _top(gain: Any) -> float:
    """A gain given for all joints, or the largest of the joints'."""
    return float(np.max(np.atleast_1d(np.asarray(gain, dtype=float))))


def _loop(design: GainDesign, lam: float, tau: float, paper: bool = False) -> control.StateSpace:
    b, T = design.bounds, design.controller_period
    if paper:
        g, s = PAPER_VELOCITY_GAINS, PAPER_SLIDING_MODE_GAINS
    else:
        g, s = design.velocity_gains, design.smc
    kv, ki, c = (_top(x) for x in (g.kv, g.ki, s.c))
    edge = (
        _top(s.alpha) + _top(s.beta) * b.tube.velocity_error + _top(s.gamma) * b.tube.position_error
    )
    delta = float(np.min(np.atleast_1d(s.delta)))
    gains = LoopGains.of(kv, ki, c, edge / delta, s.law)
    return loop_transfer(lam, tau, T, gains, design.requirements.delay)


@val.known_keywords
def loop_figure(designs: GainDesign | Sequence[GainDesign]) -> Figure:
    """Bode plots of the boundary-layer loop of each design (see the module docstring)."""
    items = [designs] if isinstance(designs, GainDesign) else list(designs)
    fig = Figure(figsize=(5.2 * len(items), 6.0))
    axes = fig.subplots(2, len(items), squeeze=False)
    for k, d in enumerate(items):
        T = d.controller_period
        omega = np.logspace(0.0, math.log10(math.pi / T) - 1e-3, 600)
        systems, labels = [], []
        for corner in d.assessment.corners:
            systems.append(_loop(d, corner.lam, corner.time_constant))
            labels.append(
                f"designed, |λ| = {corner.lam:.3g}, L/R = {1e3 * corner.time_constant:.3g} ms"
            )
        lam, tau = max((c.lam, c.time_constant) for c in d.assessment.corners)
        systems.append(_loop(d, lam, tau, paper=True))
        labels.append(f"paper's δ = 0.001, |λ| = {lam:.3g}")
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            cplt = control.bode_plot(systems, omega, ax=axes[:, k : k + 1], label=labels, title="")
        for row in range(2):  # the paper's loop, drawn last, dashed
            cplt.lines[row, 0][-1].set_linestyle("--")
        a = d.assessment
        axes[0, k].set_title(
            f"Tc = {T:g} s, δ = {_top(d.smc.delta):.3g} rad/s, C = {_top(d.smc.c):.3g} 1/s\n"
            f"worst GM = {a.gain_margin:.3g} ({20 * math.log10(a.gain_margin):.1f} dB), "
            f"PM = {a.phase_margin:.3g}°",
            fontsize=9,
        )
        axes[0, k].axhline(1.0, color="k", lw=0.6, ls=":")
        axes[1, k].axhline(-180.0, color="k", lw=0.6, ls=":")
        axes[0, k].legend(fontsize=7, loc="lower left")
    fig.suptitle("Boundary-layer loop L(z) (linearised, sampled at Tc)", fontsize=10)
    fig.tight_layout()
    return fig


@val.known_keywords
def save_loop_figure(designs: GainDesign | Sequence[GainDesign], path: str | Path) -> Path:
    """Write :func:`loop_figure` as PNG, atomically."""
    fig = loop_figure(designs)
    with atomic_open(path, "wb") as f:
        fig.savefig(f, format="png", dpi=110)
    return Path(path)


__all__ = ["loop_figure", "save_loop_figure"]
