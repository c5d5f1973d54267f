"""The fixed-step closed loop, :func:`simulate`.

One run goes, every integration step h (default 1e-5 s, the paper's):

    reference → controller (nominal model) → drive → motor → true plant (ABA) → state → ...

The controller runs every control period Tc = N·h (default N = 1) and its command is held
in between (zero-order hold). The plant is advanced by semi-implicit Euler (default) or
RK4 (see :mod:`smcvel_pin.sim.plant`). The run starts at rest unless told otherwise.

Metrics (:mod:`smcvel_pin.sim.metrics`) are accumulated from every step; the log keeps
rows at ``log_rate`` (default 1 kHz), so a 4 s trip at 100 kHz stays small. A run that
diverges (a non-finite state, a speed beyond ``max_speed``) stops with
:class:`~smcvel_pin.exceptions.SimulationDivergedError`, which says when and at which
joint and carries the result recorded up to there.

The loop works on Python floats (see :mod:`smcvel_pin.sim.plant`); per-step records go
into flat lists that are turned into arrays, checked and folded into the metrics once per
chunk of steps (4096 by default), and the chunk's log rows become arrays too, so memory
grows with the log's arrays only. The chunk size changes nothing in the results.
"""

from __future__ import annotations

import gc
import struct
import time
from collections.abc import Callable
from typing import Any

import numpy as np

from .. import _validation as val
from ..control.base import Controller, FloatController
from ..exceptions import DimensionError, SimulationDivergedError
from .log import LOG_FIELDS, SimulationLog, SimulationResult
from .metrics import MetricAccumulator
from .plant import Plant
from .references import Reference, ReferenceSample
from .sensing import Sensing, Sensor, noise_samples
from .settings import SimulationSettings

ProgressCallback = Callable[[float], None]
StepFunction = Callable[[float, list[float], list[float], Any, Any, list[float]], list[float]]


def simulate(
    plant: Plant,
    controller: Controller,
    reference: Reference,
    settings: SimulationSettings | None = None,
    *,
    q0: Any = None,
    v0: Any = None,
    sensing: Sensing | None = None,
    progress: ProgressCallback | None = None,
    chunk: int = 4096,
) -> SimulationResult:
    """Run the closed loop from t = 0 and return its log and metrics.

    Args:
        plant: the true plant (its state is reset to (q0, v0) and zero current).
        controller: any :class:`~smcvel_pin.control.Controller`.
        reference: the velocity reference (its nv must match).
        settings: step, duration, controller period, integrator, log rate, seed.
        q0, v0: initial state [rad], [rad/s]; default: zeros (at rest, q = 0).
        sensing: encoders, noise and delay between the plant and the controller
            (:class:`~smcvel_pin.sim.sensing.Sensing`); default: exact measurements.
        progress: called with the fraction done, about once per chunk.
        chunk: steps per chunk (records are checked and folded into metrics per chunk).

    Raises:
        SimulationDivergedError: a state went non-finite or a speed exceeded
            ``settings.max_speed``; ``error.result`` holds what was recorded until then.
    """
    settings = settings if settings is not None else SimulationSettings()
    sensing = sensing if sensing is not None else Sensing()
    for name, value, kind in (
        ("plant", plant, Plant),
        ("controller", controller, Controller),
        ("reference", reference, Reference),
        ("settings", settings, SimulationSettings),
        ("sensing", sensing, Sensing),
    ):
        if not isinstance(value, kind):
            raise val.InvalidInputError(
                f"{name} must be a {kind.__name__}, got {type(value).__name__}"
            )
    if isinstance(chunk, bool) or not isinstance(chunk, int | np.integer) or chunk < 1:
        raise val.InvalidInputError(f"chunk = {chunk!r} is not allowed: it must be an integer >= 1")
    n = plant.n
    for what, size in (("controller", controller.nv), ("reference", reference.nv)):
        if size != n:
            raise DimensionError(f"the {what} has nv = {size}, the plant has nv = {n}")
    owner = f"the plant has nv = {n}"
    q_init = val.vector(np.zeros(n) if q0 is None else q0, n, "q0", owner)
    v_init = val.vector(np.zeros(n) if v0 is None else v0, n, "v0", owner)
    plant.reset(q_init, v_init)
    plant.configure(settings.step, settings.integrator)
    controller.reset(0.0, q_init, v_init, settings.control_every * settings.step)
    run = _Run(plant, controller, reference, settings, q_init, int(chunk), sensing)
    # The loop allocates many short-lived lists and makes no reference cycles: the cyclic
    # garbage collector would only spend time scanning them (about 7 % of a 4 s trip).
    gc_was_enabled = gc.isenabled()
    gc.disable()
    try:
        K = settings.n_steps
        k0 = 0
        while k0 < K:
            k1 = min(K, k0 + run.chunk)
            run.chunk_steps(k0, k1)
            k0 = k1
            if progress is not None:
                progress(k0 / K)
        run.final_row()
    finally:
        controller.record = False
        if gc_was_enabled:
            gc.enable()
    return run.result(completed=True)


def step_function(controller: Controller) -> StepFunction:
    """What the loop calls every control period: a float controller's ``step``, or an
    adapter that calls ``compute`` with numpy arrays."""
    if isinstance(controller, FloatController):
        return controller.step
    n, name = controller.nv, type(controller).__name__

    def adapter(
        t: float, q: list[float], v: list[float], qa: Any, va: Any, ref: list[float]
    ) -> list[float]:
        r = np.array(ref)
        sample = ReferenceSample(r[:n], r[n : 2 * n], r[2 * n :])
        out = np.asarray(controller.compute(t, np.array(q), np.array(v), sample), dtype=np.float64)
        if out.shape != (n,):
            raise DimensionError(f"{name}.compute returned shape {out.shape}, expected ({n},)")
        result: list[float] = out.tolist()
        return result

    return adapter


class _Run:
    """The state of one :func:`simulate` call, advanced chunk by chunk."""

    def __init__(
        self,
        plant: Plant,
        controller: Controller,
        reference: Reference,
        settings: SimulationSettings,
        q_init: np.ndarray,
        chunk: int,
        sensing: Sensing,
    ) -> None:
        n = plant.n
        self.sensing = sensing
        self.sensor = (
            None
            if sensing.ideal
            else Sensor(sensing, plant.q, plant.v, settings.control_every * settings.step)
        )
        self.rng = np.random.default_rng(settings.seed)
        self.noise: list[list[float]] | None = None
        self.plant, self.controller, self.reference = plant, controller, reference
        self.settings, self.q_init, self.n = settings, q_init, n
        self.chunk = chunk
        self.step = step_function(controller)
        self.acc = MetricAccumulator(n, settings.step)
        self.rows: list[tuple[Any, ...]] = []  # log rows of the current chunk (Python objects)
        self.parts: list[_LogPart] = []  # earlier chunks' rows, as arrays (8 bytes a value)
        self.row_ref: list[np.ndarray] = []  # (m, 3, n) reference rows of the logged instants
        self.u: list[float] = [0.0] * n
        self.signals: dict[str, Any] = {}
        self.psi_last: np.ndarray | None = None
        self.wall0 = time.perf_counter()
        self.acc.add_errors(reference.table(np.zeros(1))[:, 0] - np.array([plant.v]))

    def compact(self) -> None:
        """Turn the current chunk's log rows into arrays (memory: a few times less)."""
        if self.rows:
            self.parts.append(_LogPart.of(self.rows, self.n))
            self.rows = []

    def result(self, completed: bool) -> SimulationResult:
        self.compact()
        log = _build_log(
            self.parts,
            self.row_ref,
            self.plant,
            self.controller,
            self.settings,
            self.sensing,
            self.q_init,
        )
        wall = time.perf_counter() - self.wall0
        return SimulationResult(log, self.acc.result(), self.settings, wall, completed)

    def control(self, k: int, ci: int, ref_row: list[float], record: bool) -> list[float]:
        """The controller's step at step k, the chunk's ci-th control step (its signals
        kept when they will be logged)."""
        plant, ctrl, t = self.plant, self.controller, k * self.settings.step
        q, v, qa, va = plant.q, plant.v, plant.qa, plant.va
        if self.sensor is not None:
            q, v, qa, va = self.sensor.measure(q, v, None if self.noise is None else self.noise[ci])
        if not record:
            return self.step(t, q, v, qa, va, ref_row)
        ctrl.record = True
        u = self.step(t, q, v, qa, va, ref_row)
        ctrl.record = False
        self.signals = ctrl.signals()
        return u

    def chunk_steps(self, k0: int, k1: int) -> None:
        """Steps k0 .. k1-1: the hot loop, then checks and metrics for the chunk."""
        plant, n = self.plant, self.n
        h = self.settings.step
        N, D = self.settings.control_every, self.settings.log_every
        B = k1 - k0
        tab = self.reference.table(np.arange(k0, k1 + 1) * h, psi0=self.psi_last)
        self.psi_last = tab[-1, 2]
        first_ctrl = -(-k0 // N) * N
        ctrl_idx = np.arange(first_ctrl - k0, B, N)
        # one flat row [q̇_d, q̈_d, ψ_d] per control instant (fewer lists: cheaper)
        ref_rows = tab[ctrl_idx].reshape(-1, 3 * n).tolist()
        if self.sensing.noisy:
            self.noise = noise_samples(self.sensing, self.rng, len(ctrl_idx), n).tolist()
        first_log = -(-k0 // D) * D
        self.row_ref.append(tab[np.arange(first_log - k0, B, D)])
        plant_step, control = plant.step, self.control
        q, v, cur, V, tau = plant.q, plant.v, plant.i, plant.voltage, plant.torque
        mean = plant.mean_current
        rows, u = self.rows, self.u
        rec_v: list[float] = []
        rec_vi: list[float] = []
        rec_u: list[float] = []
        next_ctrl, next_log, ci = first_ctrl, first_log, 0
        for k in range(k0, k1):
            if k == next_ctrl:
                # the signals are logged at the log instants of this control period
                u = control(k, ci, ref_rows[ci], next_log < k + N)
                ci += 1
                next_ctrl += N
                rec_u.extend(u)
            if k == next_log:
                before = (k * h, q[:], v[:], cur[:], u)
                plant_step(u)
                rows.append((*before, V[:], tau[:], self.signals))
                next_log += D
            else:
                plant_step(u)
            rec_v.extend(v)
            rec_vi.extend(V)
            rec_vi.extend(mean)
        self.u = u
        # ---- check the chunk, then fold it into the metrics
        vs = _floats(rec_v).reshape(B, n)
        vi = _floats(rec_vi).reshape(B, 2, n)
        Vs, cs = vi[:, 0], vi[:, 1]
        us = _floats(rec_u).reshape(-1, n)
        bad = _first_bad(vs, cs, Vs, us, ctrl_idx, self.settings.max_speed)
        if bad is not None:
            self.fail(k0, tab, vs, Vs, cs, us, ctrl_idx, bad)
        self.acc.add_errors(tab[1:, 0] - vs)
        self.acc.add_commands(us)
        self.acc.add_steps(Vs, cs)
        self.compact()

    def fail(
        self,
        k0: int,
        tab: np.ndarray,
        vs: np.ndarray,
        Vs: np.ndarray,
        cs: np.ndarray,
        us: np.ndarray,
        ctrl_idx: np.ndarray,
        bad: tuple[int, int, int, str, float],
    ) -> None:
        """Keep what was good in the chunk and raise SimulationDivergedError."""
        m, instant, j, quantity, value = bad  # m: steps of this chunk that were fine
        h, max_speed = self.settings.step, self.settings.max_speed
        self.acc.add_errors(tab[1 : m + 1, 0] - vs[:m])
        self.acc.add_commands(us[: int(np.searchsorted(ctrl_idx, m, side="left"))])
        self.acc.add_steps(Vs[:m], cs[:m])
        t_bad = (k0 + instant) * h
        self.rows[:] = [r for r in self.rows if r[0] < t_bad - 0.5 * h]
        result = self.result(completed=False)
        joint_name = self.plant.robot.joint_names[j]
        raise SimulationDivergedError(
            f"the simulation diverged at t = {t_bad:.6g} s: {quantity} of joint {j} "
            f"({joint_name}) is {value:.6g}"
            + (f" (limit {max_speed:g} rad/s)" if quantity == "velocity" else "")
            + f"; {len(result.log)} log rows up to there are in error.result",
            time=t_bad,
            joint=j,
            joint_name=joint_name,
            quantity=quantity,
            value=value,
            result=result,
        )

    def final_row(self) -> None:
        """The log row at t = T, when T is a log instant (the command there is not applied)."""
        s = self.settings
        K, N, D, h = s.n_steps, s.control_every, s.log_every, s.step
        if K % D:
            return
        plant = self.plant
        tab = self.reference.table(np.array([K * h]), psi0=self.psi_last)
        if K % N == 0:
            if self.sensing.noisy:
                self.noise = noise_samples(self.sensing, self.rng, 1, self.n).tolist()
            self.u = self.control(K, 0, tab[0].reshape(-1).tolist(), True)
        V_end, tau_end = plant.outputs(self.u)
        self.rows.append(
            (K * h, plant.q[:], plant.v[:], plant.i[:], self.u, V_end, tau_end, self.signals)
        )
        self.row_ref.append(tab)


def _floats(values: list[float]) -> np.ndarray:
    """A list of floats as a (read-only) float64 array: packing them with struct is about
    three times faster than np.fromiter or np.array on lists of thousands of floats."""
    return np.frombuffer(struct.pack(f"{len(values)}d", *values), np.float64)


def _first_bad(
    vs: np.ndarray,
    cs: np.ndarray,
    Vs: np.ndarray,
    us: np.ndarray,
    ctrl_idx: np.ndarray,
    max_speed: float,
) -> tuple[int, int, int, str, float] | None:
    """The first bad record of a chunk, or None.

    Returns (good steps m, offset of the bad instant in steps, joint, quantity, value). A bad
    command is reported at the instant it was issued; a bad state after the step that made it.
    """
    ok_v = np.abs(vs) <= max_speed  # False for NaN too
    ok_c = np.isfinite(cs) & np.isfinite(Vs)
    ok_u = np.isfinite(us)
    if ok_v.all() and ok_c.all() and ok_u.all():
        return None
    found = []  # (instant, priority, m, joint, quantity, value)
    if not ok_u.all():
        r, j = np.argwhere(~ok_u)[0]
        c = int(ctrl_idx[r])
        found.append((c, 0, c, int(j), "command", float(us[r, j])))
    for prio, (name, ok, arr) in enumerate((("current", ok_c, cs), ("velocity", ok_v, vs)), 1):
        if not ok.all():
            r, j = np.argwhere(~ok)[0]
            value = (
                float(arr[r, j]) if name == "velocity" or np.isfinite(cs[r, j]) else float(cs[r, j])
            )
            found.append((int(r) + 1, prio, int(r), int(j), name, value))
    instant, _, m, j, name, value = min(found)
    return m, instant, j, name, value


class _LogPart:
    """Log rows of one chunk as arrays: t (m,), the per-joint fields and signals (m, n)."""

    def __init__(
        self, t: np.ndarray, fields: dict[str, np.ndarray], signals: dict[str, np.ndarray]
    ):
        self.t, self.fields, self.signals = t, fields, signals

    @classmethod
    def of(cls, rows: list[tuple[Any, ...]], n: int) -> _LogPart:
        m = len(rows)

        def col(k: int) -> np.ndarray:
            return np.array([r[k] for r in rows], dtype=np.float64).reshape(m, n)

        # row: (t, q, q̇, i, command, V, τ, the controller's signals)
        names = ("q", "v", "current", "command", "voltage", "torque")
        fields = {name: col(k) for k, name in enumerate(names, start=1)}
        t = np.array([r[0] for r in rows], dtype=np.float64)
        return cls(t, fields, _log_signals([r[7] for r in rows], n))


def _log_signals(dicts: list[dict[str, Any]], n: int) -> dict[str, np.ndarray]:
    """The controller's signals at the log rows as (m, n) arrays; only per-joint signals
    (n values) are kept, NaN where a row lacks one."""
    m = len(dicts)
    nan = np.full(n, np.nan)

    def per_joint(x: Any) -> np.ndarray:
        arr = np.asarray(x, dtype=np.float64).reshape(-1)
        return arr if arr.shape == (n,) else nan

    names: list[str] = []
    for d in dicts:
        names.extend(k for k in d if k not in names)
    out = {k: np.array([per_joint(d.get(k, nan)) for d in dicts]).reshape(m, n) for k in names}
    return {k: a for k, a in out.items() if not np.all(np.isnan(a))}


def _build_log(
    parts: list[_LogPart],
    row_ref: list[np.ndarray],
    plant: Plant,
    controller: Controller,
    settings: SimulationSettings,
    sensing: Sensing,
    q0: np.ndarray,
) -> SimulationLog:
    n = plant.n
    m = sum(len(p.t) for p in parts)
    refs = np.concatenate(row_ref, axis=0)[:m] if row_ref else np.zeros((0, 3, n))
    names = ("q", "v", "current", "command", "voltage", "torque")
    if parts:
        t = np.concatenate([p.t for p in parts])
        f = {k: np.concatenate([p.fields[k] for p in parts]) for k in names}
    else:
        t, f = np.zeros(0), {k: np.zeros((0, n)) for k in names}
    # a signal missing from some chunks (a user controller's signals() may vary) is NaN there
    signal_names: list[str] = []
    for p in parts:
        signal_names.extend(k for k in p.signals if k not in signal_names)
    signals = {
        k: np.concatenate([p.signals.get(k, np.full((len(p.t), n), np.nan)) for p in parts])
        for k in signal_names
    }
    fields = {**f, "q_ref": q0[None, :] + refs[:, 2], "v_ref": refs[:, 0]}
    fields["error"] = refs[:, 0] - f["v"]
    perturbation = plant.robot.perturbation
    return SimulationLog(
        t=t,
        **{k: fields[k] for k in LOG_FIELDS},
        signals=signals,
        joint_names=plant.robot.joint_names,
        robot_name=plant.robot.name,
        metadata={
            "settings": settings.as_dict(),
            "sensing": sensing.as_dict(),
            "controller": controller.describe(),
            "drive": plant.drive.kind,
            "voltage_limit": plant.drive.voltage_limit,
            "motor": plant.motor_parameters.as_dict() if plant.drive.uses_motor else None,
            "perturbation": None if perturbation is None else perturbation.as_dict(),
        },
    )


__all__ = ["simulate", "step_function"]
