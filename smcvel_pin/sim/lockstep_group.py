"""The group of :func:`~smcvel_pin.sim.lockstep.simulate_lockstep`: runs stepped together
on (N, n) arrays, row r for run r, and each run's share of the Python loop's code (its
metrics, checks, failure paths and log: :class:`~smcvel_pin.sim.loop._Run`).

The plant, drive, motors and sensors are written here on arrays, in the same order of
operations as :class:`~smcvel_pin.sim.plant.Plant` and :class:`~smcvel_pin.sim.sensing.Sensor`
(``tests/sim/test_lockstep.py`` compares every run with :func:`~smcvel_pin.sim.simulate`).
"""

from __future__ import annotations

import gc
import time
from collections import deque
from typing import Any

import numpy as np
import pinocchio as pin

from ..control.base import Controller
from ..control.lockstep import LOCKSTEP_LAWS
from ..exceptions import SimulationStoppedError
from .log import SimulationResult
from .loop import _Run, start
from .plant import Plant
from .references import Reference
from .sensing import Sensing, noise_samples
from .settings import SimulationSettings

Outcome = SimulationResult | SimulationStoppedError

#: The outcome of a run whose group could not go on together (its reference failed).
_FALLBACK: Any = object()


class _Member(_Run):
    """One run of a group: its metrics, log rows and failure paths are those of the Python
    loop (:class:`~smcvel_pin.sim.loop._Run`); the group steps its plant."""

    backend = "lockstep"
    #: the run's share of its group's time [s]
    wall = 0.0

    @classmethod
    def started(
        cls,
        plant: Plant,
        controller: Controller,
        reference: Reference,
        settings: SimulationSettings,
        sensing: Sensing,
        chunk: int,
        q0: Any,
        v0: Any,
    ) -> _Member:
        q_init = start(plant, controller, reference, settings, sensing, chunk, q0, v0)
        return cls(plant, controller, reference, settings, q_init, int(chunk), sensing)

    def result(self, completed: bool) -> SimulationResult:
        res = super().result(completed)
        res.wall_time = self.wall
        return res


class _Group:
    """Runs stepped together: the plant, drive, motors and sensors of
    :class:`~smcvel_pin.sim.plant.Plant` and :class:`~smcvel_pin.sim.sensing.Sensor`, on
    (N, n) arrays (row r: run r)."""

    def __init__(self, members: list[_Member]) -> None:
        self.members = members
        first = members[0]
        self.settings, self.sensing, self.n = first.settings, first.sensing, first.n
        self.reference = first.reference
        plants = [m.plant for m in members]
        self.Q = np.array([p.q for p in plants])
        self.V = np.array([p.v for p in plants])
        self.I = np.array([p.i for p in plants])
        self.VOLT = np.zeros_like(self.Q)
        self.MEAN = np.zeros_like(self.Q)
        self.TAU = np.zeros_like(self.Q)
        self.U = np.zeros_like(self.Q)  # the command held (none before the first step)
        self.motor = plants[0].motor is not None
        k, b, fc = (np.array([[c[x] for c in p._torque_coeffs] for p in plants]) for x in range(3))
        self.k, self.b, self.fc = k, b, fc
        self.limit = None
        if self.motor:
            self.a_u = np.array([[c[0] for c in p._drive_coeffs] for p in plants])
            self.b_v = np.array([[c[1] for c in p._drive_coeffs] for p in plants])
            if plants[0]._limit is not None:
                self.limit = np.array([[p._limit] for p in plants])
            ex = np.array([p._exact for p in plants])
            self.kb, self.inv_r, self.decay, self.mean_f = (ex[:, :, x] for x in range(4))
        self.models = [p._model for p in plants]
        self.datas = [p._data for p in plants]
        self.ACC = np.zeros_like(self.Q)
        self._rows_for_aba()
        self.law = LOCKSTEP_LAWS[type(first.controller)]([m.controller for m in members])
        self.signals: dict[str, np.ndarray] = {}
        s = self.sensing
        self.ideal = s.ideal
        self.period = first.settings.control_every * first.settings.step
        self.r = None
        if s.encoder_resolution is not None:
            self.r = np.array([[m.sensing.encoder_resolution] for m in members])
        if not self.ideal:
            self.q_prev = self._quantize(self.Q)
            v_first = np.zeros_like(self.V) if s.velocity == "difference" else self.V.copy()
            self.queue: deque[tuple[np.ndarray, np.ndarray]] = deque(
                [(self.q_prev, v_first)] * s.delay
            )
        self.noise: np.ndarray | None = None

    # ------------------------------------------------------------------ the run
    def run(self) -> list[Outcome]:
        """Step every run to the end or to its failure; their outcomes, in order."""
        outcomes: list[Outcome | None] = [None] * len(self.members)
        self.alive = np.arange(len(self.members))
        gc_was_enabled = gc.isenabled()
        gc.disable()
        try:
            K = self.settings.n_steps
            k0 = 0
            while k0 < K and len(self.alive):
                k1 = min(K, k0 + self.members[0].chunk)
                if not self._chunk(k0, k1, outcomes):
                    break
                k0 = k1
            else:
                if len(self.alive) and self._final_row(outcomes):
                    for r in self.alive.tolist():
                        outcomes[r] = self._end(r, None)
        finally:
            if gc_was_enabled:
                gc.enable()
        return outcomes  # type: ignore[return-value]

    def _end(self, r: int, error: SimulationStoppedError | None) -> Outcome:
        """Run r's outcome; its plant's and controller's state written back."""
        row = int(np.searchsorted(self.alive, r))
        m = self.members[r]
        self._sync(row, m)
        m.controller.record = False
        if error is None:
            return m.result(completed=True)
        # kept as a record: its traceback would keep the chunk's frame, and so every record
        # array of the group, alive until the group ends (a few MB a stopped run)
        return error.with_traceback(None)

    def _sync(self, row: int, m: _Member) -> None:
        p = m.plant
        p._set_state(self.Q[row].tolist(), self.V[row].tolist())
        p.i[:] = self.I[row].tolist()
        p.voltage[:] = self.VOLT[row].tolist()
        p.mean_current[:] = self.MEAN[row].tolist()
        p.torque[:] = self.TAU[row].tolist()
        self.law.sync(row, m.controller)
        if hasattr(m.controller, "_signals"):  # what its signals() gives after simulate
            m.controller._signals = {k: v[row].tolist() for k, v in self.signals.items()}

    def _table(self, k0: int, k1: int, outcomes: list[Outcome | None]) -> np.ndarray | None:
        """The reference's table for steps k0 .. k1; None when it failed, every live run's
        outcome then marked to run alone (the Python loop reports where it fails)."""
        n, h = self.n, self.settings.step
        times = np.arange(k0, k1 + 1) * h
        psi0 = self.members[int(self.alive[0])].psi_last  # None before the first chunk
        try:
            tab = np.asarray(self.reference.table(times, psi0=psi0), dtype=np.float64)
            if tab.shape == (len(times), 3, n) and np.isfinite(tab).all():
                return tab
        except Exception:
            pass
        for r in self.alive.tolist():
            outcomes[r] = _FALLBACK
        return None

    def _chunk(self, k0: int, k1: int, outcomes: list[Outcome | None]) -> bool:
        """Steps k0 .. k1-1 of every live run, then each run's checks and metrics."""
        t_start = time.perf_counter()
        s = self.settings
        h, N, D, n = s.step, s.control_every, s.log_every, self.n
        B = k1 - k0
        tab = self._table(k0, k1, outcomes)
        if tab is None:
            return False
        live = [self.members[r] for r in self.alive.tolist()]
        first_ctrl = -(-k0 // N) * N
        ctrl_idx = np.arange(first_ctrl - k0, B, N)
        refs = tab[ctrl_idx]  # (C, 3, n)
        first_log = -(-k0 // D) * D
        log_tab = tab[np.arange(first_log - k0, B, D)]
        for m in live:
            m.psi_last = tab[-1, 2]
            m.row_ref.append(log_tab)
        if self.sensing.noisy:
            self.noise = np.stack([noise_samples(m.sensing, m.rng, len(ctrl_idx), n) for m in live])
        R = len(live)
        rec_v, rec_V = np.empty((R, B, n)), np.empty((R, B, n))
        rec_c, rec_q = np.empty((R, B, n)), np.empty((R, B, n))
        rec_u = np.empty((R, len(ctrl_idx), n))
        rows: list[tuple[Any, ...]] = []
        next_ctrl, next_log, ci = first_ctrl, first_log, 0
        for k in range(k0, k1):
            if k == next_ctrl:
                self.U = self._control(refs[ci], ci, next_log < k + N)
                rec_u[:, ci] = self.U
                ci += 1
                next_ctrl += N
            if k == next_log:
                before = (k * h, self.Q.copy(), self.V.copy(), self.I.copy(), self.U)
                self._step(self.U)
                rows.append((*before, self.VOLT.copy(), self.TAU.copy(), self.signals))
                next_log += D
            else:
                self._step(self.U)
            j = k - k0
            rec_v[:, j], rec_V[:, j] = self.V, self.VOLT
            rec_c[:, j], rec_q[:, j] = self.MEAN, self.Q
        share = (time.perf_counter() - t_start) / R
        dead = []
        for row, (r, m) in enumerate(zip(self.alive.tolist(), live, strict=True)):
            m.rows.extend(_member_row(x, row) for x in rows)
            m.u = self.U[row].tolist()
            m.wall += share
            try:
                m.fold(
                    k0, tab, rec_v[row], rec_V[row], rec_c[row], rec_q[row], rec_u[row], ctrl_idx
                )
            except SimulationStoppedError as exc:
                outcomes[r] = self._end(r, exc)
                dead.append(row)
        if dead:
            self._keep(np.setdiff1d(np.arange(R), dead))
        return True

    def _final_row(self, outcomes: list[Outcome | None]) -> bool:
        """The log row at t = T of every live run (as the Python loop's ``final_row``)."""
        s = self.settings
        K, N, D, h = s.n_steps, s.control_every, s.log_every, s.step
        if K % D:
            return True
        tab = self._table(K, K, outcomes)
        if tab is None:
            return False
        live = [self.members[r] for r in self.alive.tolist()]
        if K % N == 0:
            if self.sensing.noisy:
                self.noise = np.stack([noise_samples(m.sensing, m.rng, 1, self.n) for m in live])
            self.U = self._control(tab[0], 0, True)
        for row, m in enumerate(live):
            self._sync(row, m)
            u = self.U[row].tolist()
            V_end, tau_end = m.plant.outputs(u)
            p = m.plant
            signals = {k: v[row].copy() for k, v in self.signals.items()}
            m.rows.append((K * h, p.q[:], p.v[:], p.i[:], u, V_end, tau_end, signals))
            m.row_ref.append(tab)
            m.u = u
        return True

    def _keep(self, rows: np.ndarray) -> None:
        """Go on with these rows only (the others stopped)."""
        self.alive = self.alive[rows]
        names = ["Q", "V", "I", "VOLT", "MEAN", "TAU", "U", "k", "b", "fc"]
        if self.motor:
            names += ["a_u", "b_v", "kb", "inv_r", "decay", "mean_f"]
        if self.limit is not None:
            names.append("limit")
        if self.r is not None:
            names.append("r")
        if not self.ideal:
            names.append("q_prev")
            self.queue = deque((q[rows], v[rows]) for q, v in self.queue)
        for name in names:
            setattr(self, name, getattr(self, name)[rows])
        self.signals = {k: v[rows] for k, v in self.signals.items()}
        self.models = [self.models[i] for i in rows]
        self.datas = [self.datas[i] for i in rows]
        self.ACC = self.ACC[rows]
        self._rows_for_aba()
        self.law.keep(rows)

    def _rows_for_aba(self) -> None:
        """Each run's model, data and views of its rows of Q, V, TAU (updated in place)."""
        self.aba_rows = list(zip(self.models, self.datas, self.Q, self.V, self.TAU, strict=True))

    # ------------------------------------------------------------------ one step
    def _quantize(self, q: np.ndarray) -> np.ndarray:
        return q.copy() if self.r is None else self.r * np.rint(q / self.r)

    def _control(self, ref: np.ndarray, ci: int, record: bool) -> np.ndarray:
        """The controllers' commands from the measurements (Sensor.measure on arrays)."""
        q, v = self.Q, self.V
        if not self.ideal:
            n, noise = self.n, self.noise
            if noise is not None:
                q = q + noise[:, ci, :n]
            qm = self._quantize(q)
            if self.sensing.velocity == "difference":
                vm = (qm - self.q_prev) / self.period
            else:
                vm = v.copy() if noise is None else v + noise[:, ci, n:]
            self.q_prev = qm
            if self.queue:
                self.queue.append((qm, vm))
                qm, vm = self.queue.popleft()
            q, v = qm, vm
        u = self.law.step(q, v, ref, record)
        if record:
            self.signals = self.law.signals()
        return u

    def _step(self, u: np.ndarray) -> None:
        """Plant._euler_motor / _euler_ideal on arrays."""
        V = self.V
        if self.motor:
            volt = self.a_u * u + self.b_v * V
            if self.limit is not None:
                volt = np.minimum(np.maximum(volt, -self.limit), self.limit)
            i_inf = (volt - self.kb * V) * self.inv_r
            d = self.I - i_inf
            self.I = i_inf + d * self.decay
            self.MEAN = i_inf + d * self.mean_f
            self.VOLT = volt
            x = self.MEAN
        else:
            x = u
        np.subtract(self.k * x - self.b * V, self.fc * np.sign(V), out=self.TAU)
        aba, acc = pin.aba, self.ACC
        for r, (m, d, q, v, t) in enumerate(self.aba_rows):  # the rows of Q, V, TAU
            acc[r] = aba(m, d, q, v, t)
        h = self.settings.step
        np.add(V, h * acc, out=V)  # semi-implicit Euler, in place: aba_rows view Q, V
        np.add(self.Q, h * V, out=self.Q)


def _member_row(row: tuple[Any, ...], r: int) -> tuple[Any, ...]:
    """A group's log row as run r's (the Python loop's row: lists, its signals)."""
    t, q, v, i, u, volt, tau, signals = row
    return (
        t,
        q[r].tolist(),
        v[r].tolist(),
        i[r].tolist(),
        u[r].tolist(),
        volt[r].tolist(),
        tau[r].tolist(),
        {k: x[r].copy() for k, x in signals.items()},
    )


__all__: list[str] = []
