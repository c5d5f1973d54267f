"""The true plant: drive → DC motors → rigid body, with its state (q, q̇, i).

Eq. (12) of the paper with the motor of :mod:`smcvel_pin.model.motor`:

    L di/dt = V − R i − Kb N q̇,     V = drive(command, q̇)
    (M'(q) + N² Jm) q̈ + C'(q, q̇) q̇ + g'(q) = η N Km i − B q̇ − d q̇ − τ_f

M', C', g' are those of the true-plant :class:`~smcvel_pin.model.robot.RobotModel` (a
perturbed copy of the nominal one); the motors' reflected rotor inertias N² Jm are added
to its armature (N the gear ratio, η its efficiency, :mod:`smcvel_pin.model.motor`); d is
the joint's own viscous friction and τ_f its dry friction (the URDF's ``<dynamics damping
friction>``, Pinocchio's ``model.damping`` and ``model.friction`` = Coulomb f_c, and the
static friction f_s >= f_c of :attr:`RobotModel.static_friction`, f_c unless set), which
the nominal model used by a controller never sees. With the ideal drive the command is the
joint torque (less the joint friction). q̈ comes from ABA. The command is held over each
integration step (zero-order hold).

Dry friction (``friction=``): Karnopp's stick band (default: a held joint rests) or the
earlier Coulomb law without stiction; see :mod:`smcvel_pin.sim.friction`.

Integrators (``integrator=``):

- ``"euler"`` (default): semi-implicit Euler, q̇ₖ₊₁ = q̇ₖ + h q̈ₖ, qₖ₊₁ = qₖ + h q̇ₖ₊₁,
  with the current advanced exactly for held V and q̇ and the torque from the exact mean
  current over the step. It is first-order; with a configuration-dependent M it is *not*
  symplectic (the passive arm's energy drifts in proportion to h).
- ``"rk4"``: classic fourth-order Runge–Kutta on (q, q̇), integrating-factor (Lawson) RK4
  on the current; the drive is re-evaluated at every stage (an analogue amplifier).

The step works on Python floats per joint: for a handful of joints that is several times
faster than numpy calls on small vectors. This is the readable form of the plant; the
native loop (:mod:`smcvel_pin.sim.native`) is tested against it.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any, NamedTuple

import numpy as np
import pinocchio as pin

from .. import _validation as val
from ..exceptions import DimensionError, InvalidInputError, SmcvelError
from ..model.motor import Drive, MotorArrays, MotorParameters, decay_factors
from ..model.robot import RobotModel
from .friction import FRICTION_LAWS, SLIDING, STICK_VELOCITY, STUCK, karnopp

#: Integrators of :class:`Plant`.
INTEGRATORS = ("euler", "rk4")


class DriveJoint(NamedTuple):
    """The drive of a joint: V = a·sat(u, ±limit) + b·q̇ [V]."""

    a: float  # [V per unit of command]
    b: float  # [V·s/rad]
    # |u| clipped to it: the current limit as a command, η N Km I_max [N·m]; inf: none (the
    # default also reads pickles from before the current limit)
    limit: float = math.inf


class MotorJoint(NamedTuple):
    """A joint's motor over one step h: the exact current update and the Lawson RK4 factors."""

    kb: float  # Kb [V·s/rad]
    inv_r: float  # 1/R [1/Ω]
    decay: float  # e^(−hR/L)
    mean_factor: float  # (1 − e^(−hR/L))/(hR/L), the mean current over the step
    inv_l: float  # 1/L [1/H]
    half_decay: float  # e^(−hR/2L)


class TorqueJoint(NamedTuple):
    """A joint's torque law: τ = k·x − b·q̇ − f_c sign(q̇) [N·m] (x = ī, or u ideal), and
    with f_s > 0 Karnopp's stick band |q̇| < dv (:mod:`smcvel_pin.sim.friction`)."""

    k: float  # η N Km [N·m/A] (1 for the ideal drive)
    b: float  # B + d [N·m·s/rad]
    fc: float  # Coulomb friction f_c [N·m]
    fs: float = 0.0  # static friction f_s [N·m] (0: no stick band; 0 for the Coulomb law)
    dv: float = STICK_VELOCITY  # stick band dv [rad/s]


@dataclass(frozen=True)
class PlantSpec:
    """What :meth:`Plant.configure` computed, the constants the plant steps with (the
    Python laws below and ``cpp/plant.hpp`` read the same fields)."""

    h: float  # integration step [s]
    rk4: bool  # RK4 (else semi-implicit Euler)
    motor: bool  # motors behind a drive (else the ideal drive: the command is τ)
    voltage_limit: float | None  # |V| clipped to it [V]
    drive: tuple[DriveJoint, ...]  # per joint (empty for the ideal drive)
    motors: tuple[MotorJoint, ...]  # per joint (empty for the ideal drive)
    torque: tuple[TorqueJoint, ...]  # per joint
    karnopp: bool  # the friction law: Karnopp's on the joints with f_s > 0 (else Coulomb's)


@val.known_keywords
class Plant:
    """The true plant with its state; advance it with :meth:`step`.

    Users who own the loop (as MuJoCo users do) call :meth:`reset`, :meth:`configure` and
    then :meth:`step` once per integration step; :func:`~smcvel_pin.sim.loop.simulate`
    does exactly that.

    Args:
        robot: the true rigid-body model (e.g. ``nominal.perturbed(1.5, payload=3.0)``).
        motor: motor data (default: the representative set); ignored by the ideal drive.
        drive: how commands become voltages (default: torque drive, no voltage limit).
        joint_friction: apply the robot's own joint friction (``model.damping`` viscous
            [N·m·s/rad], ``model.friction`` Coulomb [N·m]; from the URDF's ``<dynamics>``;
            and its static friction ``robot.static_friction`` [N·m]); False ignores it.
        friction: the dry-friction law, ``"karnopp"`` (default: stiction, a held arm rests)
            or ``"coulomb"`` (f_c sign(q̇), no stiction); see the module docstring.
        stick_velocity: Karnopp's stick band dv [rad/s] (> 0), one value or one per joint.

    Attributes:
        robot: the rigid-body model actually integrated (rotor inertia added to armature).
        n: number of joints.
        q, v: joint positions [rad] and velocities [rad/s] (lists, updated in place by each
            step and by reset: copy them to keep a snapshot; do not rebind them);
            qa, va: the same as numpy arrays.
        i: armature currents [A] (list, updated in place; zeros for the ideal drive).
        voltage, mean_current, torque: V [V], ī [A] and the joint torque [N·m] applied over
            the last step (lists).
    """

    def __init__(
        self,
        robot: RobotModel,
        motor: MotorParameters | None = None,
        drive: Drive | None = None,
        *,
        joint_friction: bool = True,
        friction: str = "karnopp",
        stick_velocity: float | list[float] = STICK_VELOCITY,
    ) -> None:
        if not isinstance(robot, RobotModel):
            raise InvalidInputError(f"robot must be a RobotModel, got {robot!r}")
        self.drive = drive if drive is not None else Drive()
        if not isinstance(self.drive, Drive):
            hint = f" (build one: Drive(kind={drive!r}))" if isinstance(drive, str) else ""
            raise InvalidInputError(f"drive must be a Drive, got {self.drive!r}{hint}")
        self.motor_parameters = motor if motor is not None else MotorParameters()
        if not isinstance(self.motor_parameters, MotorParameters):
            raise InvalidInputError(f"motor must be a MotorParameters, got {motor!r}")
        n = robot.nv
        self.n = n
        self.joint_friction = bool(joint_friction)
        self.motor: MotorArrays | None = None
        if self.drive.uses_motor:
            self.motor = self.motor_parameters.for_joints(n)
            robot = robot.perturbed(armature=robot.armature + self.motor.reflected_inertia)
        self.robot = robot
        self.viscous = robot.model.damping.tolist() if joint_friction else [0.0] * n
        self.coulomb = robot.model.friction.tolist() if joint_friction else [0.0] * n
        self.static = robot.static_friction.tolist() if joint_friction else [0.0] * n
        for name, fs, fc in zip(robot.joint_names, self.static, self.coulomb, strict=True):
            if not fs >= fc:
                raise InvalidInputError(
                    f"joint {name!r}: static friction {fs} N m is below its Coulomb friction "
                    f"{fc} N m; f_s >= f_c is required"
                )
        self.friction = val.choice(friction, "friction", FRICTION_LAWS)
        self.stick_velocity = val.per_joint(
            stick_velocity, n, "stick_velocity", minimum=0.0, strict=True, unit="rad/s"
        )
        self.h: float | None = None
        self.integrator = "euler"
        self.q, self.v, self.i = [0.0] * n, [0.0] * n, [0.0] * n
        self.voltage, self.mean_current, self.torque = [0.0] * n, [0.0] * n, [0.0] * n
        self._setup()

    def _setup(self) -> None:
        """Pinocchio's data and the numpy mirrors of the state (rebuilt after unpickling)."""
        self._model = self.robot.model
        self._data = self._model.createData()
        self.qa, self.va = np.array(self.q), np.array(self.v)
        self._tau_a = np.array(self.torque)
        self._mq, self._mv, self._mt = _views(self.qa, self.va, self._tau_a)

    def __getstate__(self) -> dict[str, Any]:
        state = self.__dict__.copy()
        for key in ("_model", "_data", "qa", "va", "_tau_a", "_mq", "_mv", "_mt"):
            del state[key]
        return state

    def __setstate__(self, state: dict[str, Any]) -> None:
        state.pop("step", None)  # an older version's integrator, where _advance is now
        if "friction" not in state:  # pickled before stiction: the law it was made with
            state.update(
                friction="coulomb",
                static=list(state["coulomb"]),
                stick_velocity=(STICK_VELOCITY,) * state["n"],
            )
            state.pop("_advance", None)  # configure() again: the new coefficients
        self.__dict__.update(state)
        self._setup()
        if self.h is not None and "_advance" not in state:
            self.configure(self.h, self.integrator)

    def __repr__(self) -> str:
        return (
            f"Plant(robot={self.robot.name!r}, n={self.n}, drive={self.drive.kind!r}, "
            f"integrator={self.integrator!r}, h={self.h})"
        )

    # ------------------------------------------------------------------ state
    @val.known_keywords
    def reset(self, q0: Any, v0: Any, i0: Any = None) -> None:
        """Set the state: positions [rad], velocities [rad/s], currents [A] (default 0)."""
        n = self.n
        owner = f"the plant has nv = {n}"
        q = val.vector(q0, n, "q0", owner).tolist()
        v = val.vector(v0, n, "v0", owner).tolist()
        i = [0.0] * n if i0 is None else val.vector(i0, n, "i0", owner).tolist()
        if not self.drive.uses_motor and any(i):
            raise InvalidInputError("the ideal drive has no motor: i0 must be zero")
        self._set_state(q, v)
        self.i[:] = i
        self.voltage[:] = self.mean_current[:] = self.torque[:] = [0.0] * n

    def holding_current(self) -> list[float]:
        """The armature currents [A] for which the true arm does not accelerate at its
        present state (q, q̇): η N Km i = RNEA(q, q̇, 0) + (B + d) q̇ + f_c sign(q̇) per joint,
        gravity (and at q̇ ≠ 0 Coriolis and friction) balanced by the motors.

        Raises:
            SmcvelError: the ideal drive (no motor), or :meth:`configure` not called.
        """
        if self.motor is None:
            raise SmcvelError("the ideal drive has no motor, hence no current to hold the arm")
        if self.h is None:
            raise SmcvelError("Plant.configure(step, integrator) must be called first")
        bias = pin.rnea(self._model, self._data, self.qa, self.va, np.zeros(self.n)).tolist()
        # τ = Km i + τ(0, q̇), the friction law's own torque at zero current: solve τ = bias
        loss = self._torques([0.0] * self.n, self.v)
        return [(t - t0) / c.k for c, t, t0 in zip(self._torque, bias, loss)]

    @val.known_keywords
    def configure(self, step: float, integrator: str = "euler") -> None:
        """Fix the integration step h [s] and the integrator before stepping."""
        self.h = val.scalar(step, "step", minimum=0.0, strict=True, unit="s")
        self.integrator = val.choice(integrator, "integrator", INTEGRATORS)
        n, h, m = self.n, self.h, self.motor
        drive: tuple[DriveJoint, ...] = ()
        motors: tuple[MotorJoint, ...] = ()
        limit = None
        # Karnopp's law on the joints with static friction f_s > 0 (f_s = 0: none)
        karnopp = self.friction == "karnopp"
        dry = [
            (fc, fs if karnopp else 0.0, dv)
            for fc, fs, dv in zip(self.coulomb, self.static, self.stick_velocity, strict=True)
        ]
        if m is None:
            # τ = 1·u − d q̇ − f_c sign(q̇)
            torque = tuple(TorqueJoint(1.0, d, *f) for d, f in zip(self.viscous, dry, strict=True))
        else:
            a_u, b_v = self.drive.voltage_coefficients(m)
            c = self.drive.command_limit(m)
            clip = [math.inf] * n if c is None else c
            drive = tuple(
                DriveJoint(*abc) for abc in zip(a_u.tolist(), b_v.tolist(), clip, strict=True)
            )
            limit = self.drive.voltage_limit
            limit = None if limit is None else float(limit)
            full, half, mean = decay_factors(h, m)
            # the joint-side constants: back-EMF N Kb, torque constant η N Km
            kb, r, ell = m.joint_back_emf.tolist(), m.resistance.tolist(), m.inductance.tolist()
            motors = tuple(
                MotorJoint(kb[j], 1.0 / r[j], full[j], mean[j], 1.0 / ell[j], half[j])
                for j in range(n)
            )
            # τ = η N Km ī − (B + d) q̇ − f_c sign(q̇)
            km, b = m.joint_torque_constant.tolist(), m.friction.tolist()
            torque = tuple(
                TorqueJoint(km[j], b[j] + d, *dry[j]) for j, d in enumerate(self.viscous)
            )
        self.constants = PlantSpec(
            h, self.integrator == "rk4", m is not None, limit, drive, motors, torque, karnopp
        )
        # the laws below read these (the same tuples, one attribute lookup less a step)
        self._drive, self._motors, self._torque, self._limit = drive, motors, torque, limit
        self._clipped = any(math.isfinite(d.limit) for d in drive)
        # the joints Karnopp's law acts on: (j, f_s, dv)
        self._stick = [(j, t.fs, t.dv) for j, t in enumerate(torque) if t.fs > 0.0]
        self._zeros = np.zeros(n)
        if self.integrator == "euler":
            self._advance = self._euler_motor if m is not None else self._euler_ideal  # type: ignore[method-assign]
        else:
            self._advance = self._rk4  # type: ignore[method-assign]

    def step(self, u: list[float]) -> None:
        """Advance one step h with the command u (nv floats) held over it.

        The state lists q, v, i and the arrays qa, va are updated in place; voltage,
        mean_current and torque then hold what was applied over the step.
        :meth:`configure` must be called first (it picks the integrator's step).

        Raises:
            DimensionError: u has not nv entries; InvalidInputError: u holds other than
            finite numbers (the state is left as it was: a NaN command would make it NaN).
        """
        try:
            size = len(u)
        except TypeError:
            raise InvalidInputError(
                f"the command must be a list of {self.n} numbers, got {u!r}"
            ) from None
        if size != self.n:
            raise DimensionError(f"the command has {size} entries; the plant has nv = {self.n}")
        try:
            finite = all(map(math.isfinite, u))
        except TypeError:
            finite = True  # not numbers: the drive's first product says so, below
        if not finite:
            raise InvalidInputError(
                f"the command must be finite numbers, got {u!r} (the state is left as it was)"
            )
        try:
            self._advance(u)
        except TypeError as exc:  # raised by the drive's first product, before any update
            raise InvalidInputError(f"the command must be {self.n} numbers, got {u!r}") from exc

    def _advance(self, u: list[float]) -> None:
        """The integrator's step (set by :meth:`configure`), without the check of u."""
        raise SmcvelError("Plant.configure(step, integrator) must be called before step()")

    def outputs(self, u: list[float]) -> tuple[list[float], list[float]]:
        """(V, τ) the drive and motors apply at the current state for command u, no step."""
        if self.h is None:
            raise SmcvelError("Plant.configure(step, integrator) must be called first")
        if self.motor is None:
            return [0.0] * self.n, self._torques(u, self.v)
        return self._voltages(u, self.v), self._torques(self.i, self.v)

    def mechanical_energy(self) -> float:
        """Kinetic (rotors included) plus gravitational energy of the current state [J]."""
        return self.robot.kinetic_energy(self.q, self.v) + self.robot.potential_energy(self.q)

    # ------------------------------------------------------------------ the laws
    def _voltages(self, u: list[float], v: list[float]) -> list[float]:
        """The drive: V = a·u + b·q̇ per joint, clipped to ±limit [V]; u first clipped to
        ±the command limit of the current limit, if any (DriveJoint.limit)."""
        if self._clipped:
            V = [a * min(max(uj, -c), c) + b * vj for (a, b, c), uj, vj in zip(self._drive, u, v)]
        else:
            V = [a * uj + b * vj for (a, b, _), uj, vj in zip(self._drive, u, v)]
        if self._limit is not None:
            lim = self._limit
            V = [min(max(x, -lim), lim) for x in V]
        return V

    def _torques(self, x: list[float], v: list[float]) -> list[float]:
        """Joint torque [N·m]: Km ī − B q̇ (x = ī; the ideal drive: x = u, Km = 1, B = 0),
        less the joint friction d q̇ + f_c sign(q̇)."""
        return [
            k * xj - b * vj - fc * ((vj > 0.0) - (vj < 0.0))
            for (k, b, fc, _, _), xj, vj in zip(self._torque, x, v)
        ]

    def _accel(self, q: list[float], v: list[float], tau: list[float]) -> list[float]:
        """q̈ = ABA(q, q̇, τ) of the true rigid body [rad/s²]."""
        acc: list[float] = pin.aba(
            self._model, self._data, np.array(q), np.array(v), np.array(tau)
        ).tolist()
        return acc

    def _set_state(self, q: list[float], v: list[float]) -> None:
        self.q[:], self.v[:] = q, v
        self.qa[:], self.va[:] = q, v

    # ------------------------------------------------------------------ integrators
    def _euler_motor(self, u: list[float]) -> None:
        v, cur, mean = self.v, self.i, self.mean_current
        V = self._voltages(u, v)
        for j, (kb, inv_r, decay, mean_factor, _, _) in enumerate(self._motors):
            i_inf = (V[j] - kb * v[j]) * inv_r  # the current V would settle to at this q̇
            d = cur[j] - i_inf
            cur[j] = i_inf + d * decay
            mean[j] = i_inf + d * mean_factor
        self.voltage[:] = V
        self._euler_advance(self._torques(mean, v), mean)

    def _euler_ideal(self, u: list[float]) -> None:
        self._euler_advance(self._torques(u, self.v), u)

    def _euler_advance(self, tau: list[float], x: list[float]) -> None:
        """Semi-implicit Euler update of (q, q̇) under the joint torque τ (of the motor
        current or command x), with Karnopp's stick band where it applies."""
        h, q, v, mq, mv, mt = self.h, self.q, self.v, self._mq, self._mv, self._mt
        assert h is not None
        modes = self._karnopp(x, v, tau)[0] if self._stick else None
        self.torque[:] = tau
        for j, t in enumerate(tau):
            mt[j] = t
        acc = pin.aba(self._model, self._data, self.qa, self.va, self._tau_a).tolist()
        if modes is None:
            for j, aj in enumerate(acc):
                w = v[j] + h * aj
                y = q[j] + h * w
                v[j] = mv[j] = w
                q[j] = mq[j] = y
            return
        for j, aj in enumerate(acc):
            vj = v[j]
            w = vj + h * aj
            mode = modes[j]
            if mode == STUCK or (mode == SLIDING and w * vj < 0.0):
                w = 0.0  # stuck, or a sliding joint that stops within the step
            y = q[j] + h * w
            v[j] = mv[j] = w
            q[j] = mq[j] = y

    def _karnopp(
        self, x: list[float], v: list[float], tau: list[float]
    ) -> tuple[list[int], dict[int, float]]:
        """Karnopp's law at the present state (:func:`~smcvel_pin.sim.friction.karnopp`),
        the Coriolis and gravity torque from RNEA(q, q̇, 0) of the true rigid body."""
        return karnopp(
            self._stick,
            self._torque,
            x,
            v,
            tau,
            lambda: pin.rnea(self._model, self._data, self.qa, self.va, self._zeros).tolist(),
        )

    def _stage(
        self, u: list[float], v: list[float], cur: list[float]
    ) -> tuple[list[float], list[float], list[float]]:
        """(V, the forcing (V − Kb q̇)/L of di/dt = −(R/L) i + (V − Kb q̇)/L, τ) at an RK4
        stage; the ideal drive has no voltage nor current (zeros)."""
        if self.motor is None:
            zeros = [0.0] * self.n
            return zeros, zeros, self._torques(u, v)
        V = self._voltages(u, v)
        g = [(Vj - kb * vj) * inv_l for (kb, _, _, _, inv_l, _), Vj, vj in zip(self._motors, V, v)]
        return V, g, self._torques(cur, v)

    def _hold(
        self, held: dict[int, float], x: list[float], v: list[float], tau: list[float]
    ) -> None:
        """An RK4 stage's torque on the band's joints: τ_a − the friction of the first stage."""
        for j, f in held.items():
            c = self._torque[j]
            tau[j] = c.k * x[j] - c.b * v[j] - f

    def _rk4(self, u: list[float]) -> None:
        """Classic RK4 on (q, q̇); integrating-factor (Lawson) RK4 on the current, exact on
        its linear part −(R/L) i (the ideal drive has no current: the factors are 1)."""
        h = self.h
        assert h is not None
        hh = 0.5 * h
        q, v, c = self.q, self.v, self.i
        E = [p.decay for p in self._motors] if self.motor is not None else [1.0] * self.n
        E2 = [p.half_decay for p in self._motors] if self.motor is not None else [1.0] * self.n
        V1, g1, t1 = self._stage(u, v, c)
        modes: list[int] | None = None
        if self._stick:  # decided at the first stage, held over the step
            modes, held = self._karnopp(c if self.motor is not None else u, v, t1)
        a1 = self._accel(q, v, t1)
        q2 = [x + hh * y for x, y in zip(q, v)]
        v2 = [x + hh * y for x, y in zip(v, a1)]
        c2 = [e2 * (x + hh * y) for e2, x, y in zip(E2, c, g1)]
        _, g2, t2 = self._stage(u, v2, c2)
        if modes is not None:
            self._hold(held, u if self.motor is None else c2, v2, t2)
        a2 = self._accel(q2, v2, t2)
        q3 = [x + hh * y for x, y in zip(q, v2)]
        v3 = [x + hh * y for x, y in zip(v, a2)]
        c3 = [e2 * x + hh * y for e2, x, y in zip(E2, c, g2)]
        _, g3, t3 = self._stage(u, v3, c3)
        if modes is not None:
            self._hold(held, u if self.motor is None else c3, v3, t3)
        a3 = self._accel(q3, v3, t3)
        q4 = [x + h * y for x, y in zip(q, v3)]
        v4 = [x + h * y for x, y in zip(v, a3)]
        c4 = [e * x + h * e2 * y for e, e2, x, y in zip(E, E2, c, g3)]
        _, g4, t4 = self._stage(u, v4, c4)
        if modes is not None:
            self._hold(held, u if self.motor is None else c4, v4, t4)
        a4 = self._accel(q4, v4, t4)

        def rk(x0: list[float], *ks: list[float]) -> list[float]:
            return [
                x + h / 6.0 * (k1 + 2.0 * k2 + 2.0 * k3 + k4) for x, k1, k2, k3, k4 in zip(x0, *ks)
            ]

        qn, vn = rk(q, v, v2, v3, v4), rk(v, a1, a2, a3, a4)
        if modes is not None:
            for j, mode in enumerate(modes):
                if mode == STUCK:
                    qn[j], vn[j] = q[j], 0.0
                elif mode == SLIDING and vn[j] * v[j] < 0.0:
                    vn[j] = 0.0
        if self.motor is not None:
            # the mean current over the step from the stage currents, i_k first: c is
            # self.i, so this comes before i is advanced
            self.mean_current[:] = [
                (w + 2.0 * x + 2.0 * y + z) / 6.0 for w, x, y, z in zip(c, c2, c3, c4)
            ]
            self.i[:] = [
                e * x + h / 6.0 * (e * k1 + 2.0 * e2 * (k2 + k3) + k4)
                for e, e2, x, k1, k2, k3, k4 in zip(E, E2, c, g1, g2, g3, g4)
            ]
        self.voltage[:] = V1
        self.torque[:] = [(p + 2.0 * r + 2.0 * s + w) / 6.0 for p, r, s, w in zip(t1, t2, t3, t4)]
        self._set_state(qn, vn)


def _views(*arrays: np.ndarray) -> Any:
    """Memoryviews on float64 arrays: element writes through them are about twice as fast
    as through numpy (the loops write per joint)."""
    return tuple(memoryview(a) for a in arrays)  # type: ignore[arg-type]


__all__ = [
    "FRICTION_LAWS",
    "INTEGRATORS",
    "STICK_VELOCITY",
    "DriveJoint",
    "MotorJoint",
    "Plant",
    "PlantSpec",
    "TorqueJoint",
]
