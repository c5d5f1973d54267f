"""Verification of designs by robustness studies: designed gains against the paper's.

For each design (one per controller period Tc) two studies are run with
:func:`~smcvel_pin.studies.run_study`, each with three controllers on the same plants:
inverse dynamics alone (``id``, Kv = 60, Ki = 900), the paper's hand gains (``paper``:
C = 60, α = 750, β = 1650, γ = 7.5, δ = 0.001, eq. 46 as printed) and the design
(``designed``):

- over the design's uncertainty set: ``plants`` random plants of the study that specified
  it (its distributions; grid axes kept), at the design's Tc, integration step
  min(h, Tc) with the study's h;
- at the paper's own plant (links ×1.5, 3 kg payload).

Every trip starts held: the motors carry the currents that hold the true arm still at
its start pose (``initial_current="holding"``). Released with zero current at t = 0 (the
paper's experiment as reproduced), the arm sags under gravity until the current builds
up, for L/R plus a controller period, whatever the controller: at Tc = 1e-3 s that sag
alone, on the nominal plant with no uncertainty at all, gives the designed gains an L2_T
of 0.0038 rad/s, the floor of their error over most of the set; it measures the start,
not the compensation of the uncertainty. ``initial_current="zero"`` verifies that start.

Reported per controller: the distribution of L2_T (eq. 58; median, 90th percentile, worst),
of the chattering (total variation of the command per second) and of the peak voltage, and
the divergences; per plant, the ratios that the goals are about:

- at Tc = 1e-5 s (the paper's settings): L2_T(designed) ≤ L2_T(paper) and
  chattering(paper) / chattering(designed) ≥ 100;
- at the slower periods: no divergence of the design, and L2_T(id) / L2_T(designed) ≥ 30.
"""

from __future__ import annotations

import dataclasses
import hashlib
import json
import math
from collections.abc import Sequence
from pathlib import Path
from typing import Any, NamedTuple

import numpy as np

from .. import _validation as val
from .._io import write_json
from ..exceptions import InvalidInputError
from ..studies import Study, StudySettings, load_study, read_rows, run_study
from .files import DesignedGains
from .gains import GainDesign

#: The controllers of a verification study, in order.
LABELS = ("id", "paper", "designed")
#: The paper's own true plant (Sec. VIII-A).
PAPER_PLANT = {"inertia_scale": 1.5, "payload": 3.0}


class Stats(NamedTuple):
    """One controller's figures over a study's plants (finished runs; NaN when none).

    Attributes:
        runs, diverged: runs, and runs that diverged.
        l2_median, l2_p90, l2_max: L2_T [rad/s] (a diverged run counts as inf).
        chattering_median, chattering_max: [N·m/s].
        peak_voltage_median, peak_voltage_max: [V].
    """

    runs: int
    diverged: int
    l2_median: float
    l2_p90: float
    l2_max: float
    chattering_median: float
    chattering_max: float
    peak_voltage_median: float
    peak_voltage_max: float


class PeriodResult(NamedTuple):
    """The verification at one controller period.

    Attributes:
        controller_period: Tc [s]; delta: the designed δ [rad/s].
        set_stats, paper_stats: controller label → :class:`Stats`, over the set and at the
            paper's plant.
        ratios: per-plant ratios over the set (worst and median):
            ``l2_id_over_designed``, ``l2_designed_over_paper``,
            ``chattering_paper_over_designed``, ``chattering_designed_over_id``.
        paper_ratios: the same at the paper's plant.
        out: the two studies' folders.
    """

    controller_period: float
    delta: float
    set_stats: dict[str, Stats]
    paper_stats: dict[str, Stats]
    ratios: dict[str, tuple[float, float]]
    paper_ratios: dict[str, float]
    out: tuple[str, str]


class Goal(NamedTuple):
    """One goal of the verification: what, where, the measured value, and whether met."""

    text: str
    measured: float
    met: bool


@val.known_keywords
class Verification(NamedTuple):
    """Every period's results and the goals."""

    periods: tuple[PeriodResult, ...]
    goals: tuple[Goal, ...]
    plants: int

    def as_dict(self) -> dict[str, Any]:
        return {
            "plants": self.plants,
            "periods": [
                {
                    **p._asdict(),
                    "set_stats": {k: s._asdict() for k, s in p.set_stats.items()},
                    "paper_stats": {k: s._asdict() for k, s in p.paper_stats.items()},
                }
                for p in self.periods
            ],
            "goals": [g._asdict() for g in self.goals],
        }


def _stats(rows: Any) -> Stats:
    diverged = rows["status"] != "ok"
    l2 = np.where(diverged, np.inf, rows["L2"].to_numpy(dtype=float))

    def q(x: np.ndarray, p: float) -> float:
        return float(np.quantile(x, p, method="inverted_cdf")) if len(x) else math.nan

    chat = rows["chattering"].to_numpy(dtype=float)
    volt = rows["peak_voltage"].to_numpy(dtype=float)
    return Stats(
        len(rows),
        int(diverged.sum()),
        q(l2, 0.5),
        q(l2, 0.9),
        q(l2, 1.0),
        q(chat, 0.5),
        q(chat, 1.0),
        q(volt, 0.5),
        q(volt, 1.0),
    )


def _paired(df: Any, label: str) -> tuple[np.ndarray, np.ndarray]:
    sub = df[df["controller"] == label].sort_values("plant")
    bad = (sub["status"] != "ok").to_numpy()
    return np.where(bad, np.inf, sub["L2"].to_numpy(dtype=float)), sub["chattering"].to_numpy(
        dtype=float
    )


def _ratios(df: Any) -> dict[str, np.ndarray]:
    (l2_id, ch_id), (l2_pa, ch_pa), (l2_de, ch_de) = (_paired(df, k) for k in LABELS)
    with np.errstate(divide="ignore", invalid="ignore"):
        return {
            "l2_id_over_designed": l2_id / l2_de,
            "l2_designed_over_paper": l2_de / l2_pa,
            "chattering_paper_over_designed": ch_pa / ch_de,
            "chattering_designed_over_id": ch_de / ch_id,
        }


#: Which end of a ratio is the worst (the goals' direction).
_WORST = {
    "l2_id_over_designed": np.min,
    "l2_designed_over_paper": np.max,
    "chattering_paper_over_designed": np.min,
    "chattering_designed_over_id": np.max,
}


def _study(
    base: Study,
    gains: DesignedGains,
    period: float,
    plants: int,
    duration: float | None,
    plant: dict[str, Any] | None,
    initial_current: str | None,
) -> Study:
    st = base.settings
    settings = StudySettings(
        step=min(st.step, period),
        duration=st.duration if duration is None else duration,
        controller_period=period,
        integrator=st.integrator,
        max_speed=st.max_speed,
        initial_current=st.initial_current if initial_current is None else initial_current,
    )
    controllers = {
        "id": {"type": "id"},
        "paper": {"type": "smc"},
        "designed": {"type": "smc", **gains.options()},
    }
    if plant is None:
        return dataclasses.replace(
            base,
            controllers=controllers,
            settings=settings,
            samples=plants,
            name=f"{base.name}-verify",
        )
    return dataclasses.replace(
        base,
        controllers=controllers,
        settings=settings,
        samples=1,
        grid={},
        random={},
        plant={**plant, "joint_friction": base.plant["joint_friction"]},
        name=f"{base.name}-paper-plant",
    )


@val.known_keywords
def verify_designs(
    designs: Sequence[GainDesign] | GainDesign,
    study: Any,
    out: str | Path,
    *,
    plants: int = 20,
    duration: float | None = None,
    executor: str = "processes",
    workers: int | None = None,
    progress: bool = False,
    initial_current: str | None = "holding",
) -> Verification:
    """Run the verification studies (module docstring) into ``out``/``Tc-<period>-<gains>``/
    (``set``/ and ``paper-plant``/; running again with the same gains resumes) and write
    ``out``/``verification.json``.

    Args:
        designs: one design per controller period.
        study: the study that specified the uncertainty (its robot, reference, motor, drive,
            plant and sensing are kept; controllers, samples and settings are replaced).
        out: the output folder.
        plants: random plants of the set per period (>= 1).
        duration: trip time T [s] (default: the study's).
        executor, workers, progress: as in :func:`~smcvel_pin.studies.run_study`.
        initial_current: the motors' currents at t = 0: "holding" (the default, module
            docstring), "zero", or None for the study's (see
            :class:`~smcvel_pin.sim.SimulationSettings`).
    """
    items = [designs] if isinstance(designs, GainDesign) else list(designs)
    if not items:
        raise InvalidInputError("verify_designs needs at least one design")
    if isinstance(plants, bool) or not isinstance(plants, int) or plants < 1:
        raise InvalidInputError(f"plants = {plants!r} is not allowed: it must be an integer >= 1")
    base = load_study(study)
    out = Path(out)
    periods = []
    for d in items:
        T = d.controller_period
        gains = DesignedGains(d.velocity_gains, d.smc, T)
        folders, frames = [], []
        for plant in (None, PAPER_PLANT):
            s = _study(base, gains, T, plants, duration, plant, initial_current)
            key: dict[str, Any] = dict(gains.options())
            if s.settings.initial_current not in (None, "zero"):  # zero: the folders as before
                key["initial_current"] = s.settings.initial_current
            tag = hashlib.sha256(json.dumps(key, sort_keys=True).encode()).hexdigest()
            folder = out / f"Tc-{T:g}-{tag[:8]}" / ("set" if plant is None else "paper-plant")
            run_study(s, folder, executor=executor, workers=workers, progress=progress, csv=False)
            folders.append(str(folder))
            frames.append(read_rows(folder))
        df_set, df_paper = frames
        ratios = _ratios(df_set)
        paper = _ratios(df_paper)
        periods.append(
            PeriodResult(
                controller_period=T,
                delta=float(np.min(np.atleast_1d(d.smc.delta))),
                set_stats={k: _stats(df_set[df_set["controller"] == k]) for k in LABELS},
                paper_stats={k: _stats(df_paper[df_paper["controller"] == k]) for k in LABELS},
                ratios={k: (float(_WORST[k](v)), _median(v)) for k, v in ratios.items()},
                paper_ratios={k: float(v[0]) for k, v in paper.items()},
                out=(folders[0], folders[1]),
            )
        )
    result = Verification(tuple(periods), _goals(periods), plants)
    write_json(out / "verification.json", _plain(result.as_dict()))
    return result


val.renamed_keyword(
    "verify_designs()",
    "backend",
    "executor= now (where the runs run: serial, processes or dask)",
)


def _median(x: np.ndarray) -> float:
    return float(np.quantile(x, 0.5, method="inverted_cdf")) if len(x) else math.nan


def _plain(value: Any) -> Any:
    if isinstance(value, float) and not math.isfinite(value):
        return "inf" if value > 0 else ("-inf" if value < 0 else "nan")
    if isinstance(value, dict):
        return {k: _plain(v) for k, v in value.items()}
    if isinstance(value, list | tuple):
        return [_plain(v) for v in value]
    return value


def _goals(periods: Sequence[PeriodResult]) -> tuple[Goal, ...]:
    goals = []
    for p in periods:
        T = p.controller_period
        r, q = p.ratios, p.paper_ratios
        if math.isclose(T, 1e-5, rel_tol=1e-6):
            key = "l2_designed_over_paper"
            goals += [
                Goal(
                    "Tc = 1e-05 s, paper's plant: L2_T(designed) / L2_T(paper) <= 1",
                    q[key],
                    q[key] <= 1.0,
                ),
                Goal(
                    "Tc = 1e-05 s, every plant of the set: worst L2_T(designed) / L2_T(paper) <= 1",
                    r[key][0],
                    r[key][0] <= 1.0,
                ),
            ]
            key = "chattering_paper_over_designed"
            goals += [
                Goal(
                    "Tc = 1e-05 s, paper's plant: chattering(paper) / chattering(designed) >= 100",
                    q[key],
                    q[key] >= 100.0,
                ),
                Goal(
                    "Tc = 1e-05 s, every plant of the set: worst chattering(paper) / "
                    "chattering(designed) >= 100",
                    r[key][0],
                    r[key][0] >= 100.0,
                ),
            ]
        else:
            div = p.set_stats["designed"].diverged + p.paper_stats["designed"].diverged
            key = "l2_id_over_designed"
            goals += [
                Goal(
                    f"Tc = {T:g} s: divergences of the design (set and paper's plant)",
                    float(div),
                    div == 0,
                ),
                Goal(
                    f"Tc = {T:g} s, paper's plant: L2_T(id) / L2_T(designed) >= 30",
                    q[key],
                    q[key] >= 30.0,
                ),
                Goal(
                    f"Tc = {T:g} s, median over the set: L2_T(id) / L2_T(designed) >= 30",
                    r[key][1],
                    r[key][1] >= 30.0,
                ),
                Goal(
                    f"Tc = {T:g} s, every plant of the set: worst L2_T(id) / L2_T(designed) >= 30",
                    r[key][0],
                    r[key][0] >= 30.0,
                ),
            ]
    return tuple(goals)


@val.known_keywords
def verification_table(v: Verification) -> str:
    """The verification as text: one block per period, then the goals."""
    lines = []
    head = (
        f"{'controller':<10} {'L2_T median':>11} {'p90':>9} {'worst':>9} "
        f"{'chattering med':>14} {'peak V med':>10} {'diverged':>8} | "
        f"{'paper plant L2_T':>16} {'chattering':>10}"
    )
    for p in v.periods:
        lines.append(
            f"Tc = {p.controller_period:g} s (designed delta = {p.delta:.3g} rad/s), "
            f"{v.plants} plants of the set + the paper's plant"
        )
        lines.append(head)
        lines.append("-" * len(head))
        for k in LABELS:
            s, q = p.set_stats[k], p.paper_stats[k]
            lines.append(
                f"{k:<10} {s.l2_median:>11.4g} {s.l2_p90:>9.4g} {s.l2_max:>9.4g} "
                f"{s.chattering_median:>14.3g} {s.peak_voltage_median:>10.3g} "
                f"{s.diverged:>4d}/{s.runs:<3d} | {q.l2_median:>16.4g} {q.chattering_median:>10.3g}"
            )
        r = p.ratios
        lines.append(
            "per plant (worst, median): L2 id/designed "
            f"{r['l2_id_over_designed'][0]:.3g}, {r['l2_id_over_designed'][1]:.3g}; "
            f"L2 designed/paper {r['l2_designed_over_paper'][0]:.3g}, "
            f"{r['l2_designed_over_paper'][1]:.3g}; chattering paper/designed "
            f"{r['chattering_paper_over_designed'][0]:.3g}, "
            f"{r['chattering_paper_over_designed'][1]:.3g}"
        )
        lines.append("")
    lines.append("goals:")
    lines += [f"  [{'met' if g.met else 'NOT met'}] {g.text}: {g.measured:.4g}" for g in v.goals]
    return "\n".join(lines)


__all__ = [
    "LABELS",
    "PAPER_PLANT",
    "Goal",
    "PeriodResult",
    "Stats",
    "Verification",
    "verification_table",
    "verify_designs",
]
