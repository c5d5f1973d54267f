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
from ..exceptions import InvalidInputError, SimulationDivergedError, SmcvelError, StudyError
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
from ..sim.lockstep import lockstep_reason, simulate_lockstep
from ..sim.log import SimulationLog
from ..sim.metrics import Metrics
from ..sim.plant import STICK_VELOCITY
from ..sim.sensing import Sensing
from . import controllers as registry
from .parameters import MOTOR_FIELDS
from .plan import RunPlan, RunPoint
from .spec import Study

#: A study's loops, ``[settings] backend``: simulate's, and "lockstep".
LOOPS = (*native.BACKENDS, "lockstep")
#: Runs of one task of the lockstep loop, at most, and at least where there are as many
#: (a run-step costs 1.7x a one-by-one run's at 2 runs, 0.8x at 5, 0.5x at 9, 0.27x at 64).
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
    #: controllers whose runs are stepped together in Python (``simulate_lockstep``)
    lockstep: tuple[str, ...] = ()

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
        nominal = load_robot(study.robot, tool_frame=study.tool_frame)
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
    backend = study.settings.backend
    if backend is not None and backend not in LOOPS:
        raise StudyError(
            f"[settings] backend = {backend!r} is not known; known: {', '.join(LOOPS)}"
        )
    prepared = Prepared(study, nominal, reference, q0, RunPlan(study, n), factories)
    python_loop: list[str] = []
    lockstep: list[str] = []
    if check:  # the first plant, its sensors and every controller build
        for k in range(len(study.controllers)):
            plant, _, controller = _objects(prepared, prepared.plan.point(k))
            if controller.nv != n:
                raise StudyError(
                    f"controller {study.labels[k]!r} has nv = {controller.nv}, the robot has "
                    f"nv = {n}"
                )
            reason = None
            if backend in ("native", "hybrid"):
                reason = native.supports(plant, controller, python_controller=backend == "hybrid")
            if reason is not None:
                raise StudyError(
                    f"[settings] backend = {backend!r}: controller {study.labels[k]!r}: {reason}"
                )
            natively = native.available() and native.supports(plant, controller) is None
            settings = _settings(study, prepared.plan.point(k), False)
            why_alone = lockstep_reason(plant, controller, settings)
            together = why_alone is None
            if backend == "lockstep" and not together:
                raise StudyError(
                    f'[settings] backend = "lockstep": controller {study.labels[k]!r}: '
                    f'{why_alone}; "python" runs it one run at a time'
                )
            if backend == "lockstep":
                lockstep.append(study.labels[k])
            elif backend is None and not natively:
                if together:
                    lockstep.append(study.labels[k])
                elif native.available():  # the hybrid loop would take it (the summary says)
                    python_loop.append(study.labels[k])
    return replace(prepared, python_loop=tuple(python_loop), lockstep=tuple(lockstep))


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
    st = study.settings
    loop = "python" if st.backend == "lockstep" else st.backend  # one run: by itself
    kw: dict[str, Any] = {} if loop is None else {"backend": loop}
    try:
        result = simulate(
            plant, controller, prepared.reference, settings, q0=prepared.q0, sensing=sensing, **kw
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
    """The runs to do, as tasks: runs of a controller in :attr:`Prepared.lockstep` in groups
    of consecutive runs of that controller (:data:`MIN_GROUP` to :data:`GROUP` runs, two or
    more a worker where there are enough, sizes as even as can be); any other run, or one
    whose log is kept, by itself."""
    labels = prepared.study.labels
    together: dict[str, list[int]] = {label: [] for label in prepared.lockstep}
    out: list[tuple[int, ...]] = []
    for i in indices:
        label = labels[i % len(labels)]
        if label in together and i not in logs:
            together[label].append(i)
        else:
            out.append((i,))
    for runs in together.values():
        if not runs:
            continue
        size = min(GROUP, max(MIN_GROUP, -(-len(runs) // (2 * max(1, workers)))))
        count = -(-len(runs) // size)  # groups, of sizes that differ by one at most
        base, extra = divmod(len(runs), count)
        k = 0
        for g in range(count):
            step = base + (g < extra)
            out.append(tuple(runs[k : k + step]))
            k += step
    return sorted(out)


def execute_points(
    prepared: Prepared, indices: tuple[int, ...], logs: set[int] | None = None
) -> list[tuple[dict[str, Any], SimulationLog | None]]:
    """Run a task of :func:`tasks`: its rows (and logs), a group of runs in lockstep."""
    logs = logs or set()
    if len(indices) == 1:
        return [execute_point(prepared, indices[0], log=indices[0] in logs)]
    t0 = time.perf_counter()
    study = prepared.study
    out: list[tuple[dict[str, Any], SimulationLog | None]] = []
    points, objects = [], []
    for i in indices:
        point = prepared.plan.point(i)
        try:
            objects.append(_objects(prepared, point))
            points.append(point)
        except Exception:  # a run that cannot be built: its own (error) row, as alone
            out.append(execute_point(prepared, i))
    if not points:
        return out
    try:  # a run that fails is an outcome; only bad input raises (a bug too: not caught)
        outcomes = simulate_lockstep(
            [o[0] for o in objects],
            [o[2] for o in objects],
            prepared.reference,
            _settings(study, points[0], False),
            q0=prepared.q0,
            sensing=[o[1] for o in objects],
            seeds=[p.seed for p in points],
        )
    except InvalidInputError:  # each run's row says it, as when run alone
        return out + [execute_point(prepared, p.run) for p in points]
    share = (time.perf_counter() - t0) / len(indices)
    for point, outcome in zip(points, outcomes, strict=True):
        if isinstance(outcome, SimulationResult):
            row = _point_row(prepared, point, outcome, None, None)
        elif isinstance(outcome, SimulationDivergedError):
            row = _point_row(prepared, point, outcome.result, outcome, None)
        else:
            row = _point_row(prepared, point, None, None, outcome)
        row["wall_time"] = share
        out.append((row, None))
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
    "LOOPS",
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
