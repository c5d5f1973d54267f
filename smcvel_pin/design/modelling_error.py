"""The modelling error f of eq. (28) for this library's plant, evaluated exactly.

The controller commands τ_cmd = RNEÂ(q, q̇, a), a = v + u_sl (eq. 30, nominal model, hats),
and RNEÂ is affine in the acceleration with slope M̂(q), so

    f := a − q̈ = M̂⁻¹ (τ_cmd − RNEÂ(q, q̇, q̈)) = ABÂ(q, q̇, τ_cmd) − q̈          (26), (31)

whatever the plant. The plant (:mod:`smcvel_pin.sim.plant`) is the true rigid body (primes,
rotor inertia Jm on its armature) behind PMDC motors and a torque drive whose amplifier
inverts the *nominal* motor:

    V = (R̂/K̂m) τ_cmd + K̂b q̇,      L di/dt = V − R i − Kb q̇,
    RNEA′(q, q̇, q̈) = Km i − (B + d) q̇ − f_c sign(q̇).

Given the motion (q, q̇, q̈, q⃛) these equations invert exactly, with no model of the lag:

    Km i     = RNEA′(q, q̇, q̈) + (B + d) q̇ + f_c sign(q̇)                      (motor torque)
    Km di/dt = ∂RNEA′/∂q q̇ + ∂RNEA′/∂q̇ q̈ + M′(q) q⃛ + (B + d) q̈              (its rate)
    τ_cmd    = (K̂m/R̂) (L di/dt + R i + (Kb − K̂b) q̇)

(Pinocchio's RNEA and its derivatives for the first two, ABA for f). Hence, as eq. (27),

    M̂ f = [RNEA′ − RNEÂ](q, q̇, q̈)  +  (τ_cmd − RNEA′(q, q̇, q̈))
        = ΔM q̈ + ΔC q̇ + Δg          +  d_act,

with the actuator term d_act = (κ⁻¹ − 1) RNEA′ + κ⁻¹ [(B + d) q̇ + f_c sign(q̇)]
+ (K̂m/R̂)(Kb − K̂b) q̇ + κ⁻¹ (L/R) Km di/dt, where κ = Km R̂ / (R K̂m) per joint is the
drive's static gain (1 for a calibrated amplifier). The last term is the current lag
(first order in L/R, exact here).

Approximation: the motion is sampled as reference plus tracking errors in a tube
(:mod:`smcvel_pin.design.bounds`), and its jerk is the reference's, q⃛ = q⃛_d: the error's
own jerk is the fast part of the loop, which the boundary-layer analysis
(:mod:`smcvel_pin.design.loop`) treats, not this bound.

Eq. (34) bounds β₁ by sup ‖M̂⁻¹ ∂(ΔC q̇)/∂q̇‖. Here the q̇-derivative of all of f at fixed
(q, q̈) is used, less the current-lag term's (of order L/R):

    ∂f/∂q̇ ≈ M̂⁻¹ [κ⁻¹ (∂RNEA′/∂q̇ + B + d) + (K̂m/R̂)(Kb − K̂b) − ∂RNEÂ/∂q̇].

The loop inside the boundary layer sees the plant through G(q) = M′⁻¹ κ M̂ (q̈ ≈ G a at
low frequency); :meth:`ModellingError.loop_gains` gives its eigenvalues.
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np
import pinocchio as pin

from .. import _validation as val
from ..exceptions import InvalidInputError
from ..model.robot import RobotModel
from .uncertainty import TruePlant


@val.known_keywords
class ErrorSample(NamedTuple):
    """f at one motion, with what produced it.

    Attributes:
        f: the modelling error a − q̈ [rad/s²].
        tau_cmd: the command that produces the motion [N·m].
        jacobian: ∂f/∂q̇ as in eq. (34) [1/s] (see the module docstring).
    """

    f: np.ndarray
    tau_cmd: np.ndarray
    jacobian: np.ndarray


@val.known_keywords
class ModellingError:
    """Eq. (28)'s f between a nominal model and one true plant (see the module docstring).

    Args:
        nominal: the controller's model.
        plant: the true plant (torque drive only; its amplifier's nominal motor is used).
    """

    def __init__(self, nominal: RobotModel, plant: TruePlant) -> None:
        drive = plant.drive
        if drive.kind != "torque":
            raise InvalidInputError(
                f"the bound estimation models the torque drive, got drive {drive.kind!r}"
            )
        if drive.voltage_limit is not None:
            raise InvalidInputError(
                f"voltage_limit = {drive.voltage_limit:g} V is not allowed here: the bounds "
                "assume an unsaturated amplifier (voltage_limit = None)"
            )
        n = nominal.nv
        if plant.robot.nv != n:
            raise InvalidInputError(f"the plant has nv = {plant.robot.nv}, the nominal nv = {n}")
        m = plant.motor.for_joints(n)
        hat = (drive.nominal_motor or plant.motor).for_joints(n)
        self.n = n
        self._lower = np.tril_indices(n, -1)
        self._nom = nominal.model
        self._nom_data = nominal.model.createData()
        true = pin.Model(plant.robot.model)
        true.armature = np.asarray(plant.robot.armature + m.reflected_inertia, dtype=float)
        self._true = true
        self._true_data = true.createData()
        self._km, self._r, self._l = m.joint_torque_constant, m.resistance, m.inductance
        self._viscous = m.friction + np.asarray(plant.robot.model.damping, dtype=float)
        self._coulomb = np.asarray(plant.robot.model.friction, dtype=float)
        self._amp = hat.joint_torque_constant / hat.resistance  # K̂m / R̂ (η N on the joint)
        self._emf = m.joint_back_emf - hat.joint_back_emf  # Kb − K̂b (N on the joint)
        self.kappa = (
            m.joint_torque_constant * hat.resistance / (m.resistance * hat.joint_torque_constant)
        )
        self.time_constant = m.inductance / m.resistance

    def _full(self, upper: np.ndarray) -> np.ndarray:
        """The symmetric matrix whose upper triangle Pinocchio filled."""
        out = np.array(upper)
        out[self._lower] = out.T[self._lower]
        return out

    def evaluate(
        self, q: np.ndarray, v: np.ndarray, a: np.ndarray, jerk: np.ndarray
    ) -> ErrorSample:
        """f at the motion (q [rad], q̇ [rad/s], q̈ [rad/s²], q⃛ [rad/s³])."""
        model, data = self._true, self._true_data
        pin.computeRNEADerivatives(model, data, q, v, a)
        tau = np.array(data.tau)
        dq, dv = np.array(data.dtau_dq), np.array(data.dtau_dv)
        M = self._full(data.M)
        km_i = tau + self._viscous * v + self._coulomb * np.sign(v)
        km_di = dq @ v + dv @ a + M @ jerk + self._viscous * a
        tau_cmd = self._amp * (
            self._l * km_di / self._km + self._r * km_i / self._km + self._emf * v
        )
        f = np.array(pin.aba(self._nom, self._nom_data, q, v, tau_cmd)) - a
        pin.computeRNEADerivatives(self._nom, self._nom_data, q, v, a)
        dv_nom = np.array(self._nom_data.dtau_dv)
        minv = self._full(pin.computeMinverse(self._nom, self._nom_data, q))
        dcmd = (self._r / self._km * self._amp)[:, None] * (dv + np.diag(self._viscous))
        dcmd += np.diag(self._amp * self._emf)
        return ErrorSample(f, tau_cmd, minv @ (dcmd - dv_nom))

    def loop_gains(self, q: np.ndarray) -> np.ndarray:
        """Eigenvalues of G = M′⁻¹ κ M̂ at q (complex, by modulus): the plant's gain on the
        commanded acceleration seen by the loop inside the boundary layer. They are real
        and positive when κ is the same on every joint (G is then similar to a symmetric
        positive definite matrix); a spread of the motors makes some complex."""
        M_nom = self._full(pin.crba(self._nom, self._nom_data, q))
        M_true = self._full(pin.crba(self._true, self._true_data, q))
        G = np.linalg.solve(M_true, self.kappa[:, None] * M_nom)
        lam = np.linalg.eigvals(G)
        return lam[np.argsort(np.abs(lam))]


__all__ = ["ErrorSample", "ModellingError"]
