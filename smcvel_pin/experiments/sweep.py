"""Sweeps around the paper experiment: one setting varied, the rest held at the paper's."""

from __future__ import annotations

import dataclasses
import multiprocessing
from collections.abc import Callable, Sequence
from concurrent.futures import ProcessPoolExecutor, as_completed
from dataclasses import dataclass
from typing import Any

from .. import _validation as val
from ..control import LAWS
from ..model.robot import RobotModel
from .paper import CONTROLLERS, PaperExperiment, run_controller

#: What :func:`sweep` can vary, and where that lives in a :class:`PaperExperiment`.
SWEEP_PARAMETERS = {
    "controller_period": "settings.controller_period",
    "delta": "smc.delta",
    "inertia_scale": "inertia_scale",
    "payload": "payload",
    "step": "settings.step",
    "voltage_limit": "drive.voltage_limit",
}


@val.known_keywords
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
    settings: dict[str, Any]

    def as_dict(self) -> dict[str, Any]:
        return dataclasses.asdict(self)


def sweep_parameter(name: str) -> str:
    """The canonical name of a sweep parameter ("inertia-scale" is "inertia_scale")."""
    return val.choice(
        name.replace("-", "_") if isinstance(name, str) else name,
        "sweep parameter",
        SWEEP_PARAMETERS,
    )


@val.known_keywords
def sweep(
    parameter: str,
    values: Sequence[float],
    *,
    controllers: Sequence[str] = ("smc",),
    laws: Sequence[str] | None = None,
    config: PaperExperiment | None = None,
    progress: Callable[[str], Callable[[float], None] | None] | None = None,
    jobs: int = 1,
) -> list[SweepRow]:
    """Run the experiment's controllers for each value of ``parameter`` (one of
    :data:`SWEEP_PARAMETERS`); "smc" once per law of ``laws`` (default: the experiment's
    own law), "id" once per value.

    ``jobs`` > 1 runs that many points at once, each in its own process (the rows are the
    same as with ``jobs = 1``, in the same order; each row's ``wall_time`` is its own run's).
    With ``jobs`` > 1, ``progress(label)`` is told 1.0 when the point is done. The workers
    are started with "spawn" and import the main module: in a script, call this under
    ``if __name__ == "__main__":``.
    """
    parameter = sweep_parameter(parameter)
    for name in controllers:
        val.choice(name, "controller", CONTROLLERS)
    if isinstance(jobs, bool) or not isinstance(jobs, int) or jobs < 1:
        raise val.InvalidInputError(f"jobs = {jobs!r} is not allowed: it must be an integer >= 1")
    base = config if config is not None else PaperExperiment()
    laws = [base.smc.law] if laws is None else [val.choice(x, "law", LAWS) for x in laws]
    values = [val.scalar(x, parameter) for x in values]
    plan = [("id", "-")] if "id" in controllers else []
    plan += [("smc", law) for law in laws] if "smc" in controllers else []
    points = []
    for name, law in plan:
        for value in values:
            changes: dict[str, Any] = {SWEEP_PARAMETERS[parameter]: value}
            if name == "smc":
                changes["smc.law"] = law
            label = f"{name} {law if name == 'smc' else ''} {parameter}={value:g}"
            points.append((name, law, value, base.replace(**changes), label))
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
        config.as_dict(),
    )


__all__ = ["SWEEP_PARAMETERS", "SweepRow", "sweep", "sweep_parameter"]
