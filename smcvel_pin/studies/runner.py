"""One run of a study, rebuilt from the study's spec and a run index (what workers do).

Workers receive a small JSON *payload* (the study's normalized tables and the import paths
of its controller factories) and a run index; they rebuild the nominal robot (cached per
process), the perturbed plant, the controller and the sensors, simulate, and return a flat
row of figures: metrics, not logs (a log only when asked for, for chosen runs).

The true plant of a run: the nominal model perturbed (link inertia scales, payload and its
position in the tool frame, joint friction), behind motors whose R, L, Km, Kb, Jm, B are
the study's motor data times the run's scale factors. The torque drive's amplifier keeps
believing the nominal motor (``Drive(nominal_motor=study.motor)``): a perturbed motor is
also a miscalibrated amplifier, as a real one would be.
"""

from __future__ import annotations

import functools
import json
import math
import os
import socket
import time
from dataclasses import dataclass, fields, replace
from typing import Any

import numpy as np

from .. import _validation as val
from ..control import Controller
from ..exceptions import SimulationDivergedError, SmcvelError, StudyError
from ..model.motor import Drive, MotorParameters
from ..model.robot import RobotModel
from ..model.robots import load_robot
from ..sim import (
    CachedReference,
    PaperReference,
    Plant,
    Reference,
    SimulationResult,
    SimulationSettings,
    SinusoidReference,
    native,
    simulate,
)
from ..sim.batch import Run, simulate_batch
from ..sim.log import SimulationLog
from ..sim.metrics import Metrics
from ..sim.plant import STICK_VELOCITY
from ..sim.sensing import Sensing
from . import controllers as registry
from .parameters import MOTOR_FIELDS
from .plan import RunPlan, RunPoint
from .spec import Study

#: Runs of one task (a batch of :func:`~smcvel_pin.sim.simulate_batch`), at most, and at
#: least where there are as many.
GROUP = 64
MIN_GROUP = 8

#: Row columns before the parameters, and after the metrics.
HEAD_COLUMNS = ("run", "plant", "point", "draw", "controller", "seed")
TAIL_COLUMNS = (
    "status",
    "diverged_at",
    "diverged_joint",
    "diverged_quantity",
    "message",
    "wall_time",
    "sim_wall_time",
    "worker",
)
#: Row statuses: finished, diverged (metrics up to the divergence), error (no metrics).
STATUSES = ("ok", "diverged", "error")
#: Columns that differ between two executions of the same run (timing, placement).
VOLATILE_COLUMNS = ("wall_time", "sim_wall_time", "worker")


def metric_columns(nv: int) -> list[str]:
    """Metric columns of a row: the scalar metrics, and ``name_j`` for per-joint ones."""
    out: list[str] = []
    for f in fields(Metrics):
        if f.name in ("rms_error", "max_error", "chattering_per_joint"):
            out.extend(f"{f.name}_{j}" for j in range(nv))
        else:
            out.append(f.name)
    return out


@dataclass(frozen=True)
class Prepared:
    """A study made ready to run: its nominal robot, reference, start pose and plan."""

    study: Study
    nominal: RobotModel
    reference: Reference
    q0: np.ndarray
    plan: RunPlan
    factories: dict[str, str]
    #: controllers with no native form, run on the Python loop by the default backend
    python_loop: tuple[str, ...] = ()

    @property
    def nv(self) -> int:
        return self.nominal.nv

    def columns(self) -> list[str]:
        """Every column of a row, in order."""
        return [*HEAD_COLUMNS, *self.plan.column_names(), *metric_columns(self.nv), *TAIL_COLUMNS]

    def payload(self) -> str:
        """What a worker needs to rebuild any run (JSON text, a few kB): the study's tables
        with each controller's type replaced by its factory's import path."""
        data = self.study.to_dict()
        for label, path in self.factories.items():
            data["controllers"][label]["type"] = path
        return json.dumps(data)  # key order kept: grid axes and controllers are ordered


@val.known_keywords
def prepare(study: Study, *, check: bool = True) -> Prepared:
    """Load the robot and check what needs it (per-joint lengths, the reference, each
    controller built once on the nominal model, the backend option), before any run."""
    try:
        nominal = load_robot(
            study.robot, tool_frame=study.tool_frame, locked_joints=study.locked_joints
        )
    except SmcvelError as exc:
        raise StudyError(f"[study] robot: {exc}") from exc
    n = nominal.nv
    for section in ("plant", "sensing"):
        for name, value in getattr(study, section).items():
            if isinstance(value, tuple) and len(value) != n:
                raise StudyError(
                    f"[{section}] {name} has {len(value)} values; {study.robot} has {n} joints "
                    "(give one value or one per joint)"
                )
    varied = set(study.grid) | set(study.random)
    friction = {"viscous", "coulomb", "static_ratio"} & (varied | set(study.plant))
    if friction and not study.plant["joint_friction"]:
        raise StudyError(
            f"{', '.join(sorted(friction))} set, but [plant] joint_friction = false ignores "
            "the joint friction"
        )
    reference, q0 = _reference(study, nominal)
    reference = CachedReference(reference)  # every run of the study tabulates it alike
    factories = {
        c.label: registry.resolve(c.type, f"[controllers.{c.label}]").path
        for c in study.controllers
    }
    prepared = Prepared(study, nominal, reference, q0, RunPlan(study, n), factories)
    python_loop: list[str] = []
    if check:  # the first plant, its sensors and every controller build
        for k in range(len(study.controllers)):
            plant, _, controller = _objects(prepared, prepared.plan.point(k))
            if controller.nv != n:
                raise StudyError(
                    f"controller {study.labels[k]!r} has nv = {controller.nv}, the robot has "
                    f"nv = {n}"
                )
            loop = _loop(study)
            reason = None
            if loop in ("native", "hybrid"):
                reason = native.supports(plant, controller, python_controller=loop == "hybrid")
            if reason is not None:
                raise StudyError(
                    f"[settings] loop = {loop!r}: controller {study.labels[k]!r}: {reason}"
                )
            if _loop(study) == "auto" and native.available():
                if native.supports(plant, controller) is not None:
                    python_loop.append(study.labels[k])  # the summary says: hybrid takes it
    return replace(prepared, python_loop=tuple(python_loop))


def _reference(study: Study, nominal: RobotModel) -> tuple[Reference, np.ndarray]:
    ref = study.reference
    kind = ref["kind"]
    if kind == "default":
        kind = "paper" if nominal.is_paper_arm else "sinusoid"
    if kind == "paper":
        if nominal.nv != 3:
            raise StudyError(
                f'[reference] kind = "paper" is the paper arm\'s (3 joints); {study.robot} '
                f'has {nominal.nv}: use "sinusoid" or "default"'
            )
        if "speed_fraction" in ref or "max_speed" in ref:
            raise StudyError('[reference] speed_fraction and max_speed are for kind = "sinusoid"')
        return PaperReference(), np.zeros(3)
    kw = {k: float(ref[k]) for k in ("speed_fraction", "max_speed") if k in ref}
    return SinusoidReference.for_robot(nominal, **kw)


@functools.lru_cache(maxsize=4)
def _from_payload(payload: str) -> Prepared:
    """A worker's prepared study, kept per process (the robot is loaded once)."""
    return prepare(Study.from_dict(json.loads(payload)), check=False)


def _objects(prepared: Prepared, point: RunPoint) -> tuple[Plant, Sensing, Controller]:
    """The true plant, the sensors and the controller of a run."""
    study, nominal = prepared.study, prepared.nominal
    options = ("joint_friction", "friction", "stick_velocity")
    v = {**{k: x for k, x in study.plant.items() if k not in options}, **point.values}
    true = nominal.perturbed(
        v.get("inertia_scale", 1.0),
        v.get("payload", 0.0),
        payload_offset=(v.get("payload_x", 0.0), v.get("payload_y", 0.0), v.get("payload_z", 0.0)),
        viscous=v.get("viscous"),
        coulomb=v.get("coulomb"),
    )
    if "static_ratio" in v:  # f_s = ratio × f_c of the true plant
        ratio = np.broadcast_to(np.asarray(v["static_ratio"], dtype=float), nominal.nv)
        true = true.perturbed(static=(ratio * true.model.friction).tolist())
    base = study.motor.for_joints(nominal.nv)
    motor = MotorParameters(
        **{
            field: tuple(
                (getattr(base, field) * np.broadcast_to(v.get(name, 1.0), nominal.nv)).tolist()
            )
            for name, field in MOTOR_FIELDS.items()
        },
        gear_ratio=tuple(base.gear_ratio.tolist()),
        efficiency=tuple(base.efficiency.tolist()),
    )
    drive = Drive(
        study.drive["kind"],
        study.drive.get("voltage_limit"),
        nominal_motor=study.motor,
        current_limit=study.drive.get("current_limit"),
    )
    plant = Plant(
        true,
        motor,
        drive,
        joint_friction=study.plant["joint_friction"],
        friction=study.plant.get("friction", "karnopp"),
        stick_velocity=study.plant.get("stick_velocity", STICK_VELOCITY),
    )
    s = {**{k: x for k, x in study.sensing.items()}, **point.values}
    counts = s.get("encoder_counts")
    sensing = Sensing(
        encoder_resolution=None if counts is None else 2 * math.pi / round(counts),
        velocity=s["velocity"],
        position_noise=s.get("position_noise", 0.0),
        velocity_noise=s.get("velocity_noise", 0.0),
        delay=round(s.get("delay", 0)),
    )
    spec = study.controllers[study.labels.index(point.controller)]
    context = registry.ControllerContext(
        plant, _settings(study, point, False), study.motor, drive, prepared.q0
    )
    controller = registry.build(
        prepared.factories[spec.label], nominal, spec.options, spec.label, context
    )
    return plant, sensing, controller


def _loop(study: Study) -> str:
    """The loop of the study's runs: ``[settings] loop``, "auto" when unset (the schema
    reads an old file's ``backend = "lockstep"``, a loop that is gone, as "auto")."""
    return study.settings.loop or "auto"


def _settings(study: Study, point: RunPoint, log: bool) -> SimulationSettings:
    st = study.settings
    return st.simulation(point.seed, _log_rate(st.step) if log else None)


def _log_rate(step: float) -> float:
    """About 1 kHz, a rate whose period is a multiple of the step."""
    return 1.0 / (max(1, round(1e-3 / step)) * step)


def simulate_point(
    prepared: Prepared, point: RunPoint, *, log: bool = False
) -> tuple[SimulationResult, SimulationDivergedError | None]:
    """Simulate one run; a divergence is caught and returned with the partial result."""
    study = prepared.study
    plant, sensing, controller = _objects(prepared, point)
    settings = _settings(study, point, log)
    try:
        result = simulate(
            plant,
            controller,
            prepared.reference,
            settings,
            q0=prepared.q0,
            sensing=sensing,
            loop=_loop(study),
        )
        return result, None
    except SimulationDivergedError as exc:
        assert exc.result is not None
        return exc.result, exc


def _row(prepared: Prepared, point: RunPoint) -> dict[str, Any]:
    return {
        "run": point.run,
        "plant": point.plant,
        "point": point.point,
        "draw": point.draw,
        "controller": point.controller,
        "seed": point.seed,
        **point.columns(),
    }


def _metrics(m: Metrics | None, nv: int) -> dict[str, Any]:
    if m is None:
        return {k: math.nan for k in metric_columns(nv)}
    out: dict[str, Any] = {}
    for k, value in m.as_dict().items():
        if isinstance(value, list):
            out.update({f"{k}_{j}": float(x) for j, x in enumerate(value)})
        else:
            out[k] = int(value) if k == "steps" else float(value)
    return out


def tasks(
    prepared: Prepared, indices: list[int], logs: set[int], workers: int
) -> list[tuple[int, ...]]:
    """The runs to do, as tasks: batches of consecutive runs (:data:`MIN_GROUP` to
    :data:`GROUP` runs, two or more a worker where there are enough, sizes as even as can
    be), each stepped by one :func:`~smcvel_pin.sim.simulate_batch` call. ``logs`` (runs
    whose log is kept) does not change the grouping: a batch keeps any run's log."""
    del prepared, logs
    runs = sorted(indices)
    if not runs:
        return []
    size = min(GROUP, max(MIN_GROUP, -(-len(runs) // (2 * max(1, workers)))))
    count = -(-len(runs) // size)  # batches, of sizes that differ by one at most
    base, extra = divmod(len(runs), count)
    out: list[tuple[int, ...]] = []
    k = 0
    for g in range(count):
        step = base + (g < extra)
        out.append(tuple(runs[k : k + step]))
        k += step
    return out


def execute_points(
    prepared: Prepared, indices: tuple[int, ...], logs: set[int] | None = None
) -> list[tuple[dict[str, Any], SimulationLog | None]]:
    """Run a task of :func:`tasks`, one :func:`~smcvel_pin.sim.simulate_batch` call: its
    rows (and the logs of the runs in ``logs``), each row what the run gives alone."""
    logs = logs or set()
    t0 = time.perf_counter()
    study = prepared.study
    out: list[tuple[dict[str, Any], SimulationLog | None]] = []
    points, runs = [], []
    for i in indices:
        point = prepared.plan.point(i)
        try:
            plant, sensing, controller = _objects(prepared, point)
        except Exception:  # a run that cannot be built: its own (error) row, as alone
            out.append(execute_point(prepared, i))
            continue
        points.append(point)
        settings = _settings(study, point, i in logs)
        runs.append(Run(plant, controller, prepared.reference, settings, sensing, prepared.q0))
    if not runs:
        return out
    try:  # a run that fails is an outcome; only bad input raises (a bug too: not caught)
        outcomes = simulate_batch(runs, loop=_loop(study))
    except SmcvelError:  # bad input: each run's row says it, as when run alone
        return out + [execute_point(prepared, p.run, log=p.run in logs) for p in points]
    share = (time.perf_counter() - t0) / len(indices)
    for point, outcome in zip(points, outcomes, strict=True):
        result = outcome if isinstance(outcome, SimulationResult) else None
        if isinstance(outcome, SimulationDivergedError):
            row = _point_row(prepared, point, outcome.result, outcome, None)
            result = outcome.result
        elif result is None:
            row = _point_row(prepared, point, None, None, outcome)
        else:
            row = _point_row(prepared, point, result, None, None)
        row["wall_time"] = share
        log = result.log if result is not None and point.run in logs else None
        out.append((row, log))
    return out


def execute_point(
    prepared: Prepared, index: int, *, log: bool = False
) -> tuple[dict[str, Any], SimulationLog | None]:
    """Run ``index`` of a prepared study: its row (and its log when ``log``)."""
    t0 = time.perf_counter()
    point = prepared.plan.point(index)
    result: SimulationResult | None = None
    diverged: SimulationDivergedError | None = None
    error: Exception | None = None
    try:
        result, diverged = simulate_point(prepared, point, log=log)
    except Exception as exc:  # a run that cannot be built or fails: one row, the study goes on
        error = exc
    row = _point_row(prepared, point, result, diverged, error)
    row["wall_time"] = time.perf_counter() - t0
    return row, (None if result is None or not log else result.log)


def _point_row(
    prepared: Prepared,
    point: RunPoint,
    result: SimulationResult | None,
    diverged: SimulationDivergedError | None,
    error: Exception | None,
) -> dict[str, Any]:
    """A run's row from how it ended (``wall_time`` is the caller's to set)."""
    row = _row(prepared, point)
    tail: dict[str, Any] = {
        "status": "ok",
        "diverged_at": math.nan,
        "diverged_joint": -1,
        "diverged_quantity": "",
        "message": "",
    }
    if error is not None:
        text = str(error) if isinstance(error, SmcvelError) else f"{type(error).__name__}: {error}"
        tail.update(status="error", message=text)
        result = None
    if diverged is not None:
        tail.update(
            status="diverged",
            diverged_at=diverged.time,
            diverged_joint=diverged.joint,
            diverged_quantity=diverged.quantity,
            message=str(diverged),
        )
    row.update(_metrics(None if result is None else result.metrics, prepared.nv))
    row.update(tail)
    row["sim_wall_time"] = math.nan if result is None else result.wall_time
    row["wall_time"] = math.nan
    row["worker"] = f"{socket.gethostname()}:{os.getpid()}"
    return row


def execute_run(payload: str, index: int, log: bool = False) -> tuple[dict[str, Any], Any]:
    """What a worker runs: rebuild the study from ``payload`` (cached) and run ``index``."""
    return execute_point(_from_payload(payload), int(index), log=log)


def execute_task(
    payload: str, indices: tuple[int, ...], logs: tuple[int, ...] = ()
) -> list[tuple[dict[str, Any], Any]]:
    """What a worker runs: the task ``indices`` of :func:`tasks` (the study rebuilt from
    ``payload``, cached per process)."""
    return execute_points(_from_payload(payload), tuple(int(i) for i in indices), set(logs))


__all__ = [
    "HEAD_COLUMNS",
    "STATUSES",
    "TAIL_COLUMNS",
    "VOLATILE_COLUMNS",
    "Prepared",
    "GROUP",
    "MIN_GROUP",
    "execute_point",
    "execute_points",
    "execute_run",
    "execute_task",
    "metric_columns",
    "prepare",
    "simulate_point",
    "tasks",
]
