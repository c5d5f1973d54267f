"""One call from a study to written designs: what ``smcvel-pin design`` runs.

:func:`run_design` prepares the study (its robot, reference and start pose, as its runs
use them), estimates the bounds once, designs the gains for every controller period,
checks the paper's hand gains against the same bounds and loop, and writes
``design.json`` and ``design_loop.png`` into the output folder. :func:`design_text` is the
terminal summary.
"""

from __future__ import annotations

import inspect
import math
from collections.abc import Iterable, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from .. import _validation as val
from ..control import PAPER_SLIDING_MODE_GAINS, PAPER_VELOCITY_GAINS
from ..exceptions import InvalidInputError, SmcvelError
from ..sim import SimulationSettings
from ..studies import StudySettings, load_study, prepare
from .assessment import Assessment, assess_gains
from .bounds import Tube, UncertaintyBounds, estimate_bounds
from .figures import save_loop_figure
from .files import save_design
from .gains import GainDesign, design_gains, design_options

#: Files :func:`run_design` writes.
DESIGN_FILE, FIGURE_FILE = "design.json", "design_loop.png"


@val.known_keywords
@dataclass(frozen=True)
class DesignRun:
    """What :func:`run_design` did.

    Attributes:
        study: the study that specified the set; bounds: its bounds.
        designs: one per controller period; paper: the paper's hand gains assessed at
            each period; files: what was written (name → path).
    """

    study: Any
    bounds: UncertaintyBounds
    designs: tuple[GainDesign, ...]
    paper: tuple[Assessment, ...]
    files: dict[str, str] = field(default_factory=dict)


@val.known_keywords
def run_design(
    study: Any,
    controller_periods: float | Sequence[float],
    *,
    out: str | Path | None = None,
    tube: Tube | None = None,
    plants: int = 48,
    seed: int = 0,
    figure: bool = True,
    **design: Any,
) -> DesignRun:
    """Bounds for the study's set, a design per period, files in ``out`` (None: none).

    ``design`` holds the keyword arguments of
    :func:`~smcvel_pin.design.design_gains` (margin, gain_margin, phase_margin, c,
    bandwidth, max_delta...).
    """
    s = load_study(study)
    periods = _periods(controller_periods, s.settings)
    val.check_keywords("run_design()", design, _DESIGN_OPTIONS)
    for T in periods:  # every option checked before the bounds are estimated
        design_options(T, **design)
    prepared = prepare(s, check=False)
    bounds = estimate_bounds(
        prepared.nominal,
        s,
        prepared.reference,
        q0=prepared.q0,
        duration=s.settings.duration,
        tube=tube,
        plants=plants,
        seed=seed,
    )
    designs = tuple(design_gains(bounds, T, s.motor, **design) for T in periods)
    req = designs[0].requirements
    paper = tuple(
        assess_gains(bounds, T, PAPER_VELOCITY_GAINS, PAPER_SLIDING_MODE_GAINS, req)
        for T in periods
    )
    files: dict[str, str] = {}
    if out is not None:
        folder = Path(out)
        files["design"] = str(save_design(designs, folder / DESIGN_FILE, study=s))
        if figure:
            files["figure"] = str(save_loop_figure(designs, folder / FIGURE_FILE))
    return DesignRun(s, bounds, designs, paper, files)


#: The keyword arguments of design_gains that run_design passes on.
_DESIGN_OPTIONS = tuple(
    name
    for name, p in inspect.signature(design_options).parameters.items()
    if p.kind is inspect.Parameter.KEYWORD_ONLY
)


def _periods(value: Any, settings: StudySettings) -> list[float]:
    """The controller periods [s], each a whole multiple of the study's step h."""
    many = list(value) if isinstance(value, Iterable) and not isinstance(value, str) else [value]
    if len(many) == 0:
        raise InvalidInputError("give at least one controller period")
    out = []
    for k, T in enumerate(many):
        name = "controller_period" if len(many) == 1 else f"controller_periods[{k}]"
        T = val.scalar(T, name, minimum=0.0, strict=True, unit="s")
        try:
            SimulationSettings(  # logged as a study logs: t = 0 and T only
                step=settings.step,
                duration=settings.duration,
                controller_period=T,
                log_rate=1.0 / settings.duration,
            )
        except SmcvelError as exc:
            if len(many) == 1:
                raise
            raise InvalidInputError(f"{name}: {exc}") from None
        out.append(T)
    return out


def _top(gain: Any) -> float:
    """A gain given for all joints, or the largest of the joints'."""
    return float(np.max(np.atleast_1d(np.asarray(gain, dtype=float))))


def _margins(a: Assessment) -> str:
    gm = (
        "inf"
        if math.isinf(a.gain_margin)
        else f"{a.gain_margin:.3g} ({20 * math.log10(a.gain_margin):.1f} dB)"
    )
    pm = "inf" if math.isinf(a.phase_margin) else f"{a.phase_margin:.3g} deg"
    state = "stable" if a.stable else f"UNSTABLE (growth {a.unstable_rate:.3g} 1/s)"
    return f"worst GM {gm}, PM {pm}, {state}"


@val.known_keywords
def design_text(run: DesignRun) -> str:
    """A few lines per design for the terminal."""
    b = run.bounds
    s = b.search
    lines = [
        f"bounds (eq. 33) over {b.plants} plants, {b.samples} samples "
        f"(+{b.held_back} held back, {100 * b.held_back_covered:.1f} % covered, worst "
        f"{b.held_back_worst_ratio:.3g} of the bound):",
        f"  alpha1 = {b.alpha1:.4g} rad/s^2, beta1 = {b.beta1:.4g} 1/s (LP {b.fit[1]:.4g}, "
        f"eq. 34 {b.beta1_derivative:.4g}), gamma1 = {b.gamma1:.3g} 1/s^2; sup|f| = {b.sup_f:.4g}",
        f"  worst-case search: {s.evaluations} evaluations, largest excess over the bound "
        f"{s.excess:.3g} rad/s^2 ({'alpha1 raised' if s.raised else 'no sample missed'})",
        f"  loop gain |lambda(M'^-1 kappa M^)| in [{b.loop_gain[0]:.3g}, {b.loop_gain[1]:.3g}], "
        f"L/R in [{1e3 * b.time_constant[0]:.3g}, {1e3 * b.time_constant[1]:.3g}] ms",
    ]
    for d, p in zip(run.designs, run.paper):
        g, c, a = d.velocity_gains, d.smc, d.assessment
        req = d.requirements
        eig = a.conditions.eigenvalues
        pd = "positive definite" if a.conditions.q_positive_definite else "NOT positive definite"
        lines += [
            f"Tc = {d.controller_period:g} s (required: GM >= {req.gain_margin:g}, "
            f"PM >= {req.phase_margin:g} deg, delay {req.delay}):",
            f"  gains: Kv = {_top(g.kv):g}, Ki = {_top(g.ki):g}, C = {_top(c.c):.4g}, "
            f"alpha = {_top(c.alpha):.4g}, beta = {_top(c.beta):.4g}, "
            f"gamma = {_top(c.gamma):.3g}, delta = {_top(c.delta):.4g} rad/s "
            f"({c.switching}, law {c.law})",
            f"  boundary-layer loop: stable for delta >= {d.delta_stable:.4g}; designed: "
            + _margins(a),
            f"  eq. 34: alpha > alpha1 {a.alpha_ok}, beta > beta1 {a.beta_ok}; eq. 52 with "
            f"p = {a.p:.4g}: Q eigenvalues {eig[0]:.4g}, {eig[1]:.4g} ({pd}); |s| held "
            f"within {a.layer_error_bound:.3g} rad/s (the switching term outweighs the bound)",
            "  paper's hand gains (delta = 0.001): " + _margins(p),
        ]
    if run.files:
        lines.append("wrote " + ", ".join(run.files.values()))
    return "\n".join(lines)


__all__ = ["DESIGN_FILE", "FIGURE_FILE", "DesignRun", "design_text", "run_design"]
