"""The built-in laws on arrays of plants: what :func:`~smcvel_pin.sim.lockstep.simulate_lockstep`
steps, many runs at once.

The readable form of each law is its controller's ``step`` on Python floats
(:mod:`~smcvel_pin.control.inverse_dynamics`, :mod:`~smcvel_pin.control.sliding_mode`).
The forms here do the same arithmetic in the same order on (N, n) arrays, one row per
run, so that each row equals, bit for bit, what the readable form gives that run
(``tests/sim/test_lockstep.py`` checks every law, switching function and reading of β).
They read their coefficients from the controllers after ``reset``, so a gain is computed
in one place only. Eqs. (4) and (30) are one RNEA call per row, all rows in one
``pinocchio.rneaInParallel`` call when the runs share their nominal model.

A law has ``step(q, v, ref, record)`` → τ (N, n), ``signals()`` (the names the readable
form logs, each (N, n)), ``keep(rows)`` (drop the runs that stopped) and
``sync(row, controller)`` (write a run's integrators back into its controller).
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence
from typing import Any

import numpy as np
import pinocchio as pin

from .base import Controller
from .inverse_dynamics import InverseDynamicsVelocityController
from .sliding_mode import SlidingModeCompensatedController

#: φ(s; δ) on arrays, element for element what :mod:`~smcvel_pin.control.switching` gives
#: (numpy's tanh differs from math.tanh in the last bit: math's is applied per element).
_PHI: dict[str, Callable[[np.ndarray, np.ndarray], np.ndarray]] = {
    "eq56": lambda s, d: s / (np.abs(s) + d),
    "sat": lambda s, d: _clip_unit(s / d),
    "sign": lambda s, d: np.where(s > 0.0, 1.0, np.where(s < 0.0, -1.0, 0.0)),
    "tanh": lambda s, d: np.vectorize(math.tanh, otypes=[float])(s / d),
}


def _clip_unit(x: np.ndarray) -> np.ndarray:
    return np.where(x > 1.0, 1.0, np.where(x < -1.0, -1.0, x))


class BatchRnea:
    """τ = RNEA(q, q̇, a) row by row on each run's nominal model: one ``rneaInParallel``
    call when every run has the same model, else one ``rnea`` call per row."""

    def __init__(self, controllers: Sequence[Controller]) -> None:
        models = [c.robot.model for c in controllers]  # type: ignore[attr-defined]
        self.shared = all(m is models[0] for m in models)
        if self.shared:
            self.pool = pin.ModelPool(models[0], 1)
        else:
            self.models = models
            self.datas = [m.createData() for m in models]

    def __call__(self, q: np.ndarray, v: np.ndarray, a: np.ndarray) -> np.ndarray:
        if self.shared:
            tau = pin.rneaInParallel(1, self.pool, q.T, v.T, a.T)  # (n, N); (n,) for N = 1
            return np.reshape(tau, (q.shape[1], q.shape[0])).T
        return np.array(
            [
                pin.rnea(m, d, qi, vi, ai)
                for m, d, qi, vi, ai in zip(self.models, self.datas, q, v, a, strict=True)
            ]
        )

    def keep(self, rows: np.ndarray) -> None:
        if not self.shared:
            self.models = [self.models[i] for i in rows]
            self.datas = [self.datas[i] for i in rows]


def _coefficients(controllers: Sequence[Any], count: int) -> list[np.ndarray]:
    """The controllers' per-joint coefficient tuples (``_joint``, set by ``reset``) as
    ``count`` arrays of shape (N, n)."""
    table = np.array([[row[:count] for row in c._joint] for c in controllers], dtype=np.float64)
    return [np.ascontiguousarray(table[:, :, k]) for k in range(count)]


class _Law:
    """What the laws share: the RNEA of eqs. 4 and 30, the signals, dropping runs."""

    rows_arrays: tuple[str, ...] = ()

    def __init__(self, controllers: Sequence[Controller]) -> None:
        self.rnea = BatchRnea(controllers)
        self._signals: dict[str, np.ndarray] = {}

    def step(self, q: np.ndarray, v: np.ndarray, ref: np.ndarray, record: bool) -> np.ndarray:
        """The commands (N, n) from the measurements q, v (N, n) and the reference row
        (q̇_d, q̈_d, ψ_d), (3, n); ``record``: keep the signals of this step."""
        raise NotImplementedError

    def signals(self) -> dict[str, np.ndarray]:
        return self._signals

    def keep(self, rows: np.ndarray) -> None:
        for name in self.rows_arrays:
            setattr(self, name, getattr(self, name)[rows])
        self.rnea.keep(rows)

    def sync(self, row: int, controller: Controller) -> None:
        """Nothing to write back (no integrator)."""


class InverseDynamicsLockstep(_Law):
    """:class:`~smcvel_pin.control.InverseDynamicsVelocityController` on arrays."""

    rows_arrays = ("kv", "ki", "q0")

    def __init__(self, controllers: Sequence[InverseDynamicsVelocityController]) -> None:
        super().__init__(controllers)
        self.kv, self.ki, self.q0 = _coefficients(controllers, 3)

    def step(self, q: np.ndarray, v: np.ndarray, ref: np.ndarray, record: bool) -> np.ndarray:
        rv, ra, rp = ref
        xi = rp - q + self.q0  # ξ = ψ_d − ψ
        acc = ra + self.kv * (rv - v) + self.ki * xi  # v of eq. 5
        tau = self.rnea(q, v, acc)  # eq. 4
        if record:
            self._signals = {"xi": xi, "v": acc, "tau": tau}
        return tau


class SlidingModeLockstep(_Law):
    """:class:`~smcvel_pin.control.SlidingModeCompensatedController` (any law, φ and
    reading of β) on arrays."""

    rows_arrays = (
        "kv", "kx", "kz", "c", "alpha", "beta", "gamma", "delta", "q0",
        "kv0", "ki0", "ks1", "ae", "ax", "zeta", "xi_prev", "hh",
    )  # fmt: skip

    def __init__(self, controllers: Sequence[SlidingModeCompensatedController]) -> None:
        super().__init__(controllers)
        first = controllers[0].smc
        self.phi = _PHI[first.switching]
        self.on_error = first.beta_on == "error"
        (self.kv, self.kx, self.kz, self.c, self.alpha, self.beta, self.gamma, self.delta,
         self.q0) = _coefficients(controllers, 9)  # fmt: skip

        def per_joint(name: str) -> np.ndarray:
            return np.array([getattr(c, name) for c in controllers], dtype=np.float64)

        self.kv0, self.ki0 = per_joint("_kv"), per_joint("_ki")
        self.ks1, self.ae, self.ax = per_joint("_ks1"), per_joint("_ae"), per_joint("_ax")
        self.zeta, self.xi_prev = per_joint("_zeta"), per_joint("_xi_prev")
        self.hh = np.array([[c._half_period] for c in controllers])

    def step(self, q: np.ndarray, v: np.ndarray, ref: np.ndarray, record: bool) -> np.ndarray:
        rv, ra, rp = ref
        e = rv - v  # q̃̇
        xi = rp - q + self.q0  # ξ = ψ_d − ψ
        z = self.zeta + self.hh * (xi + self.xi_prev)  # ζ = ∫ξ, trapezoid rule
        self.zeta, self.xi_prev = z, xi
        s = e + self.c * xi  # eq. 35
        gain = self.alpha + self.beta * np.abs(e if self.on_error else v) + self.gamma * np.abs(xi)
        du = gain * self.phi(s, self.delta)  # eq. 47
        acc = ra + self.kv * e + self.kx * xi - self.kz * z + du  # v + u_sl, eqs. 5, 46
        tau = self.rnea(q, v, acc)  # eq. 30
        if record:
            s1 = xi + self.c * z
            self._signals = {
                "xi": xi,
                "zeta": z,
                "s": s,
                "s1": s1,
                "v": ra + self.kv0 * e + self.ki0 * xi,
                "du_sl": du,
                "u_sl": du - self.ks1 * s1 + (self.ae * e + self.ax * xi),
                "a": acc,
                "tau": tau,
            }
        return tau

    def sync(self, row: int, controller: Controller) -> None:
        """The run's ζ and last ξ into its controller (as if it had stepped itself)."""
        assert isinstance(controller, SlidingModeCompensatedController)
        controller._zeta[:] = self.zeta[row].tolist()
        controller._xi_prev[:] = self.xi_prev[row].tolist()


#: The controller classes with a lockstep form (exactly these: a subclass may change the law).
LOCKSTEP_LAWS: dict[type, type[_Law]] = {
    InverseDynamicsVelocityController: InverseDynamicsLockstep,
    SlidingModeCompensatedController: SlidingModeLockstep,
}


def lockstep_key(controller: Controller) -> tuple[Any, ...] | None:
    """What runs stepped together must share about their controller (None: no lockstep
    form); gains may differ from run to run."""
    kind = type(controller)
    if kind not in LOCKSTEP_LAWS:
        return None
    if isinstance(controller, SlidingModeCompensatedController):
        return (kind, controller.smc.switching, controller.smc.beta_on)
    return (kind,)


__all__ = [
    "LOCKSTEP_LAWS",
    "BatchRnea",
    "InverseDynamicsLockstep",
    "SlidingModeLockstep",
    "lockstep_key",
]
