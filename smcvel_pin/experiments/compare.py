"""The comparison a reviewer asks for: the paper's controllers against the standard
alternatives, on the paper's set-up (or any :class:`~smcvel_pin.experiments.PaperExperiment`).

Controllers (:data:`COMPARE_CONTROLLERS`, in table order):

- ``oracle``: inverse dynamics (eqs. 4-6) on the *true* rigid-body model, rotor inertia
  included: what perfect identification would give. An upper bound for identification,
  not for robust control: it still sees the motor's L/R lag and the joint friction.
- ``id``: inverse dynamics on the nominal model (the paper's baseline).
- ``smc``: the paper's ID + sliding-mode compensation (eq. 30), settings of the experiment.
- ``pi``: PI velocity loop with gravity compensation (:mod:`..control.pi_gravity`).
- ``bl-smc``: boundary-layer sliding mode, Slotine & Li (:mod:`..control.boundary_layer`).
- ``st-smc``: ID + super-twisting in place of u_sl, Levant (:mod:`..control.super_twisting`).
- ``tde``: time-delay estimation, Hsia & Gao; Youcef-Toumi & Ito (:mod:`..control.time_delay`).

The fair tuning rule (:func:`tuned_gains`; stated in every summary and printed table):

- error bandwidth: the experiment's Kv, Ki (the paper's 60, 900: ω = 30 rad/s, critically
  damped) for every law that has them (oracle, id, smc, st-smc, tde);
- pi: the same gains in torque units, Kp = m̄ Kv, Ki = m̄ Ki, m̄ = diag M̂(q0);
- bl-smc: λ, κ the roots of p² + Kv p + Ki (30, 30), switching gain k = the bound, and
  Φ = k / (λ_A − κ) with λ_A = min(R/(3L), 1/(5 Tc)) the bandwidth the unmodelled motor
  lag and the sampling allow (Slotine & Li 1991, ch. 7);
- st-smc: the paper's C, k1 = 1.5 √L, k2 = 1.1 L with L = the bound (Levant 1993);
- tde: M̄ = m̄ I, m̄ = λmin M̂(q0) (0.0378 kg·m² on the paper's arm, its workspace minimum);
- the bound: the paper's α (750 rad/s², the experiment's ``smc.alpha``) unless told.

:func:`controller_factories` returns name -> zero-argument factory (picklable) for a
nominal model, a true plant and an experiment: a robustness study draws a plant and
calls it per sample. :func:`run_comparison` runs the set on one experiment,
:func:`write_comparison` writes ``summary.json``, ``table.txt``, the overlay figure
``compare_errors.png`` (‖q̃̇(t)‖ of every controller) and each run's log.
"""

from __future__ import annotations

import functools
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import IO, Any, TypeVar

import numpy as np

from .. import _validation as val
from .._io import atomic_write_with, check_output_dir, write_json
from ..control import (
    BoundaryLayerGains,
    BoundaryLayerSlidingModeController,
    Controller,
    InverseDynamicsVelocityController,
    PIGravityController,
    PIGravityGains,
    SlidingModeCompensatedController,
    SuperTwistingController,
    SuperTwistingGains,
    TimeDelayEstimationController,
    TimeDelayGains,
)
from ..control.base import check_gain
from ..exceptions import InvalidInputError
from ..model.robot import RobotModel
from ..sim import Plant
from .paper import PaperExperiment, Run, run_controller

#: Controllers of the comparison, in table order.
COMPARE_CONTROLLERS = ("oracle", "id", "smc", "pi", "bl-smc", "st-smc", "tde")

#: What each one is, for tables and figures.
DESCRIPTIONS = {
    "oracle": "ID on the true model (upper bound of identification)",
    "id": "inverse dynamics, nominal model (eqs. 4-6)",
    "smc": "paper: ID + sliding-mode compensation (eq. 30)",
    "pi": "PI velocity loop + gravity compensation",
    "bl-smc": "boundary-layer sliding mode (Slotine & Li 1987)",
    "st-smc": "ID + super-twisting (Levant 1993)",
    "tde": "time-delay estimation (Hsia & Gao; Youcef-Toumi & Ito 1990)",
}

Factory = Callable[[], Controller]


@val.known_keywords
@dataclass(frozen=True)
class Tuning:
    """The free choices of the tuning rule (the rest follows from the experiment).

    Attributes:
        bound: uncertainty bound in acceleration units [rad/s²] for bl-smc's k and
            st-smc's L; None: the experiment's α (``smc.alpha``, 750).
        layer_bandwidth: bl-smc's in-layer bandwidth λ_A [rad/s]; None: min(R/(3L),
            1/(5 Tc)) from the motor and the control period (1/(5 Tc) with the ideal drive).
    """

    bound: float | None = None
    layer_bandwidth: float | None = None

    def __post_init__(self) -> None:
        if self.bound is not None:
            object.__setattr__(
                self, "bound", val.scalar(self.bound, "bound", minimum=0.0, strict=True)
            )
        if self.layer_bandwidth is not None:
            object.__setattr__(
                self,
                "layer_bandwidth",
                val.scalar(
                    self.layer_bandwidth, "layer_bandwidth", minimum=0.0, strict=True, unit="rad/s"
                ),
            )


@val.known_keywords
@dataclass(frozen=True)
class BaselineGains:
    """The gains :func:`tuned_gains` gives each baseline, and the numbers behind them.

    Attributes:
        pi, bl_smc, st_smc, tde: the gain dataclasses of the four baselines (None for one
            not asked of :func:`tuned_gains`).
        bound: the uncertainty bound used [rad/s²].
        layer_bandwidth: bl-smc's in-layer bandwidth λ_A [rad/s].
        inertia: m̄ = diag M̂(q0) used by pi [kg·m²].
    """

    pi: PIGravityGains | None
    bl_smc: BoundaryLayerGains | None
    st_smc: SuperTwistingGains | None
    tde: TimeDelayGains | None
    bound: float
    layer_bandwidth: float
    inertia: tuple[float, ...]

    def as_dict(self) -> dict[str, Any]:
        return {
            "rule": tuning_rule(),
            "bound": self.bound,
            "layer_bandwidth": self.layer_bandwidth,
            "inertia": list(self.inertia),
            **{
                name: gains.as_dict()
                for name, gains in (
                    ("pi", self.pi),
                    ("bl-smc", self.bl_smc),
                    ("st-smc", self.st_smc),
                    ("tde", self.tde),
                )
                if gains is not None
            },
        }


def tuning_rule() -> list[str]:
    """The tuning rule in words (for summaries and the printed table)."""
    return [
        "error bandwidth: the experiment's Kv, Ki for oracle, id, smc, st-smc, tde "
        "(paper: 60, 900, omega = 30 rad/s)",
        "pi: Kp = mbar Kv, Ki = mbar Ki, mbar = diag M_nominal(q0)",
        "bl-smc: lambda, kappa = roots of p^2 + Kv p + Ki; k = bound; "
        "Phi = k / (lambda_A - kappa), lambda_A = min(R/(3L), 1/(5 Tc))",
        "st-smc: C of the paper, k1 = 1.5 sqrt(L), k2 = 1.1 L, L = bound (Levant)",
        "tde: Mbar = mbar I, mbar = lambda_min M_nominal(q0)",
        "bound: the paper's alpha unless given",
    ]


def _bound(config: PaperExperiment, tuning: Tuning) -> float:
    if tuning.bound is not None:
        return tuning.bound
    alpha = check_gain(config.smc.alpha, "smc.alpha")
    value = max(alpha) if isinstance(alpha, tuple) else alpha
    if not value > 0.0:
        raise InvalidInputError(
            "smc.alpha = 0 cannot serve as the uncertainty bound of the baselines: give a "
            "Tuning(bound=...) > 0"
        )
    return float(value)


def layer_bandwidth(config: PaperExperiment, tuning: Tuning | None = None) -> float:
    """bl-smc's λ_A [rad/s]: the tuning's, or min(R/(3L) over joints, 1/(5 Tc))."""
    tuning = tuning if tuning is not None else Tuning()
    if tuning.layer_bandwidth is not None:
        return tuning.layer_bandwidth
    s = config.settings
    limit = 1.0 / (5.0 * s.control_every * s.step)
    if config.drive.uses_motor:
        r = np.atleast_1d(np.asarray(config.motor.resistance, dtype=float))
        ind = np.atleast_1d(np.asarray(config.motor.inductance, dtype=float))
        limit = min(limit, float(np.min(r / (3.0 * ind))))
    return limit


def tuned_gains(
    config: PaperExperiment,
    nominal: RobotModel,
    tuning: Tuning | None = None,
    names: Sequence[str] = COMPARE_CONTROLLERS,
) -> BaselineGains:
    """The baselines' gains by the rule of the module docstring, for ``config``; only those
    of ``names`` (a rule's limit on one baseline, bl-smc's λ_A > κ, does not stop another)."""
    tuning = tuning if tuning is not None else Tuning()
    if not isinstance(tuning, Tuning):
        raise InvalidInputError(f"tuning must be a Tuning, got {tuning!r}")
    bound = _bound(config, tuning)
    wa = layer_bandwidth(config, tuning)
    _, q0 = config.reference(nominal)  # the start pose (q = 0 on the paper's arm)
    inertia = tuple(np.diag(nominal.mass_matrix(q0)).tolist())
    wanted = set(names)
    return BaselineGains(
        pi=PIGravityGains.from_velocity_gains(nominal, config.gains, q0)
        if "pi" in wanted
        else None,
        bl_smc=BoundaryLayerGains.from_velocity_gains(config.gains, bound, wa)
        if "bl-smc" in wanted
        else None,
        st_smc=SuperTwistingGains.levant(bound, c=config.smc.c) if "st-smc" in wanted else None,
        tde=TimeDelayGains.from_model(nominal, q0) if "tde" in wanted else None,
        bound=bound,
        layer_bandwidth=wa,
        inertia=inertia,
    )


@val.known_keywords
def controller_factories(
    config: PaperExperiment,
    nominal: RobotModel,
    plant: Plant,
    *,
    tuning: Tuning | None = None,
    names: Sequence[str] = COMPARE_CONTROLLERS,
) -> dict[str, Factory]:
    """name -> a zero-argument factory of a fresh controller, for the experiment ``config``
    with the nominal model ``nominal`` and the true plant ``plant`` (the oracle's model).

    The factories pickle (``functools.partial`` of classes and models), so a study can
    ship them to worker processes.
    """
    for name in names:
        val.choice(name, "controller", COMPARE_CONTROLLERS)
    if not isinstance(plant, Plant):
        raise InvalidInputError(f"plant must be a Plant, got {plant!r}")
    g = tuned_gains(config, nominal, tuning, names)
    every: dict[str, Callable[[], Factory]] = {  # built for the names asked only
        "oracle": lambda: functools.partial(
            InverseDynamicsVelocityController, plant.robot, config.gains
        ),
        "id": lambda: functools.partial(InverseDynamicsVelocityController, nominal, config.gains),
        "smc": lambda: functools.partial(
            SlidingModeCompensatedController, nominal, config.gains, config.smc
        ),
        "pi": lambda: functools.partial(PIGravityController, nominal, _tuned(g.pi)),
        "bl-smc": lambda: functools.partial(
            BoundaryLayerSlidingModeController, nominal, _tuned(g.bl_smc)
        ),
        "st-smc": lambda: functools.partial(
            SuperTwistingController, nominal, config.gains, _tuned(g.st_smc)
        ),
        "tde": lambda: functools.partial(
            TimeDelayEstimationController, nominal.nv, _tuned(g.tde), config.gains
        ),
    }
    return {name: every[name]() for name in names}


_G = TypeVar("_G")


def _tuned(gains: _G | None) -> _G:
    """A baseline's gains, which tuned_gains computed because its name was asked."""
    assert gains is not None
    return gains


@val.known_keywords
def run_comparison(
    config: PaperExperiment | None = None,
    *,
    controllers: Sequence[str] = COMPARE_CONTROLLERS,
    tuning: Tuning | None = None,
    progress: Callable[[str], Callable[[float], None] | None] | None = None,
) -> dict[str, Run]:
    """Run each controller of ``controllers`` on the experiment (default: the paper's);
    a divergence is caught and recorded in its :class:`~smcvel_pin.experiments.Run`."""
    config = config if config is not None else PaperExperiment()
    nominal = config.nominal()
    factories = controller_factories(
        config, nominal, config.plant(nominal), tuning=tuning, names=controllers
    )
    runs = {}
    for name, make in factories.items():
        cb = progress(name) if progress is not None else None
        runs[name] = run_controller(config, name, nominal=nominal, controller=make(), progress=cb)
    return runs


def summarize_comparison(
    config: PaperExperiment,
    runs: Mapping[str, Run],
    tuning: Tuning | None = None,
) -> dict[str, Any]:
    """The content of the comparison's ``summary.json``."""
    from .report import machine_info

    controllers = {}
    for name, run in runs.items():
        controllers[name] = {"description": DESCRIPTIONS.get(name, name), **run.summary()}
    return {
        "controllers": controllers,
        "tuning": tuned_gains(config, config.nominal(), tuning).as_dict(),
        "settings": config.as_dict(),
        "machine": machine_info(),
    }


@val.known_keywords
def format_comparison(summary: Mapping[str, Any]) -> str:
    """A plain-text table of the comparison: one row per controller, then the tuning rule."""
    drive = summary.get("settings", {}).get("drive", {}).get("kind", "torque")
    unit = "V/s" if drive == "voltage" else "N m/s"
    chat = f"chattering [{unit}]"
    head = (
        f"{'controller':<8} {'L2_T [rad/s]':>12} {'max|e| [rad/s]':>14} {chat:>19} "
        f"{'peak V [V]':>11} {'peak i [A]':>10} {'energy [J]':>10} {'status':>10}  description"
    )
    lines = [head, "-" * len(head)]
    for name, s in summary["controllers"].items():
        d = s["diverged"]
        status = "ok" if d is None else f"div@{d['time']:.3g}s"
        lines.append(
            f"{name:<8} {s['L2']:>12.4g} {s['max_abs_error']:>14.4g} {s['chattering']:>19.4g} "
            f"{s['peak_voltage']:>11.4g} {s['peak_current']:>10.4g} {s['energy']:>10.4g} "
            f"{status:>10}  {s['description']}"
        )
    t = summary.get("tuning")
    if t:
        lines.append("")
        lines.append(
            f"tuning (bound = {t['bound']:g} rad/s^2, lambda_A = {t['layer_bandwidth']:g} rad/s, "
            f"bl-smc Phi = {_fmt(t['bl-smc']['phi'])} rad/s, st-smc k1 = "
            f"{_fmt(t['st-smc']['k1'])}, k2 = {_fmt(t['st-smc']['k2'])}, tde mbar = "
            f"{_fmt(t['tde']['mbar'])} kg m^2, pi Kp = {_fmt(t['pi']['kp'])}):"
        )
        lines.extend(f"  {rule}" for rule in t["rule"])
    return "\n".join(lines)


def _fmt(x: Any) -> str:
    return "/".join(f"{v:.4g}" for v in x) if isinstance(x, list) else f"{x:.4g}"


#: Figure styles: the paper's two keep the colours of the paper figures.
STYLES = {
    "oracle": {"color": "k", "ls": "--"},
    "id": {"color": "tab:red"},
    "smc": {"color": "tab:blue"},
    "pi": {"color": "tab:brown"},
    "bl-smc": {"color": "tab:green"},
    "st-smc": {"color": "tab:purple"},
    "tde": {"color": "tab:orange"},
}


def comparison_figure(runs: Mapping[str, Run]) -> Any:
    """The velocity-error norms ‖q̃̇(t)‖ [rad/s] of every run, overlaid (log scale).

    Returns a ``matplotlib.figure.Figure`` (no pyplot: no backend is picked).
    """
    from matplotlib.figure import Figure

    fig = Figure(figsize=(9, 6.0))
    ax = fig.subplots()
    lows = []
    for name, run in runs.items():
        log = run.result.log
        # the first row is the start at rest (zero error): not drawn on a log scale
        t, norm = log.t[1:], np.sqrt(np.sum(log.error[1:] ** 2, axis=1))
        label = f"{name}: {DESCRIPTIONS.get(name, name)}"
        if run.diverged is not None:
            label += f" (diverged at {run.diverged.time:.3g} s)"
        ax.semilogy(t, norm, lw=0.9, label=label, **STYLES.get(name, {}))
        positive = norm[norm > 0.0]
        if positive.size:
            lows.append(float(np.percentile(positive, 1.0)))
    if lows:
        ax.set_ylim(bottom=0.5 * min(lows))
    ax.set_xlabel("t [s]")
    ax.set_ylabel("velocity error norm [rad/s]")
    ax.set_title("Velocity error of each controller (same error bandwidth, same bound)")
    ax.grid(alpha=0.3, which="both")
    # below the axes: the curves fill the whole plot
    ax.legend(loc="upper center", bbox_to_anchor=(0.5, -0.12), ncol=2, fontsize=7, frameon=False)
    fig.tight_layout()
    return fig


@val.known_keywords
def write_comparison(
    config: PaperExperiment,
    runs: Mapping[str, Run],
    out: str | Path,
    *,
    tuning: Tuning | None = None,
    figures: bool = True,
    logs: bool = True,
) -> dict[str, Path]:
    """Write ``summary.json``, ``table.txt``, ``compare_errors.png`` and ``<name>.npz``
    into ``out``; returns file name -> path."""
    out = check_output_dir(out)
    out.mkdir(parents=True, exist_ok=True)
    written: dict[str, Path] = {}
    summary = summarize_comparison(config, runs, tuning)
    if logs:
        for name, run in runs.items():
            written[f"{name}.npz"] = run.result.log.save_npz(out / f"{name}.npz")
    if figures:
        from ..viz.plots import save_figure

        written["compare_errors.png"] = save_figure(
            comparison_figure(runs), out / "compare_errors.png"
        )
    table = format_comparison(summary) + "\n"

    def write_table(f: IO[Any]) -> None:
        f.write(table)

    written["table.txt"] = atomic_write_with(out / "table.txt", write_table, "w")
    written["summary.json"] = write_json(out / "summary.json", summary)
    return written


__all__ = [
    "COMPARE_CONTROLLERS",
    "DESCRIPTIONS",
    "BaselineGains",
    "Tuning",
    "comparison_figure",
    "controller_factories",
    "format_comparison",
    "layer_bandwidth",
    "run_comparison",
    "summarize_comparison",
    "tuned_gains",
    "tuning_rule",
    "write_comparison",
]
