"""Time-delay estimation (TDE) control: model-free cancellation of the unknown dynamics.

Hsia & Gao, "Robot manipulator control using decentralized linear time-invariant
time-delayed joint controllers", IEEE ICRA 1990; Youcef-Toumi & Ito, "A time delay
controller for systems with unknown dynamics", ASME J. Dyn. Syst. Meas. Control 112(1),
1990. Write the arm as M̄ q̈ + N = τ, with M̄ a constant diagonal "inertia" chosen by the
designer and N = (M(q) − M̄) q̈ + C q̇ + g + friction + ... everything else, unknown. N
changes little over one control period Tc, so it is estimated from the previous sample:

    N̂_k = τ_{k−1} − M̄ q̈_{k−1},      q̈_{k−1} = (q̇_k − q̇_{k−1}) / Tc      (backward difference)
    τ_k = N̂_k + M̄ (q̈_d + Kv q̃̇ + Ki ξ)                                     [N·m]

i.e. τ_k = τ_{k−1} − M̄ q̈_{k−1} + M̄ v_k with v of eq. (5): inverse dynamics with the
model replaced by the last sample's torque and acceleration. No model of the arm is used
(the controller holds none). The backward difference over [t_{k−1}, t_k] is the mean
acceleration under the command τ_{k−1} held over that period, so the pair is consistent.

Stability (Youcef-Toumi & Ito 1990; Hsia & Gao 1990). Substituting, the accelerations obey
q̈_k = M⁻¹M̄ v_k + (I − M⁻¹M̄) q̈_{k−1} + M⁻¹ (N_{k−1} − N_k): the estimate converges when
‖I − M(q)⁻¹ M̄‖ < 1 over the workspace. For M̄ = m̄ I this is 0 < m̄ < 2 λmin(M(q)).
:func:`tde_spectral_radius` evaluates it.

Tuning rule (:meth:`TimeDelayGains.from_model`): M̄ = m̄ I with m̄ = λmin of the *nominal*
M(q) over the given configurations (default: the neutral one; on the paper's arm its
minimum over the whole workspace, 0.0378 kg·m² at q = 0), Kv, Ki the paper's (same error
bandwidth as inverse dynamics). Then the condition holds for any true plant at least half
as heavy as the nominal one in every direction. The textbook choice, the diagonal of the
nominal M at q0, violates it on this arm: its M is strongly coupled (eigenvalues 0.04 to
11.7 kg·m², diagonal 9, 8/3, 1/3 at q = 0), ρ(I − M⁻¹ diag M) = 42 at q = 0, and the loop
diverges within 2 ms on the paper's set-up.

Known limits: TDE takes the commanded torque for the applied one, so an actuator lag (the
motor's L/R behind the torque drive) enters N̂; the backward difference amplifies velocity
noise by 1/Tc.

State between steps: τ_{k−1} [N·m] and q̇_{k−1} [rad/s] per joint; at reset τ_{−1} = 0 and
q̇_{−1} = q̇(0), so the first command is M̄ v_0 (no estimate yet: the model-free start).
Per step, in order, per joint: e = q̇_d − q̇, ξ = ψ_d − q + q0, â = (q̇ − q̇_{k−1}) / Tc,
N̂ = τ_{k−1} − m̄ â, v = q̈_d + Kv e + Ki ξ, τ = N̂ + m̄ v; then store τ_{k−1} ← τ,
q̇_{k−1} ← q̇.
"""

from __future__ import annotations

from collections.abc import Iterable, Sequence
from dataclasses import dataclass
from typing import Any, NamedTuple

import numpy as np

from .. import _validation as val
from ..exceptions import InvalidInputError
from ..model.robot import RobotModel
from .base import Array, FloatController, Floats, check_gain, gain_vector, plain
from .inverse_dynamics import PAPER_VELOCITY_GAINS, VelocityGains

Gain = float | Sequence[float]


@val.known_keywords
@dataclass(frozen=True)
class TimeDelayGains:
    """The constant diagonal inertia M̄ of the TDE law.

    Attributes:
        mbar: M̄ in [kg·m²], > 0: one value for all joints (M̄ = m̄ I) or one per joint.
    """

    mbar: Gain

    def __post_init__(self) -> None:
        object.__setattr__(self, "mbar", check_gain(self.mbar, "mbar", strict=True))

    @classmethod
    @val.known_keywords
    def from_model(cls, robot: RobotModel, configurations: Any = None) -> TimeDelayGains:
        """The tuning rule: M̄ = m̄ I, m̄ = min over ``configurations`` of λmin(M̂(q)).

        Args:
            robot: the nominal model.
            configurations: one configuration [rad] or a sequence of them (default: the
                neutral configuration).
        """
        if not isinstance(robot, RobotModel):
            raise InvalidInputError(f"robot must be a RobotModel, got {robot!r}")
        lam = min(
            float(np.linalg.eigvalsh(robot.mass_matrix(q))[0])
            for q in _configs(robot, configurations)
        )
        return cls(mbar=lam)

    def as_dict(self) -> dict[str, Any]:
        return {"mbar": plain(self.mbar)}


def _configs(robot: RobotModel, configurations: Any) -> list[np.ndarray]:
    owner = f"the model has nq = {robot.nq}"
    if configurations is None:
        return [robot.neutral()]
    arr = np.asarray(configurations, dtype=float)
    rows: Iterable[Any] = [arr] if arr.ndim == 1 else arr
    out = [val.vector(q, robot.nq, f"configurations[{k}]", owner) for k, q in enumerate(rows)]
    if not out:
        raise InvalidInputError("configurations is empty; give at least one configuration")
    return out


@val.known_keywords
def tde_spectral_radius(robot: RobotModel, mbar: Gain, configurations: Any = None) -> float:
    """max over ``configurations`` of the spectral radius of I − M(q)⁻¹ M̄ (the TDE
    stability condition asks < 1); ``robot`` is the model whose M is meant (the true one)."""
    m = check_gain(mbar, "mbar", strict=True)
    M_bar = np.diag(gain_vector(m, robot.nv, "mbar"))
    eye = np.eye(robot.nv)
    return max(
        float(np.max(np.abs(np.linalg.eigvals(eye - np.linalg.solve(robot.mass_matrix(q), M_bar)))))
        for q in _configs(robot, configurations)
    )


class TimeDelayJoint(NamedTuple):
    """A joint's constants of the TDE law, as :meth:`TimeDelayEstimationController.reset`
    computes them (mirrored by ``cpp/controllers.hpp``)."""

    mbar: float  # M̄ [kg·m²]
    kv: float  # Kv [1/s]
    ki: float  # Ki [1/s²]
    q0: float  # q(0) [rad]
    jv: int  # where q̇_d, q̈_d, ψ_d of the joint are in the reference row
    ja: int
    jp: int


@dataclass(frozen=True)
class TimeDelaySpec:
    """What :class:`TimeDelayEstimationController` steps with, after ``reset``."""

    joints: tuple[TimeDelayJoint, ...]
    inv_period: float  # 1/Tc [1/s]
    v0: tuple[float, ...]  # q̇(0) [rad/s], q̇_{−1} of the first backward difference


@val.known_keywords
class TimeDelayEstimationController(FloatController):
    """τ_k = τ_{k−1} − M̄ q̈_{k−1} + M̄ (q̈_d + Kv q̃̇ + Ki ξ) (see the module docstring).

    Args:
        nv: number of joints (the law uses no model).
        tde: M̄ (e.g. :meth:`TimeDelayGains.from_model` on the nominal model).
        gains: Kv, Ki of eq. (5) (default: the paper's).

    Signals: ``xi`` ξ, ``a_hat`` q̈_{k−1} from the backward difference, ``n_hat`` N̂,
    ``v`` (eq. 5), ``tau``.
    """

    def __init__(
        self, nv: int, tde: TimeDelayGains, gains: VelocityGains = PAPER_VELOCITY_GAINS
    ) -> None:
        super().__init__(nv)
        if not isinstance(tde, TimeDelayGains):
            raise InvalidInputError(f"tde must be a TimeDelayGains, got {tde!r}")
        if not isinstance(gains, VelocityGains):
            raise InvalidInputError(f"gains must be a VelocityGains, got {gains!r}")
        self.tde, self.gains = tde, gains
        n = self.nv
        self._mbar = gain_vector(tde.mbar, n, "mbar")
        self._kv, self._ki = gain_vector(gains.kv, n, "kv"), gain_vector(gains.ki, n, "ki")
        self._tau_prev = [0.0] * n
        self._v_prev = [0.0] * n
        self._signals: dict[str, Any] = {}

    def reset(self, t0: float, q0: Any, v0: Any, period: float) -> None:
        super().reset(t0, q0, v0, period)
        assert self.period is not None
        n = self.nv
        joints = tuple(
            TimeDelayJoint(
                self._mbar[j], self._kv[j], self._ki[j], float(self.q0[j]), j, n + j, 2 * n + j
            )
            for j in range(n)
        )
        self.constants = TimeDelaySpec(joints, 1.0 / self.period, tuple(self.v0.tolist()))
        self._tau_prev[:] = [0.0] * n
        self._v_prev[:] = self.v0.tolist()
        self._signals = {}

    def step(self, t: float, q: Floats, v: Floats, qa: Array, va: Array, ref: Floats) -> Floats:
        tau_prev, v_prev, inv_tc = self._tau_prev, self._v_prev, self.constants.inv_period
        tau, parts = [], []
        for j, (mbar, kv, ki, q0, jv, ja, jp) in enumerate(self.constants.joints):
            e = ref[jv] - v[j]  # q̃̇
            xi = ref[jp] - q[j] + q0  # ξ = ψ_d − ψ, with ψ = q − q(0)
            a_hat = (v[j] - v_prev[j]) * inv_tc  # q̈_{k−1}, backward difference
            n_hat = tau_prev[j] - mbar * a_hat  # N̂ = τ_{k−1} − M̄ q̈_{k−1}
            vj = ref[ja] + kv * e + ki * xi  # eq. 5
            u = n_hat + mbar * vj
            tau_prev[j] = u
            v_prev[j] = v[j]
            tau.append(u)
            parts.append((xi, a_hat, n_hat, vj))
        if self.record:
            xi_, a_, n_, v_ = (list(p) for p in zip(*parts, strict=True))
            self._signals = {"xi": xi_, "a_hat": a_, "n_hat": n_, "v": v_, "tau": list(tau)}
        return tau

    def signals(self) -> dict[str, np.ndarray]:
        return {k: np.array(v) for k, v in self._signals.items()}

    def describe(self) -> dict[str, Any]:
        return {
            "type": "TimeDelayEstimationController",
            **self.tde.as_dict(),
            **self.gains.as_dict(),
        }


__all__ = [
    "TimeDelayEstimationController",
    "TimeDelayGains",
    "TimeDelayJoint",
    "TimeDelaySpec",
    "tde_spectral_radius",
]
