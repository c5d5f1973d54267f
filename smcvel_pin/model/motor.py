"""Permanent-magnet DC motors on the joints, and the drives that feed them (eq. 12).

Each joint j carries a PMDC motor behind a gear of ratio N_j (motor turns per joint turn;
N = 1, the default, is the paper's direct drive) and efficiency η_j:

    L_j di_j/dt = V_j − R_j i_j − Kb_j N_j q̇_j          (armature circuit, motor speed N q̇)
    τ_j        = η_j N_j Km_j i_j − B_j q̇_j              (torque on the joint, viscous friction)

and its rotor inertia, reflected through the gear as N_j² Jm_j, adds to the joint's
diagonal of M (``model.armature``). The plant and the drives see only these joint-side
constants (:attr:`MotorArrays.joint_torque_constant`, :attr:`MotorArrays.joint_back_emf`,
:attr:`MotorArrays.reflected_inertia`); B is on the joint side, as before.

A *drive* turns the controller's command into the armature voltage V:

- ``"torque"`` (default): an amplifier inverts the nominal static motor model,
  V = (R/(η N Km)) τ_cmd + Kb N q̇. In steady state the motor then delivers τ_cmd; the current,
  hence the torque, lags the command with the time constant L/R, and B and Jm stay
  unmodelled actuator dynamics.
- ``"voltage"``: the command *is* the armature voltage in [V] (the reading of eq. 17).
- ``"ideal"``: no motor: the command is the joint torque in [N·m].

An optional symmetric voltage limit clips V. An optional current limit I_max (torque drive
only) saturates the amplifier's current command: the torque command is clipped to
±η N Km I_max (of the nominal motor) before the voltage is formed.

Discretisation. Over one integration step of length h the voltage and the speed are held,
so the current equation is linear with constant input and is integrated *exactly*:

    i(t_k + h) = i∞ + (i_k − i∞) e^(−h R/L),       i∞ = (V − Kb q̇) / R.

This stays exact for any h (no stability limit at h = 2L/R, no accuracy loss at h = L/R).
The torque applied over the step uses the exact mean current over the step,
ī = i∞ + (i_k − i∞)(1 − e^(−hR/L)) / (hR/L). With the RK4 integrator the current is
advanced by the integrating-factor (Lawson) RK4 scheme: exact on the decay −(R/L) i,
fourth-order on the forcing (V − Kb q̇)/L (so, unlike the Euler path's update, not exact
for a held voltage at large h).
The update is written once, in :class:`smcvel_pin.sim.plant.Plant`; this module holds the
motor data, the drives' coefficients and the exact decay factors.

The default motor data are representative values for a small PMDC motor
(R = 1.26 Ω, L = 1 mH, Kb = 0.26 V·s/rad, Km = 0.26 N·m/A, Jm = 2e-4 kg·m²,
B = 1e-3 N·m·s/rad): the paper takes its motor data from M. M. Fateh's work without
printing them, and those tables could not be consulted.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass, fields
from typing import Any, ClassVar

import numpy as np

from .. import _validation as val
from ..exceptions import DimensionError, InvalidInputError

Scalars = float | Sequence[float]

#: Drive kinds: how a controller's command becomes an armature voltage.
DRIVE_KINDS = ("ideal", "torque", "voltage")


def _field_value(value: Any, name: str, minimum: float, strict: bool, unit: str) -> Any:
    if np.ndim(value) == 0:
        return val.scalar(value, name, minimum=minimum, strict=strict, unit=unit)
    values = list(np.asarray(value, dtype=object).ravel())
    if not values:
        raise InvalidInputError(f"{name} is empty; give one value or one per joint")
    return tuple(
        val.scalar(v, f"{name}[{k}]", minimum=minimum, strict=strict, unit=unit)
        for k, v in enumerate(values)
    )


@val.known_keywords
@dataclass(frozen=True)
class MotorParameters:
    """PMDC motor data, one value for every joint or one per joint.

    Defaults: representative small-motor values (see the module docstring).
    """

    resistance: Scalars = 1.26  # R, armature resistance [Ω], > 0
    inductance: Scalars = 1e-3  # L, armature inductance [H], > 0
    back_emf: Scalars = 0.26  # Kb, back-EMF constant [V·s/rad], >= 0
    torque_constant: Scalars = 0.26  # Km, torque constant [N·m/A], > 0
    rotor_inertia: Scalars = 2e-4  # Jm, rotor inertia on the joint [kg·m²], >= 0
    friction: Scalars = 1e-3  # B, viscous friction on the joint [N·m·s/rad], >= 0
    gear_ratio: Scalars = 1.0  # N, motor turns per joint turn [-], > 0 (1: direct drive)
    efficiency: Scalars = 1.0  # η, the gear's torque efficiency [-], in (0, 1]

    _RULES: ClassVar[dict[str, tuple[float, bool, str]]] = {
        "resistance": (0.0, True, "ohm"),
        "inductance": (0.0, True, "H"),
        "back_emf": (0.0, False, "V s/rad"),
        "torque_constant": (0.0, True, "N m/A"),
        "rotor_inertia": (0.0, False, "kg m^2"),
        "friction": (0.0, False, "N m s/rad"),
        "gear_ratio": (0.0, True, ""),
        "efficiency": (0.0, True, ""),
    }

    def __post_init__(self) -> None:
        for f in fields(self):
            minimum, strict, unit = self._RULES[f.name]
            value = _field_value(getattr(self, f.name), f.name, minimum, strict, unit)
            object.__setattr__(self, f.name, value)
        eta = self.efficiency
        if any(x > 1.0 for x in (eta if isinstance(eta, tuple) else (eta,))):
            raise InvalidInputError(f"efficiency = {eta!r} is not allowed: it must be in (0, 1]")

    def for_joints(self, n: int) -> MotorArrays:
        """The parameters resolved to ``n`` joints (a scalar is repeated)."""
        out = {}
        for f in fields(self):
            value = getattr(self, f.name)
            if isinstance(value, tuple) and len(value) != n:
                raise DimensionError(
                    f"motor {f.name} has {len(value)} entries, expected one value or {n} "
                    "(one per joint)"
                )
            out[f.name] = np.broadcast_to(np.asarray(value, dtype=float), (n,)).copy()
        return MotorArrays(**out)

    def as_dict(self) -> dict[str, Any]:
        """Plain values, for summaries and JSON."""
        return {
            f.name: (list(v) if isinstance(v := getattr(self, f.name), tuple) else v)
            for f in fields(self)
        }


@dataclass(frozen=True)
class MotorArrays:
    """Motor parameters resolved to one numpy value per joint (see :class:`MotorParameters`)."""

    resistance: np.ndarray
    inductance: np.ndarray
    back_emf: np.ndarray
    torque_constant: np.ndarray
    rotor_inertia: np.ndarray
    friction: np.ndarray
    gear_ratio: np.ndarray
    efficiency: np.ndarray

    @property
    def joint_torque_constant(self) -> np.ndarray:
        """η N Km per joint: the joint torque per ampere [N·m/A] (Km when N = η = 1)."""
        return self.efficiency * self.gear_ratio * self.torque_constant

    @property
    def joint_back_emf(self) -> np.ndarray:
        """N Kb per joint: the back-EMF per joint speed [V·s/rad] (Kb when N = 1)."""
        return self.gear_ratio * self.back_emf

    @property
    def reflected_inertia(self) -> np.ndarray:
        """N² Jm per joint: the rotor inertia seen by the joint [kg·m²] (Jm when N = 1)."""
        return self.gear_ratio * self.gear_ratio * self.rotor_inertia

    @property
    def time_constant(self) -> np.ndarray:
        """Electrical time constant L/R per joint in [s]."""
        return self.inductance / self.resistance

    @property
    def n(self) -> int:
        return int(self.resistance.shape[0])


@val.known_keywords
@dataclass(frozen=True)
class Drive:
    """How the controller's command reaches the motor.

    Attributes:
        kind: ``"torque"`` (command in [N·m], V = (R/Km) τ + Kb q̇ from the nominal
            static motor model), ``"voltage"`` (command is V in [V]) or ``"ideal"``
            (command is the joint torque, no motor).
        voltage_limit: symmetric limit on V in [V] (> 0), or None for none.
        current_limit: the amplifier's current limit I_max in [A] (> 0; one value or one
            per joint; torque drive only), or None for none: the torque command is clipped
            to ±η N Km I_max of the nominal motor.
        nominal_motor: the motor data the torque drive believes in; None means the
            plant's own motor (a perfectly calibrated amplifier).
    """

    kind: str = "torque"
    voltage_limit: float | None = None
    nominal_motor: MotorParameters | None = None
    current_limit: Scalars | None = None

    def __post_init__(self) -> None:
        val.choice(self.kind, "drive", DRIVE_KINDS)
        if self.voltage_limit is not None:
            lim = val.scalar(
                self.voltage_limit, "voltage_limit", minimum=0.0, strict=True, unit="V"
            )
            object.__setattr__(self, "voltage_limit", lim)
        if self.current_limit is not None:
            if self.kind != "torque":
                raise InvalidInputError(
                    f"current_limit = {self.current_limit!r} needs the torque drive, not "
                    f"{self.kind!r} (it clips the torque command)"
                )
            lim = _field_value(self.current_limit, "current_limit", 0.0, True, "A")
            object.__setattr__(self, "current_limit", lim)
        if self.nominal_motor is not None and not isinstance(self.nominal_motor, MotorParameters):
            raise InvalidInputError(
                f"nominal_motor must be a MotorParameters or None, got {self.nominal_motor!r}"
            )

    @property
    def uses_motor(self) -> bool:
        """False for the ideal drive (no electrical state)."""
        return self.kind != "ideal"

    def _nominal(self, motor: MotorArrays) -> MotorArrays:
        return motor if self.nominal_motor is None else self.nominal_motor.for_joints(motor.n)

    def voltage_coefficients(self, motor: MotorArrays) -> tuple[np.ndarray, np.ndarray]:
        """(a, b) with V = a·command + b·q̇ before the limit, per joint:
        a = R/(η N Km), b = Kb N of the nominal motor for the torque drive."""
        if self.kind == "torque":
            nominal = self._nominal(motor)
            return nominal.resistance / nominal.joint_torque_constant, nominal.joint_back_emf
        if self.kind == "voltage":
            return np.ones(motor.n), np.zeros(motor.n)
        raise InvalidInputError("the ideal drive has no voltage: there is no motor")

    def command_limit(self, motor: MotorArrays) -> list[float] | None:
        """The torque-command limit η N Km I_max per joint [N·m] of the current limit
        (nominal motor), or None without one."""
        if self.current_limit is None:
            return None
        limit = np.broadcast_to(np.asarray(self.current_limit, dtype=float), (motor.n,))
        out: list[float] = (self._nominal(motor).joint_torque_constant * limit).tolist()
        return out


def decay_factors(h: float, motor: MotorArrays) -> tuple[list[float], list[float], list[float]]:
    """Per joint e^(−hR/L), e^(−hR/(2L)) and the mean-current factor (1 − e^(−hR/L))/(hR/L)."""
    lam = (motor.resistance / motor.inductance).tolist()
    full = [math.exp(-x * h) for x in lam]
    half = [math.exp(-0.5 * x * h) for x in lam]
    mean = [-math.expm1(-x * h) / (x * h) for x in lam]
    return full, half, mean


#: The amplifier's bus voltage [V] and the rated motor speed [rad/s] (3000 rpm) of the
#: representative geared actuators of :func:`geared_actuators`.
BUS_VOLTAGE = 48.0
RATED_SPEED = 100.0 * math.pi
#: The gear efficiency of those actuators [-].
GEAR_EFFICIENCY = 0.9


@val.known_keywords
def geared_actuators(
    effort_limit: Sequence[float], velocity_limit: Sequence[float]
) -> tuple[MotorParameters, Drive]:
    """Representative geared PMDC actuators sized from a URDF's limits, and their drive.

    The rule, per joint j with effort limit τ_max [N·m] and velocity limit q̇_max [rad/s]:

    - gear ratio N = ω_r / q̇_max: the rated motor speed ω_r = 3000 rpm maps to the joint's
      velocity limit; efficiency η = 0.9;
    - Kb = Km = 0.6 V_bus / ω_r (SI units): the back-EMF takes 60 % of the bus V_bus = 48 V
      at the rated speed;
    - peak current I_max = τ_max / (η N Km): N Km I_max η equals the effort limit;
    - R = 0.4 V_bus / I_max: the rest of the bus drives the peak current, so the peak torque
      at the velocity limit needs exactly V_bus;
    - L = R × 1 ms (an electrical time constant of 1 ms); rotor inertia Jm = 2e-5 kg·m² per
      N·m of motor peak torque Km I_max (small servo motors: 1e-5 to 4e-5); viscous friction
      on the joint B = N² × 1e-6 N·m·s/rad (1e-6 at the motor shaft).

    The drive: torque drive with the voltage limit V_bus and the current limit I_max.

    Raises:
        InvalidInputError: a limit that is not finite and > 0 (a URDF without limits).
    """
    tau = np.asarray(effort_limit, dtype=float)
    vel = np.asarray(velocity_limit, dtype=float)
    if (
        tau.shape != vel.shape
        or not np.all(np.isfinite(tau) & (tau > 0))
        or not np.all(np.isfinite(vel) & (vel > 0))
    ):
        raise InvalidInputError(
            f"geared actuators need finite effort and velocity limits > 0 per joint, got "
            f"effort {tau.tolist()} and velocity {vel.tolist()}"
        )
    ratio = RATED_SPEED / vel
    km = 0.6 * BUS_VOLTAGE / RATED_SPEED
    eta = GEAR_EFFICIENCY
    i_max = tau / (eta * ratio * km)
    r = 0.4 * BUS_VOLTAGE / i_max
    motor = MotorParameters(
        resistance=tuple(r.tolist()),
        inductance=tuple((r * 1e-3).tolist()),
        back_emf=km,
        torque_constant=km,
        rotor_inertia=tuple((2e-5 * km * i_max).tolist()),
        friction=tuple((ratio**2 * 1e-6).tolist()),
        gear_ratio=tuple(ratio.tolist()),
        efficiency=eta,
    )
    return motor, Drive(voltage_limit=BUS_VOLTAGE, current_limit=tuple(i_max.tolist()))


__all__ = [
    "BUS_VOLTAGE",
    "DRIVE_KINDS",
    "GEAR_EFFICIENCY",
    "RATED_SPEED",
    "Drive",
    "MotorArrays",
    "MotorParameters",
    "decay_factors",
    "geared_actuators",
]
