"""The fixed-step closed loop, and its log and result.

One run goes, every integration step h (default 1e-5 s, the paper's):

    reference → controller (nominal model) → drive → motor → true plant (ABA) → state → ...

The controller runs every control period Tc = N·h (default N = 1) and its command is held
in between (zero-order hold). The plant is advanced by semi-implicit Euler (default) or
RK4 (see :mod:`smcvel_pin.plant`). The run starts at rest unless told otherwise.

Metrics (:mod:`smcvel_pin.metrics`) are accumulated from every step; the log keeps rows
at ``log_rate`` (default 1 kHz), so a 4 s trip at 100 kHz stays small. A run that
diverges (a non-finite state, a speed beyond ``max_speed``) stops with
:class:`~smcvel_pin.exceptions.SimulationDivergedError`, which says when and at which
joint and carries the result recorded up to there.

Speed: the loop works on Python floats (see :mod:`smcvel_pin.plant`); per-step records
go into flat lists that are turned into arrays, checked and folded into the metrics once
per chunk of steps (4096 by default), and the chunk's log rows become arrays too, so
memory grows with the log's arrays only. The chunk size changes nothing in the results.
"""

from __future__ import annotations

import gc
import json
import math
import struct
import time
from collections.abc import Callable
from dataclasses import asdict, dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from . import _validation as val
from ._io import atomic_open
from .controllers.base import Controller, KernelController
from .exceptions import DimensionError, LogFormatError, SimulationDivergedError
from .metrics import MetricAccumulator, Metrics
from .plant import INTEGRATORS, Plant
from .references import Reference, ReferenceSample

#: Per-joint arrays of a :class:`SimulationLog`, in file order.
LOG_FIELDS = (
    "q",
    "v",
    "q_ref",
    "v_ref",
    "error",
    "command",
    "voltage",
    "current",
    "torque",
)


def _multiple(value: float, step: float, name: str) -> int:
    """value / step as an integer, or a clear error."""
    ratio = value / step
    k = round(ratio)
    if k < 1 or abs(ratio - k) > 1e-6 * max(1.0, ratio):
        raise val.InvalidInputError(
            f"{name} = {value:g} s is not allowed: it must be a whole multiple of the "
            f"step h = {step:g} s"
        )
    return int(k)


@dataclass(frozen=True)
class SimulationSettings:
    """How to run the closed loop.

    Attributes:
        step: integration step h in [s] (> 0).
        duration: trip time T in [s], a multiple of h.
        controller_period: control period Tc in [s], a multiple of h; None means h.
        integrator: "euler" (semi-implicit) or "rk4".
        log_rate: rows per second in the log [Hz]; 1/log_rate must be a multiple of h.
        max_speed: a joint speed beyond this [rad/s] counts as divergence.
    """

    step: float = 1e-5
    duration: float = 4.0
    controller_period: float | None = None
    integrator: str = "euler"
    log_rate: float = 1000.0
    max_speed: float = 1e4

    def __post_init__(self) -> None:
        h = val.scalar(self.step, "step", minimum=0.0, strict=True, unit="s")
        object.__setattr__(self, "step", h)
        T = val.scalar(self.duration, "duration", minimum=0.0, strict=True, unit="s")
        object.__setattr__(self, "duration", T)
        _multiple(T, h, "duration")
        if self.controller_period is not None:
            tc = val.scalar(self.controller_period, "controller_period", minimum=0.0, strict=True)
            object.__setattr__(self, "controller_period", tc)
            _multiple(tc, h, "controller_period")
        val.choice(self.integrator, "integrator", INTEGRATORS)
        rate = val.scalar(self.log_rate, "log_rate", minimum=0.0, strict=True, unit="Hz")
        object.__setattr__(self, "log_rate", rate)
        if 1.0 / rate < h * (1 - 1e-9):
            raise val.InvalidInputError(
                f"log_rate = {rate:g} Hz is not allowed: at most 1/h = {1.0 / h:g} Hz"
            )
        _multiple(1.0 / rate, h, "the log period 1/log_rate")
        ms = val.scalar(self.max_speed, "max_speed", minimum=0.0, strict=True, unit="rad/s")
        object.__setattr__(self, "max_speed", ms)

    @property
    def n_steps(self) -> int:
        """Integration steps in the trip, K = T / h."""
        return _multiple(self.duration, self.step, "duration")

    @property
    def control_every(self) -> int:
        """N = Tc / h."""
        if self.controller_period is None:
            return 1
        return _multiple(self.controller_period, self.step, "controller_period")

    @property
    def log_every(self) -> int:
        """D = (1 / log_rate) / h."""
        return _multiple(1.0 / self.log_rate, self.step, "the log period 1/log_rate")

    def as_dict(self) -> dict[str, Any]:
        d = asdict(self)
        d["controller_period"] = self.control_every * self.step
        return d


@dataclass
class SimulationLog:
    """Decimated record of a run: arrays of shape (K,) for ``t``, (K, n) for the rest.

    Attributes:
        t: time [s].
        q, v: joint positions [rad] and velocities [rad/s].
        q_ref: the reference motion q(0) + ψ_d [rad]; v_ref: q̇_d [rad/s].
        error: q̃̇ = q̇_d − q̇ [rad/s].
        command: the controller's output, held [N·m or V].
        voltage: armature voltage [V]; current: armature current [A];
        torque: joint torque from the motors (or the ideal drive) [N·m].
        signals: the controller's internal signals by name, (K, n) each.
        joint_names, robot_name: what the columns are.
        metadata: settings and descriptions (JSON-friendly).
    """

    t: np.ndarray
    q: np.ndarray
    v: np.ndarray
    q_ref: np.ndarray
    v_ref: np.ndarray
    error: np.ndarray
    command: np.ndarray
    voltage: np.ndarray
    current: np.ndarray
    torque: np.ndarray
    signals: dict[str, np.ndarray] = field(default_factory=dict)
    joint_names: tuple[str, ...] = ()
    robot_name: str = ""
    metadata: dict[str, Any] = field(default_factory=dict)

    def __len__(self) -> int:
        return int(self.t.shape[0])

    @property
    def nv(self) -> int:
        return int(self.q.shape[1])

    # ------------------------------------------------------------------ files
    def save(self, path: str | Path) -> Path:
        """Write to ``.npz`` or ``.csv`` (by suffix), atomically."""
        path = Path(path)
        if path.suffix == ".npz":
            return self.save_npz(path)
        if path.suffix == ".csv":
            return self.save_csv(path)
        raise val.InvalidInputError(f"log file {str(path)!r}: use a .npz or .csv suffix")

    def save_npz(self, path: str | Path) -> Path:
        """Compressed NumPy archive with every array and the metadata (JSON)."""
        arrays: dict[str, Any] = {"t": self.t}
        arrays.update({name: getattr(self, name) for name in LOG_FIELDS})
        arrays.update({f"signal__{k}": v for k, v in self.signals.items()})
        header = {
            "format": "smcvel-pin log 1",
            "joint_names": list(self.joint_names),
            "robot_name": self.robot_name,
            "metadata": self.metadata,
        }
        arrays["header"] = np.array(json.dumps(header))
        with atomic_open(path, "wb") as f:
            np.savez_compressed(f, **arrays)
        return Path(path)

    def columns(self) -> list[str]:
        """CSV column names: ``t``, then ``<field>[<joint>]`` per joint."""
        names = list(self.joint_names) or [str(j) for j in range(self.nv)]
        cols = ["t"]
        for f in (*LOG_FIELDS, *(f"signal__{k}" for k in self.signals)):
            cols.extend(f"{f}[{j}]" for j in names)
        return cols

    def save_csv(self, path: str | Path) -> Path:
        """One row per logged instant; the first line (``# {...}``) holds the metadata."""
        data = [self.t[:, None]]
        data.extend(getattr(self, f) for f in LOG_FIELDS)
        data.extend(self.signals.values())
        table = np.hstack(data)
        header = {
            "format": "smcvel-pin log 1",
            "joint_names": list(self.joint_names),
            "robot_name": self.robot_name,
            "metadata": self.metadata,
        }

        def write(f: Any) -> None:
            f.write("# " + json.dumps(header) + "\n")
            f.write(",".join(self.columns()) + "\n")
            np.savetxt(f, table, delimiter=",", fmt="%.17g")

        with atomic_open(path, "w") as f:
            write(f)
        return Path(path)

    @classmethod
    def load(cls, path: str | Path) -> SimulationLog:
        """Read a log written by :meth:`save` (``.npz`` or ``.csv``)."""
        path = Path(path)
        if not path.is_file():
            raise LogFormatError(f"log file {str(path)!r} does not exist")
        try:
            if path.suffix == ".npz":
                return cls._load_npz(path)
            if path.suffix == ".csv":
                return cls._load_csv(path)
        except (KeyError, ValueError, json.JSONDecodeError, OSError) as exc:
            raise LogFormatError(f"log file {str(path)!r} could not be read: {exc}") from exc
        raise LogFormatError(f"log file {str(path)!r}: expected a .npz or .csv suffix")

    @classmethod
    def _load_npz(cls, path: Path) -> SimulationLog:
        with np.load(path, allow_pickle=False) as z:
            header = json.loads(str(z["header"]))
            signals = {k[len("signal__") :]: z[k] for k in z.files if k.startswith("signal__")}
            return cls(
                t=z["t"],
                **{f: z[f] for f in LOG_FIELDS},
                signals=signals,
                joint_names=tuple(header["joint_names"]),
                robot_name=header["robot_name"],
                metadata=header["metadata"],
            )

    @classmethod
    def _load_csv(cls, path: Path) -> SimulationLog:
        with open(path, encoding="utf-8") as f:
            first = f.readline()
            if not first.startswith("# "):
                raise ValueError("missing the '# {...}' header line")
            header = json.loads(first[2:])
            cols = f.readline().strip().split(",")
            table = np.loadtxt(f, delimiter=",", ndmin=2)
        n = len(header["joint_names"])
        if table.shape[1] != len(cols) or (len(cols) - 1) % n:
            raise ValueError(f"{table.shape[1]} columns for {len(cols)} names")
        groups = [cols[1 + k * n].split("[", 1)[0] for k in range((len(cols) - 1) // n)]
        arrays = {g: table[:, 1 + k * n : 1 + (k + 1) * n] for k, g in enumerate(groups)}
        signals = {g[len("signal__") :]: a for g, a in arrays.items() if g.startswith("signal__")}
        return cls(
            t=table[:, 0],
            **{f: arrays[f] for f in LOG_FIELDS},
            signals=signals,
            joint_names=tuple(header["joint_names"]),
            robot_name=header["robot_name"],
            metadata=header["metadata"],
        )


@dataclass
class SimulationResult:
    """What a run gives back.

    Attributes:
        log: the decimated log.
        metrics: figures accumulated at every step.
        settings: the settings used.
        wall_time: seconds of computer time the loop took.
        completed: False when the run stopped early (divergence).
    """

    log: SimulationLog
    metrics: Metrics
    settings: SimulationSettings
    wall_time: float
    completed: bool = True

    @property
    def real_time_factor(self) -> float:
        """Simulated seconds per second of computer time."""
        return self.metrics.duration / self.wall_time if self.wall_time > 0 else math.inf


ProgressCallback = Callable[[float], None]


def _kernel_of(controller: Controller, n: int) -> Callable[..., list[float]]:
    """The per-step function the loop calls: the fast kernel, or a numpy adapter."""
    if isinstance(controller, KernelController):
        return controller._step_function()
    name = type(controller).__name__

    def adapter(
        t: float, q: list[float], v: list[float], qa: np.ndarray, va: np.ndarray, ref: list[float]
    ) -> list[float]:
        r = np.array(ref)
        sample = ReferenceSample(r[:n], r[n : 2 * n], r[2 * n :])
        out = np.asarray(controller.compute(t, np.array(q), np.array(v), sample), dtype=np.float64)
        if out.shape != (n,):
            raise DimensionError(f"{name}.compute returned shape {out.shape}, expected ({n},)")
        result: list[float] = out.tolist()
        return result

    return adapter


def simulate(
    plant: Plant,
    controller: Controller,
    reference: Reference,
    settings: SimulationSettings | None = None,
    *,
    q0: Any = None,
    v0: Any = None,
    progress: ProgressCallback | None = None,
    chunk: int = 4096,
) -> SimulationResult:
    """Run the closed loop from t = 0 and return its log and metrics.

    Args:
        plant: the true plant (its state is reset to (q0, v0) and zero current).
        controller: any :class:`~smcvel_pin.controllers.Controller`.
        reference: the velocity reference (its nv must match).
        settings: step, duration, controller period, integrator, log rate.
        q0, v0: initial state [rad], [rad/s]; default: zeros (at rest, q = 0).
        progress: called with the fraction done, about once per chunk.
        chunk: steps per chunk (records are checked and folded into metrics per chunk).

    Raises:
        SimulationDivergedError: a state went non-finite or a speed exceeded
            ``settings.max_speed``; ``error.result`` holds what was recorded until then.
    """
    settings = settings if settings is not None else SimulationSettings()
    if isinstance(chunk, bool) or not isinstance(chunk, int | np.integer) or chunk < 1:
        raise val.InvalidInputError(f"chunk = {chunk!r} is not allowed: it must be an integer >= 1")
    n = plant.n
    for what, size in (("controller", controller.nv), ("reference", reference.nv)):
        if size != n:
            raise DimensionError(f"the {what} has nv = {size}, the plant has nv = {n}")
    h = settings.step
    K, N = settings.n_steps, settings.control_every
    q_init = val.vector(np.zeros(n) if q0 is None else q0, n, "q0", f"the plant has nv = {n}")
    v_init = val.vector(np.zeros(n) if v0 is None else v0, n, "v0", f"the plant has nv = {n}")
    plant.reset(q_init, v_init)
    plant.configure(h, settings.integrator)
    controller.reset(0.0, q_init, v_init, N * h)
    run = _Run(plant, controller, reference, settings, q_init, chunk)
    # The loop allocates many short-lived lists and makes no reference cycles: the cyclic
    # garbage collector would only spend time scanning them (about 7 % of a 4 s trip).
    gc_was_enabled = gc.isenabled()
    gc.disable()
    try:
        k0 = 0
        while k0 < K:
            k1 = min(K, k0 + run.chunk)
            run.chunk_steps(k0, k1)
            k0 = k1
            if progress is not None:
                progress(k0 / K)
        run.final_row()
    finally:
        if gc_was_enabled:
            gc.enable()
    return run.result(completed=True)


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
    ) -> None:
        n = plant.n
        self.plant, self.controller, self.reference = plant, controller, reference
        self.settings, self.q_init, self.n = settings, q_init, n
        self.chunk = int(chunk)
        self.kernel = _kernel_of(controller, n)
        self.acc = MetricAccumulator(n, settings.step)
        self.rows: list[tuple[Any, ...]] = []  # log rows of the current chunk (Python objects)
        self.parts: list[_LogPart] = []  # earlier chunks' rows, as arrays (8 bytes a value)
        self.row_ref: list[np.ndarray] = []  # (m, 3, n) reference rows of the logged instants
        self.u: list[float] = [0.0] * n
        self.psi_last: np.ndarray | None = None
        self.wall0 = time.perf_counter()
        self.acc.add_errors(reference.table(np.zeros(1))[:, 0] - np.array([plant.v]))
        # what a log row keeps of the controller: a cheap snapshot of the built-in ones
        # (their signals are computed for a chunk's rows at once), else signals()
        self.snapshot: Callable[[], Any] = (
            controller._snapshot if isinstance(controller, KernelController) else controller.signals
        )

    def compact(self) -> None:
        """Turn the current chunk's log rows into arrays (memory: a few times less)."""
        if self.rows:
            self.parts.append(_LogPart.of(self.rows, self.controller, self.n))
            self.rows = []

    def result(self, completed: bool) -> SimulationResult:
        self.compact()
        log = _build_log(
            self.parts, self.row_ref, self.plant, self.controller, self.settings, self.q_init
        )
        wall = time.perf_counter() - self.wall0
        return SimulationResult(log, self.acc.result(), self.settings, wall, completed)

    def chunk_steps(self, k0: int, k1: int) -> None:
        """Steps k0 .. k1-1: the hot loop, then checks and metrics for the chunk."""
        plant, kernel, n = self.plant, self.kernel, self.n
        h = self.settings.step
        N, D = self.settings.control_every, self.settings.log_every
        B = k1 - k0
        tab = self.reference.table(np.arange(k0, k1 + 1) * h, psi0=self.psi_last)
        self.psi_last = tab[-1, 2]
        first_ctrl = -(-k0 // N) * N
        ctrl_idx = np.arange(first_ctrl - k0, B, N)
        # one flat row [q̇_d, q̈_d, ψ_d] per control instant (fewer lists: cheaper)
        ref_rows = (tab[:B] if N == 1 else tab[ctrl_idx]).reshape(-1, 3 * n).tolist()
        first_log = -(-k0 // D) * D
        self.row_ref.append(tab[np.arange(first_log - k0, B, D)])
        step, qa, va = plant.step, plant.qa, plant.va
        vi_now = plant.voltage_current  # [V..., ī...], updated in place by each step
        rows = self.rows
        q, v, u = plant.q, plant.v, self.u
        rec_v: list[float] = []
        rec_vi: list[float] = []
        rec_u: list[float] = []

        snapshot = self.snapshot

        def logged_step(k: int, q: list[float], v: list[float], u: list[float]) -> None:
            q_before, v_before, i_before = q[:], v[:], plant.i[:]  # q, v change in place
            step(u)
            rows.append(
                (k * h, q_before, v_before, i_before, u, plant.voltage, plant.torque, snapshot())
            )

        next_log = first_log
        if N == 1:  # the common case, one controller call per step: no counter to test
            for k, r in zip(range(k0, k1), ref_rows):
                u = kernel(k * h, q, v, qa, va, r)
                rec_u.extend(u)
                if k == next_log:
                    logged_step(k, q, v, u)
                    next_log += D
                else:
                    step(u)
                rec_v.extend(v)
                rec_vi.extend(vi_now)
        else:
            next_ctrl, ci = first_ctrl, 0
            for k in range(k0, k1):
                if k == next_ctrl:
                    u = kernel(k * h, q, v, qa, va, ref_rows[ci])
                    ci += 1
                    next_ctrl += N
                    rec_u.extend(u)
                if k == next_log:
                    logged_step(k, q, v, u)
                    next_log += D
                else:
                    step(u)
                rec_v.extend(v)
                rec_vi.extend(vi_now)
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
            row = tab[0].reshape(-1).tolist()
            self.u = self.kernel(K * h, plant.q, plant.v, plant.qa, plant.va, row)
        V_end, tau_end = plant.outputs(self.u)
        self.rows.append(
            (K * h, plant.q[:], plant.v[:], plant.i[:], self.u, V_end, tau_end, self.snapshot())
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


@dataclass
class _LogPart:
    """Log rows of one chunk as arrays: t (m,), the per-joint fields and signals (m, n)."""

    t: np.ndarray
    fields: dict[str, np.ndarray]
    signals: dict[str, np.ndarray]

    @classmethod
    def of(cls, rows: list[tuple[Any, ...]], controller: Controller, n: int) -> _LogPart:
        m = len(rows)

        def col(k: int) -> np.ndarray:
            return np.array([r[k] for r in rows], dtype=np.float64).reshape(m, n)

        # row: (t, q, q̇, i, command, V, τ, controller snapshot)
        fields = {"q": col(1), "v": col(2), "current": col(3), "command": col(4)}
        fields.update(voltage=col(5), torque=col(6))
        t = np.array([r[0] for r in rows], dtype=np.float64)
        return cls(t, fields, _log_signals(controller, [r[7] for r in rows], n))


def _build_log(
    parts: list[_LogPart],
    row_ref: list[np.ndarray],
    plant: Plant,
    controller: Controller,
    settings: SimulationSettings,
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
    return SimulationLog(
        t=t,
        q=f["q"],
        v=f["v"],
        q_ref=q0[None, :] + refs[:, 2],
        v_ref=refs[:, 0],
        error=refs[:, 0] - f["v"],
        command=f["command"],
        voltage=f["voltage"],
        current=f["current"],
        torque=f["torque"],
        signals=signals,
        joint_names=plant.robot.joint_names,
        robot_name=plant.robot.name,
        metadata={
            "settings": settings.as_dict(),
            "controller": controller.describe(),
            "drive": plant.drive.kind,
            "voltage_limit": plant.drive.voltage_limit,
            "motor": plant.motor_parameters.as_dict() if plant.drive.uses_motor else None,
            "perturbation": _perturbation_dict(plant),
        },
    )


def _log_signals(controller: Controller, snaps: list[Any], n: int) -> dict[str, np.ndarray]:
    """The controller's signals at the log rows: from snapshots (built-in controllers), or
    from the dicts ``signals()`` returned; only per-joint signals (n values) are kept."""
    m = len(snaps)
    if not m:
        return {}
    if isinstance(controller, KernelController):
        return {k: np.asarray(a).reshape(m, n) for k, a in controller._signals_from(snaps).items()}
    nan = np.full(n, np.nan)

    def per_joint(x: Any) -> np.ndarray:
        arr = np.asarray(x, dtype=np.float64).reshape(-1)
        return arr if arr.shape == (n,) else nan

    names: list[str] = []
    for d in snaps:
        names.extend(k for k in d if k not in names)
    out = {k: np.array([per_joint(d.get(k, nan)) for d in snaps]).reshape(m, n) for k in names}
    return {k: a for k, a in out.items() if not np.all(np.isnan(a))}


def _perturbation_dict(plant: Plant) -> dict[str, Any] | None:
    p = plant.robot.perturbation
    if p is None:
        return None
    return {
        "inertia_scale": list(p.inertia_scale),
        "payload": p.payload,
        "armature": None if p.armature is None else list(p.armature),
    }
