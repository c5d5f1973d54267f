"""The true plant: drive → DC motors → rigid body, with its state (q, q̇, i).

Eq. (12) of the paper with the motor of :mod:`smcvel_pin.actuators`:

    L di/dt = V − R i − Kb q̇,     V = drive(command, q̇)
    (M'(q) + Jm) q̈ + C'(q, q̇) q̇ + g'(q) = Km i − B q̇

M', C', g' are those of the true-plant :class:`~smcvel_pin.robot.RobotModel` (a perturbed
copy of the nominal one); the motors' rotor inertias Jm are added to its armature.
q̈ comes from ABA. The command is held over each integration step (zero-order hold).

Integrators (``integrator=``):

- ``"euler"`` (default): semi-implicit (symplectic) Euler, q̇ₖ₊₁ = q̇ₖ + h q̈ₖ,
  qₖ₊₁ = qₖ + h q̇ₖ₊₁, with the current advanced exactly for held V and q̇ and the torque
  from the exact mean current over the step (see :mod:`smcvel_pin.actuators`).
- ``"rk4"``: classic fourth-order Runge–Kutta on (q, q̇), integrating-factor (Lawson) RK4 on
  the current; the drive is re-evaluated at every stage (an analogue amplifier).

The hot loop works on Python floats per joint: for a handful of joints that is several
times faster than numpy calls on small vectors. Both steps are compiled for the robot as
straight-line code (:mod:`smcvel_pin._unroll`), bit-for-bit the loops of
:meth:`Plant._euler_motor`, :meth:`Plant._rk4_motor` and their ideal-drive twins, which
robots with many joints (and subclasses that change a step) use.
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Any

import numpy as np
import pinocchio as pin

from . import _unroll
from . import _validation as val
from .actuators import Drive, MotorArrays, MotorParameters, decay_factors
from .exceptions import SmcvelError
from .robot import RobotModel

#: Integrators of :class:`Plant`.
INTEGRATORS = ("euler", "rk4")


class Plant:
    """The true plant with its state; advance it with :meth:`step`.

    Args:
        robot: the true rigid-body model (e.g. ``nominal.perturbed(1.5, payload=3.0)``).
        motor: motor data (default: the representative set); ignored by the ideal drive.
        drive: how commands become voltages (default: torque drive, no voltage limit).

    Attributes:
        robot: the rigid-body model actually integrated (rotor inertia added to armature).
        q, v: joint positions [rad] and velocities [rad/s] (lists, updated in place by each
            step and by reset: copy them to keep a snapshot; do not rebind them);
            qa, va: the same as numpy arrays.
        i: armature currents [A] (list, updated in place; zeros for the ideal drive).
        voltage, mean_current, torque: V [V], ī [A] and the joint torque [N·m] applied over
            the last step (copies); voltage_current: [V..., ī...] (updated in place).
    """

    def __init__(
        self,
        robot: RobotModel,
        motor: MotorParameters | None = None,
        drive: Drive | None = None,
    ) -> None:
        self.drive = drive if drive is not None else Drive()
        if not isinstance(self.drive, Drive):
            raise val.InvalidInputError(f"drive must be a Drive, got {self.drive!r}")
        self.motor_parameters = motor if motor is not None else MotorParameters()
        if not isinstance(self.motor_parameters, MotorParameters):
            raise val.InvalidInputError(f"motor must be a MotorParameters, got {motor!r}")
        n = robot.nv
        self.n = n
        self.motor: MotorArrays | None = None
        if self.drive.uses_motor:
            self.motor = self.motor_parameters.for_joints(n)
            robot = robot.perturbed(armature=robot.armature + self.motor.rotor_inertia)
        self.robot = robot
        self._model = robot.model
        self._data = robot.model.createData()
        self.h: float | None = None
        self.integrator = "euler"
        self.step = self._unconfigured
        self.reset(np.zeros(n), np.zeros(n))

    # ------------------------------------------------------------------ state
    def reset(self, q0: Any, v0: Any, i0: Any = None) -> None:
        """Set the state: positions [rad], velocities [rad/s], currents [A] (default 0)."""
        n = self.n
        owner = f"the plant has nv = {n}"
        q = val.vector(q0, n, "q0", owner).tolist()
        v = val.vector(v0, n, "v0", owner).tolist()
        i = [0.0] * n if i0 is None else val.vector(i0, n, "i0", owner).tolist()
        if not self.drive.uses_motor and any(i):
            raise val.InvalidInputError("the ideal drive has no motor: i0 must be zero")
        if not hasattr(self, "q"):
            # created once: the step function holds on to these, every reset writes into them
            self.q, self.v, self.i = [0.0] * n, [0.0] * n, [0.0] * n
            self.qa, self.va = np.zeros(n), np.zeros(n)
            # element writes through a memoryview are about twice as fast as through numpy
            self._mq = val.element_view(self.qa)
            self._mv = val.element_view(self.va)
            # [V_1..V_n, ī_1..ī_n] of the last step, updated in place (one list: one copy a step)
            self.voltage_current = [0.0] * (2 * n)
            self._tau_a = np.zeros(n)  # joint torque over the last step, also ABA's input
            self._mt = val.element_view(self._tau_a)
        self.q[:], self.v[:], self.i[:] = q, v, i
        self.qa[:], self.va[:] = q, v
        self.voltage_current[:] = [0.0] * (2 * n)
        self._tau_a[:] = 0.0

    def configure(self, step: float, integrator: str = "euler") -> None:
        """Fix the integration step h [s] and the integrator before stepping."""
        self.h = val.scalar(step, "step", minimum=0.0, strict=True, unit="s")
        self.integrator = val.choice(integrator, "integrator", INTEGRATORS)
        h = self.h
        n = self.n
        self._qs = np.zeros(n)
        self._vs = np.zeros(n)
        if self.motor is not None:
            m = self.motor
            a_u, b_v = self.drive.voltage_coefficients(m)
            full, half, mean = decay_factors(h, m)
            lim = self.drive.voltage_limit
            # per joint: (a_u, b_v, Kb, 1/R, 1/L, Km, B, e^-hR/L, e^-hR/2L, mean factor)
            self._joint = [
                (
                    float(a_u[j]),
                    float(b_v[j]),
                    float(m.back_emf[j]),
                    1.0 / float(m.resistance[j]),
                    1.0 / float(m.inductance[j]),
                    float(m.torque_constant[j]),
                    float(m.friction[j]),
                    full[j],
                    half[j],
                    mean[j],
                )
                for j in range(n)
            ]
            self._limit = float("inf") if lim is None else float(lim)
            self._clip = lim is not None
            # the Euler step's per-joint constants: a_u, b_v, Kb, 1/R, Km, B, decay, mean, and
            # where ī_j goes in voltage_current
            self._euler_joint = [
                (p[0], p[1], p[2], p[3], p[5], p[6], p[7], p[9], n + j)
                for j, p in enumerate(self._joint)
            ]
        self._mqs, self._mvs = val.element_view(self._qs), val.element_view(self._vs)
        drive = "motor" if self.motor is not None else "ideal"
        if self.integrator == "euler":
            loops: tuple[str, ...] = ("_euler_motor", "_euler_ideal", "_advance")
            compiled = self._straight_line_euler
        else:
            loops = ("_rk4_motor", "_rk4_ideal", "_motor_stage", "_accel", "_set_state")
            compiled = self._straight_line_rk4
        # straight-line code for the robot, unless a subclass changed the step's methods
        own = all(getattr(type(self), name) is getattr(Plant, name) for name in loops)
        if own and _unroll.enabled(n):
            self.step = compiled()
        else:
            self.step = getattr(self, f"_{self.integrator}_{drive}")

    def _straight_line_euler(self) -> Callable[[list[float]], None]:
        """:meth:`_euler_motor` (or :meth:`_euler_ideal`) with the joint loops unrolled: the
        same operations in the same order, the step's constants as literals."""
        if self.motor is not None:
            clip = ["Vj = {lim} if Vj > {lim} else (-{lim} if Vj < -{lim} else Vj)"]
            drive = [
                "vj = v[{j}]",
                "Vj = {a_u} * u[{j}] + {b_v} * vj",
                *(clip if self._clip else []),
                "i_inf = (Vj - {kb} * vj) * {inv_r}",
                "d = cur[{j}] - i_inf",
                "cur[{j}] = i_inf + d * {decay}",
                "ij = i_inf + d * {mean}",
                "vi[{j}] = Vj",
                "vi[{jn}] = ij",
                "mt[{j}] = {km} * ij - {b} * vj",
            ]
            keys = ("a_u", "b_v", "kb", "inv_r", "km", "b", "decay", "mean", "jn")
            joints: list[dict[str, Any]] = [
                dict(zip(keys, p, strict=True)) for p in self._euler_joint
            ]
            if self._clip:
                joints = [{**c, "lim": self._limit} for c in joints]
        else:
            drive = ["mt[{j}] = u[{j}]"]
            joints = [{} for _ in range(self.n)]
        joints = [{**c, "h": self.h} for c in joints]
        return _unroll.straight_line(
            "euler_step",
            "u",
            [
                drive,
                "acc = aba(model, data, qa, va, tau_a).tolist()",
                [
                    "w = v[{j}] + {h} * acc[{j}]",
                    "x = q[{j}] + {h} * w",
                    "v[{j}] = w",
                    "q[{j}] = x",
                    "mv[{j}] = w",
                    "mq[{j}] = x",
                ],
            ],
            joints,
            self._step_objects(),
        )

    def _straight_line_rk4(self) -> Callable[[list[float]], None]:
        """:meth:`_rk4_motor` (or :meth:`_rk4_ideal`) with the joint loops unrolled: the
        same operations in the same order, the step's constants as literals."""
        h = self.h
        assert h is not None
        n, motor = self.n, self.motor is not None
        clip = motor and self._clip
        consts: list[dict[str, Any]] = [{"h": h, "hh": 0.5 * h, "h6": h / 6.0} for _ in range(n)]
        if motor:
            keys = ("a_u", "b_v", "kb", "inv_r", "inv_l", "km", "b", "e", "e2")
            consts = [
                {**c, **dict(zip(keys, p[:9], strict=True)), "jn": n + j}
                for j, (c, p) in enumerate(zip(consts, self._joint, strict=True))
            ]
            if clip:
                consts = [{**c, "lim": self._limit} for c in consts]

        def volts(x: str) -> str:  # V of _motor_stage at joint speed x
            raw = f"{{a_u}} * u[{{j}}] + {{b_v}} * {x}"
            return f"min(max({raw}, -{{lim}}), {{lim}})" if clip else raw

        def stage(k: int, qk: str, vk: str, ck: str) -> list[str | list[str]]:
            """Stage k at (qk, vk, ck): g_k, τ_k (_motor_stage), then a_k from ABA (_accel)."""
            drive = [
                f"V = {volts(vk)}",
                f"g{k}_{{j}} = (V - {{kb}} * {vk}) * {{inv_l}}",
                f"t{k}_{{j}} = {{km}} * {ck} - {{b}} * {vk}",
                f"mt[{{j}}] = t{k}_{{j}}",
            ]
            return [
                [
                    *(drive if motor else ["mt[{j}] = u[{j}]"]),
                    f"mqs[{{j}}] = {qk}",
                    f"mvs[{{j}}] = {vk}",
                ],
                f"a{k} = aba(model, data, qs, vs, tau_a).tolist()",
            ]

        # the state of stages 2-4 from the derivatives of the stage before
        updates = [
            (
                "q[{j}] + {hh} * v[{j}]",
                "v[{j}] + {hh} * a1[{j}]",
                "{e2} * (cur[{j}] + {hh} * g1_{j})",
            ),
            (
                "q[{j}] + {hh} * v2_{j}",
                "v[{j}] + {hh} * a2[{j}]",
                "{e2} * cur[{j}] + {hh} * g2_{j}",
            ),
            (
                "q[{j}] + {h} * v3_{j}",
                "v[{j}] + {h} * a3[{j}]",
                "{e} * cur[{j}] + {h} * {e2} * g3_{j}",
            ),
        ]
        body: list[str | list[str]] = [["V1_{j} = " + volts("v[{j}]")]] if motor else []
        body += stage(1, "q[{j}]", "v[{j}]", "cur[{j}]")
        for k, (qk, vk, ck) in enumerate(updates, start=2):
            lines = [f"q{k}_{{j}} = {qk}", f"v{k}_{{j}} = {vk}"]
            body += [lines + ([f"c{k}_{{j}} = {ck}"] if motor else [])]
            body += stage(k, f"q{k}_{{j}}", f"v{k}_{{j}}", f"c{k}_{{j}}")
        final = [
            "cn = {e} * cur[{j}] + {h6} * ({e} * g1_{j} + 2.0 * {e2} * (g2_{j} + g3_{j}) + g4_{j})",
            "vi[{j}] = V1_{j}",
            "vi[{jn}] = (cur[{j}] + 2.0 * c2_{j} + 2.0 * c3_{j} + c4_{j}) / 6.0",
            "mt[{j}] = (t1_{j} + 2.0 * t2_{j} + 2.0 * t3_{j} + t4_{j}) / 6.0",
            "cur[{j}] = cn",
        ]
        body.append(
            [
                "qn = q[{j}] + {h6} * (v[{j}] + 2.0 * v2_{j} + 2.0 * v3_{j} + v4_{j})",
                "vn = v[{j}] + {h6} * (a1[{j}] + 2.0 * a2[{j}] + 2.0 * a3[{j}] + a4[{j}])",
                *(final if motor else ["mt[{j}] = u[{j}]"]),
                "q[{j}] = qn",
                "v[{j}] = vn",
                "mq[{j}] = qn",
                "mv[{j}] = vn",
            ]
        )
        return _unroll.straight_line("rk4_step", "u", body, consts, self._step_objects())

    def _step_objects(self) -> dict[str, Any]:
        """What the straight-line steps work on (all updated in place, never rebound)."""
        return {
            "q": self.q,
            "v": self.v,
            "cur": self.i,
            "vi": self.voltage_current,
            "qa": self.qa,
            "va": self.va,
            "mq": self._mq,
            "mv": self._mv,
            "qs": self._qs,
            "vs": self._vs,
            "mqs": self._mqs,
            "mvs": self._mvs,
            "mt": self._mt,
            "tau_a": self._tau_a,
            "aba": pin.aba,
            "model": self._model,
            "data": self._data,
        }

    #: Advance one step h with the command u (a list of floats) held; set by configure().
    step: Callable[[list[float]], None]

    def _unconfigured(self, u: list[float]) -> None:
        raise SmcvelError("Plant.configure(step, integrator) must be called before step()")

    @property
    def voltage(self) -> list[float]:
        """Armature voltage applied over the last step [V] (a copy)."""
        return self.voltage_current[: self.n]

    @property
    def mean_current(self) -> list[float]:
        """Mean armature current over the last step [A] (a copy)."""
        return self.voltage_current[self.n :]

    @property
    def torque(self) -> list[float]:
        """Joint torque applied over the last step [N·m] (a copy)."""
        out: list[float] = self._tau_a.tolist()
        return out

    def outputs(self, u: list[float]) -> tuple[list[float], list[float]]:
        """(V, τ) the drive and motors apply at the current state for command u, no step."""
        if self.h is None:
            raise SmcvelError("Plant.configure(step, integrator) must be called first")
        if self.motor is None:
            return [0.0] * self.n, [float(x) for x in u]
        V, _, tau = self._motor_stage(u, self.v, self.i)
        return V, tau

    # ------------------------------------------------------------------ energy
    def mechanical_energy(self) -> float:
        """Kinetic (rotors included) plus gravitational energy of the current state [J]."""
        return self.robot.kinetic_energy(self.q, self.v) + self.robot.potential_energy(self.q)

    # ------------------------------------------------------------------ integrators
    def _advance(self, acc: list[float]) -> None:
        """Semi-implicit Euler update of (q, q̇) from q̈, in place (numpy mirrors too)."""
        h, q, v, mq, mv = self.h, self.q, self.v, self._mq, self._mv
        assert h is not None
        j = 0
        for aj in acc:
            w = v[j] + h * aj
            x = q[j] + h * w
            v[j] = w
            q[j] = x
            mv[j] = w
            mq[j] = x
            j += 1

    def _euler_motor(self, u: list[float]) -> None:
        lim, clip = self._limit, self._clip
        v, cur, vi, mt = self.v, self.i, self.voltage_current, self._mt
        j = 0
        for a_u, b_v, kb, inv_r, km, b, decay, mean, jn in self._euler_joint:
            vj = v[j]
            Vj = a_u * u[j] + b_v * vj
            if clip:
                Vj = lim if Vj > lim else (-lim if Vj < -lim else Vj)
            i_inf = (Vj - kb * vj) * inv_r
            d = cur[j] - i_inf
            cur[j] = i_inf + d * decay
            ij = i_inf + d * mean
            vi[j] = Vj
            vi[jn] = ij
            mt[j] = km * ij - b * vj
            j += 1
        self._advance(pin.aba(self._model, self._data, self.qa, self.va, self._tau_a).tolist())

    def _euler_ideal(self, u: list[float]) -> None:
        mt = self._mt
        j = 0
        for x in u:
            mt[j] = x
            j += 1
        self._advance(pin.aba(self._model, self._data, self.qa, self.va, self._tau_a).tolist())

    def _accel(self, q: list[float], v: list[float], tau: list[float]) -> list[float]:
        qs, vs, ta = self._qs, self._vs, self._tau_a
        qs[:] = q
        vs[:] = v
        ta[:] = tau
        out: list[float] = pin.aba(self._model, self._data, qs, vs, ta).tolist()
        return out

    def _motor_stage(
        self, u: list[float], v: list[float], cur: list[float]
    ) -> tuple[list[float], list[float], list[float]]:
        """(V, di/dt forcing (V − Kb q̇)/L, τ) at one stage."""
        lim = self._limit
        V, g, tau = [], [], []
        j = 0
        for a_u, b_v, kb, _inv_r, inv_l, km, b, *_ in self._joint:
            vj = v[j]
            Vj = min(max(a_u * u[j] + b_v * vj, -lim), lim)
            V.append(Vj)
            g.append((Vj - kb * vj) * inv_l)
            tau.append(km * cur[j] - b * vj)
            j += 1
        return V, g, tau

    def _rk4_motor(self, u: list[float]) -> None:
        h = self.h
        assert h is not None
        hh = 0.5 * h
        q, v, c = self.q, self.v, self.i
        E = [p[7] for p in self._joint]  # e^(-hR/L)
        E2 = [p[8] for p in self._joint]  # e^(-hR/2L)
        # stage 1
        V1, g1, t1 = self._motor_stage(u, v, c)
        a1 = self._accel(q, v, t1)
        q2 = [x + hh * y for x, y in zip(q, v)]
        v2 = [x + hh * y for x, y in zip(v, a1)]
        c2 = [e2 * (x + hh * y) for e2, x, y in zip(E2, c, g1)]
        _, g2, t2 = self._motor_stage(u, v2, c2)
        a2 = self._accel(q2, v2, t2)
        q3 = [x + hh * y for x, y in zip(q, v2)]
        v3 = [x + hh * y for x, y in zip(v, a2)]
        c3 = [e2 * x + hh * y for e2, x, y in zip(E2, c, g2)]
        _, g3, t3 = self._motor_stage(u, v3, c3)
        a3 = self._accel(q3, v3, t3)
        q4 = [x + h * y for x, y in zip(q, v3)]
        v4 = [x + h * y for x, y in zip(v, a3)]
        c4 = [e * x + h * e2 * y for e, e2, x, y in zip(E, E2, c, g3)]
        _, g4, t4 = self._motor_stage(u, v4, c4)
        a4 = self._accel(q4, v4, t4)
        h6 = h / 6.0
        qn = [
            x + h6 * (k1 + 2.0 * k2 + 2.0 * k3 + k4) for x, k1, k2, k3, k4 in zip(q, v, v2, v3, v4)
        ]
        vn = [
            x + h6 * (k1 + 2.0 * k2 + 2.0 * k3 + k4) for x, k1, k2, k3, k4 in zip(v, a1, a2, a3, a4)
        ]
        cn = [
            e * x + h6 * (e * k1 + 2.0 * e2 * (k2 + k3) + k4)
            for e, e2, x, k1, k2, k3, k4 in zip(E, E2, c, g1, g2, g3, g4)
        ]
        mean = [(w + 2.0 * x + 2.0 * y + z) / 6.0 for w, x, y, z in zip(c, c2, c3, c4)]
        self.voltage_current[:] = V1 + mean
        self._tau_a[:] = [(p + 2.0 * r + 2.0 * s + w) / 6.0 for p, r, s, w in zip(t1, t2, t3, t4)]
        self.i[:] = cn
        self._set_state(qn, vn)

    def _rk4_ideal(self, u: list[float]) -> None:
        h = self.h
        assert h is not None
        hh = 0.5 * h
        q, v = self.q, self.v
        a1 = self._accel(q, v, u)
        q2 = [x + hh * y for x, y in zip(q, v)]
        v2 = [x + hh * y for x, y in zip(v, a1)]
        a2 = self._accel(q2, v2, u)
        q3 = [x + hh * y for x, y in zip(q, v2)]
        v3 = [x + hh * y for x, y in zip(v, a2)]
        a3 = self._accel(q3, v3, u)
        q4 = [x + h * y for x, y in zip(q, v3)]
        v4 = [x + h * y for x, y in zip(v, a3)]
        a4 = self._accel(q4, v4, u)
        h6 = h / 6.0
        qn = [
            x + h6 * (k1 + 2.0 * k2 + 2.0 * k3 + k4) for x, k1, k2, k3, k4 in zip(q, v, v2, v3, v4)
        ]
        vn = [
            x + h6 * (k1 + 2.0 * k2 + 2.0 * k3 + k4) for x, k1, k2, k3, k4 in zip(v, a1, a2, a3, a4)
        ]
        self._tau_a[:] = u
        self._set_state(qn, vn)

    def _set_state(self, q: list[float], v: list[float]) -> None:
        self.q[:] = q
        self.v[:] = v
        self.qa[:] = q
        self.va[:] = v
