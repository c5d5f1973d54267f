"""The paper's experiment (Sec. VIII), and sweeps around it.

Set-up (DESIGN.md point 8): the nominal 3-DOF arm for the controllers; the true plant is
that arm with every link's mass and rotational inertia ×1.5 ("50 % variation") and a
3 kg payload at the tool, driven through the PMDC motors (torque drive by default);
Kv = 60, Ki = 900, C = 60, α = 750, β = 1650, γ = 7.5, δ = 0.001; h = 1e-5 s, T = 4 s,
start at rest at q = 0 (arm stretched horizontally), the references of Sec. VIII-A.
The figure of merit is eq. (58).

:func:`run_paper_experiment` runs inverse dynamics alone ("id") and with sliding-mode
compensation ("smc"); :func:`write_outputs` writes ``summary.json``, the logs, figures in
the manner of Figs. 3-5, and one HTML animation per controller.
"""

from __future__ import annotations

import dataclasses
import multiprocessing
import platform
from collections.abc import Callable, Sequence
from concurrent.futures import ProcessPoolExecutor, as_completed
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from . import _validation as val
from ._io import write_json
from .actuators import DRIVE_KINDS, Drive, MotorParameters
from .controllers import (
    LAWS,
    PAPER_SLIDING_MODE_GAINS,
    PAPER_VELOCITY_GAINS,
    SWITCHING_FUNCTIONS,
    Controller,
    InverseDynamicsVelocityController,
    SlidingModeCompensatedController,
)
from .exceptions import SimulationDivergedError
from .plant import Plant
from .references import PaperReference
from .robot import RobotModel
from .simulation import SimulationResult, SimulationSettings, simulate

#: Controller names of the paper experiment, in order.
CONTROLLERS = ("id", "smc")


@dataclass(frozen=True)
class PaperExperiment:
    """Settings of the paper experiment; the defaults are the paper's (Sec. VIII-A).

    Attributes:
        payload: point mass at the tool of the true plant [kg].
        inertia_scale: factor on link masses and inertias of the true plant.
        delta: boundary layer δ of eq. (56) [rad/s].
        law: "paper" (eq. 46 as printed) or "reduced".
        switching: "eq56", "sat", "tanh" or "sign".
        drive: "torque", "voltage" or "ideal".
        voltage_limit: armature voltage limit [V] or None.
        step, duration, controller_period, integrator, log_rate, max_speed: see
            SimulationSettings.
        motor: the motor data of the true plant.
    """

    payload: float = 3.0
    inertia_scale: float = 1.5
    delta: float = 1e-3
    law: str = "paper"
    switching: str = "eq56"
    drive: str = "torque"
    voltage_limit: float | None = None
    step: float = 1e-5
    duration: float = 4.0
    controller_period: float | None = None
    integrator: str = "euler"
    log_rate: float = 1000.0
    max_speed: float = 1e4
    motor: MotorParameters = field(default_factory=MotorParameters)

    def __post_init__(self) -> None:
        val.scalar(self.payload, "payload", minimum=0.0, unit="kg")
        val.scalar(self.inertia_scale, "inertia_scale", minimum=0.0, strict=True)
        val.scalar(self.delta, "delta", minimum=0.0, strict=True)
        val.choice(self.law, "law", LAWS)
        val.choice(self.switching, "switching function", SWITCHING_FUNCTIONS)
        val.choice(self.drive, "drive", DRIVE_KINDS)
        self.settings()  # checks step, duration, period, integrator, log rate
        Drive(self.drive, self.voltage_limit)

    def settings(self) -> SimulationSettings:
        return SimulationSettings(
            step=self.step,
            duration=self.duration,
            controller_period=self.controller_period,
            integrator=self.integrator,
            log_rate=self.log_rate,
            max_speed=self.max_speed,
        )

    def replace(self, **changes: Any) -> PaperExperiment:
        return dataclasses.replace(self, **changes)

    def nominal(self) -> RobotModel:
        return RobotModel.paper_arm()

    def plant(self, nominal: RobotModel) -> Plant:
        true = nominal.perturbed(inertia_scale=self.inertia_scale, payload=self.payload)
        return Plant(true, self.motor, Drive(self.drive, self.voltage_limit))

    def controller(self, name: str, nominal: RobotModel) -> Controller:
        if name == "id":
            return InverseDynamicsVelocityController(nominal, PAPER_VELOCITY_GAINS)
        if name == "smc":
            return SlidingModeCompensatedController(
                nominal,
                PAPER_VELOCITY_GAINS,
                dataclasses.replace(PAPER_SLIDING_MODE_GAINS, delta=self.delta),
                switching=self.switching,
                law=self.law,
            )
        raise val.UnknownNameError(f"unknown controller {name!r}; known: {', '.join(CONTROLLERS)}")

    def as_dict(self) -> dict[str, Any]:
        d = dataclasses.asdict(self)
        d["motor"] = self.motor.as_dict()
        d["controller_period"] = self.settings().control_every * self.step
        d["gains"] = {
            **PAPER_VELOCITY_GAINS.as_dict(),
            **dataclasses.replace(PAPER_SLIDING_MODE_GAINS, delta=self.delta).as_dict(),
        }
        return d


@dataclass
class Run:
    """One controller's run: its result, and the divergence if it stopped early."""

    name: str
    result: SimulationResult
    diverged: SimulationDivergedError | None = None

    def summary(self) -> dict[str, Any]:
        out: dict[str, Any] = self.result.metrics.as_dict()
        out["wall_time"] = self.result.wall_time
        out["real_time_factor"] = self.result.real_time_factor
        out["diverged"] = (
            None
            if self.diverged is None
            else {
                "time": self.diverged.time,
                "joint": self.diverged.joint,
                "joint_name": self.diverged.joint_name,
                "quantity": self.diverged.quantity,
                "value": self.diverged.value,
                "message": str(self.diverged),
            }
        )
        out["controller"] = self.result.log.metadata.get("controller", {})
        return out


def run_controller(
    config: PaperExperiment,
    name: str,
    *,
    nominal: RobotModel | None = None,
    progress: Callable[[float], None] | None = None,
) -> Run:
    """Run one controller of the experiment; a divergence is caught and recorded."""
    nominal = nominal if nominal is not None else config.nominal()
    try:
        result = simulate(
            config.plant(nominal),
            config.controller(name, nominal),
            PaperReference(),
            config.settings(),
            progress=progress,
        )
        return Run(name, result)
    except SimulationDivergedError as exc:
        assert exc.result is not None
        return Run(name, exc.result, exc)


def run_paper_experiment(
    config: PaperExperiment | None = None,
    *,
    controllers: Sequence[str] = CONTROLLERS,
    progress: Callable[[str], Callable[[float], None] | None] | None = None,
) -> dict[str, Run]:
    """Run the paper experiment; ``progress(name)`` may return a per-run progress callback."""
    config = config if config is not None else PaperExperiment()
    nominal = config.nominal()
    runs = {}
    for name in controllers:
        cb = progress(name) if progress is not None else None
        runs[name] = run_controller(config, name, nominal=nominal, progress=cb)
    return runs


def summarize(config: PaperExperiment, runs: dict[str, Run]) -> dict[str, Any]:
    """The content of ``summary.json``."""
    out: dict[str, Any] = {name: run.summary() for name, run in runs.items()}
    if "id" in runs and "smc" in runs:
        l2_smc = runs["smc"].result.metrics.L2
        out["L2_ratio_id_over_smc"] = runs["id"].result.metrics.L2 / l2_smc if l2_smc else None
    out["settings"] = config.as_dict()
    out["machine"] = {
        "python": platform.python_version(),
        "platform": platform.platform(),
        "processor": platform.processor() or platform.machine(),
    }
    return out


def _command_unit(drive: str) -> str:
    return "V/s" if drive == "voltage" else "N m/s"


def format_table(summary: dict[str, Any], names: Sequence[str] = CONTROLLERS) -> str:
    """A plain-text table of the headline figures."""
    unit = _command_unit(summary.get("settings", {}).get("drive", "torque"))
    chat = f"chattering [{unit}]"
    head = (
        f"{'controller':<10} {'L2_T [rad/s]':>13} {'max|e| [rad/s]':>15} "
        f"{chat:>19} {'peak V [V]':>11} {'peak i [A]':>11} {'status':>10}"
    )
    lines = [head, "-" * len(head)]
    for name in names:
        if name not in summary:
            continue
        s = summary[name]
        status = "ok" if s["diverged"] is None else f"div@{s['diverged']['time']:.3g}s"
        lines.append(
            f"{name:<10} {s['L2']:>13.5g} {s['max_abs_error']:>15.4g} {s['chattering']:>19.4g} "
            f"{s['peak_voltage']:>11.4g} {s['peak_current']:>11.4g} {status:>10}"
        )
    ratio = summary.get("L2_ratio_id_over_smc")
    if ratio is not None:
        lines.append(f"L2_T(id) / L2_T(smc) = {ratio:.4g}")
    return "\n".join(lines)


def write_outputs(
    config: PaperExperiment,
    runs: dict[str, Run],
    out: str | Path,
    *,
    figures: bool = True,
    html: bool = True,
    csv: bool = False,
) -> dict[str, Path]:
    """Write ``summary.json``, ``<name>.npz`` logs (and CSV), figures and HTML into ``out``."""
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    written: dict[str, Path] = {}
    for name, run in runs.items():
        written[f"{name}.npz"] = run.result.log.save_npz(out / f"{name}.npz")
        if csv:
            written[f"{name}.csv"] = run.result.log.save_csv(out / f"{name}.csv")
    if figures:
        from .plotting import paper_figures

        written.update(paper_figures({n: r.result.log for n, r in runs.items()}, out))
    if html:
        from .visualization import export_html

        robot = config.nominal()
        for name, run in runs.items():
            log = run.result.log
            written[f"{name}.html"] = export_html(
                robot, log.t, log.q, log.q_ref, out / f"{name}.html"
            )
    written["summary.json"] = write_json(out / "summary.json", summarize(config, runs))
    return written


# ---------------------------------------------------------------------- sweeps


#: Settings of :class:`PaperExperiment` that :func:`sweep` can vary.
SWEEP_PARAMETERS = (
    "controller_period",
    "delta",
    "inertia_scale",
    "payload",
    "step",
    "voltage_limit",
)


@dataclass(frozen=True)
class SweepRow:
    """One point of a sweep: one controller's figures at one setting."""

    parameter: str
    value: float
    controller: str
    law: str
    L2: float
    max_abs_error: float
    chattering: float
    peak_voltage: float
    diverged_at: float | None
    wall_time: float

    def as_dict(self) -> dict[str, Any]:
        return dataclasses.asdict(self)


def sweep(
    parameter: str,
    values: Sequence[float],
    *,
    laws: Sequence[str] = LAWS,
    controllers: Sequence[str] = ("smc",),
    config: PaperExperiment | None = None,
    progress: Callable[[str], Callable[[float], None] | None] | None = None,
    jobs: int = 1,
) -> list[SweepRow]:
    """Run the experiment's controllers for each value of ``parameter`` (one of
    :data:`SWEEP_PARAMETERS`); the SMC controller once per law, "id" once per value.

    ``jobs`` > 1 runs that many points at once, each in its own process (the rows are the
    same as with ``jobs = 1``, in the same order; each row's ``wall_time`` is its own run's).
    With ``jobs`` > 1, ``progress(label)`` is told 1.0 when the point is done. The workers
    are started with "spawn" and import the main module: in a script, call this under
    ``if __name__ == "__main__":``.
    """
    val.choice(parameter, "sweep parameter", SWEEP_PARAMETERS)
    for name in controllers:
        val.choice(name, "controller", CONTROLLERS)
    if isinstance(jobs, bool) or not isinstance(jobs, int) or jobs < 1:
        raise val.InvalidInputError(f"jobs = {jobs!r} is not allowed: it must be an integer >= 1")
    base = config if config is not None else PaperExperiment()
    plan = [("id", "-")] if "id" in controllers else []
    plan += [("smc", law) for law in laws] if "smc" in controllers else []
    points = []
    for name, law in plan:
        for value in values:
            cfg = base.replace(
                **{parameter: float(value)}, **({"law": law} if name == "smc" else {})
            )
            label = f"{name} {law if name == 'smc' else ''} {parameter}={value:g}"
            points.append((name, law, float(value), cfg, label))
    if jobs == 1 or len(points) < 2:
        nominal = base.nominal()
        return [
            _sweep_point(
                parameter, value, name, law, cfg, nominal, progress(label) if progress else None
            )
            for name, law, value, cfg, label in points
        ]
    # "spawn": fresh interpreters, safe whatever threads this process runs (a viewer, say)
    context = multiprocessing.get_context("spawn")
    rows: list[SweepRow | None] = [None] * len(points)
    with ProcessPoolExecutor(max_workers=min(jobs, len(points)), mp_context=context) as pool:
        futures = {}
        for k, (name, law, value, cfg, label) in enumerate(points):
            future = pool.submit(_sweep_point, parameter, value, name, law, cfg)
            futures[future] = (k, progress(label) if progress else None)
        for future in as_completed(futures):
            k, done = futures[future]
            rows[k] = future.result()
            if done is not None:
                done(1.0)
    return [r for r in rows if r is not None]


def _sweep_point(
    parameter: str,
    value: float,
    name: str,
    law: str,
    config: PaperExperiment,
    nominal: RobotModel | None = None,
    progress: Callable[[float], None] | None = None,
) -> SweepRow:
    """One point of a sweep (module level: worker processes run it too)."""
    run = run_controller(config, name, nominal=nominal, progress=progress)
    m = run.result.metrics
    return SweepRow(
        parameter,
        value,
        name,
        law,
        m.L2,
        m.max_abs_error,
        m.chattering,
        m.peak_voltage,
        None if run.diverged is None else run.diverged.time,
        run.result.wall_time,
    )


def format_sweep(rows: Sequence[SweepRow]) -> str:
    """A plain-text table of a sweep."""
    if not rows:
        return "(no rows)"
    p = rows[0].parameter
    head = (
        f"{'controller':<10} {'law':<8} {p:>17} {'L2_T [rad/s]':>13} {'max|e| [rad/s]':>15} "
        f"{'chattering':>11} {'peak V [V]':>11} {'diverged at [s]':>16}"
    )
    lines = [head, "-" * len(head)]
    for r in rows:
        div = "-" if r.diverged_at is None else f"{r.diverged_at:.4g}"
        lines.append(
            f"{r.controller:<10} {r.law:<8} {r.value:>17.4g} {r.L2:>13.5g} "
            f"{r.max_abs_error:>15.4g} {r.chattering:>11.4g} {r.peak_voltage:>11.4g} {div:>16}"
        )
    return "\n".join(lines)


__all__ = [
    "CONTROLLERS",
    "SWEEP_PARAMETERS",
    "PaperExperiment",
    "Run",
    "SweepRow",
    "format_sweep",
    "format_table",
    "run_controller",
    "run_paper_experiment",
    "summarize",
    "sweep",
    "write_outputs",
]
