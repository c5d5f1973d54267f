"""Bound estimation: eqs. (33)-(34) from the exact modelling error over a set of true plants.

The uncertainty f of eq. (28) (:mod:`smcvel_pin.design.modelling_error`) is evaluated over

- true plants x sampled from the uncertainty set, the robustness studies' specification
  (:mod:`smcvel_pin.design.uncertainty`: corners and a Latin hypercube), and
- motions along the reference with tracking errors inside a tube (:class:`Tube`):
  q = q0 + ψ_d(t) − ξ, q̇ = q̇_d(t) − q̃̇, q̈ = q̈_d(t) − q̃̈, q⃛ = q⃛_d(t), at stratified
  times t of the trip, with |q̃̇_j| ≤ ē, |ξ_j| ≤ ξ̄, |q̃̈_j| ≤ ā (the first error of every
  (plant, time) is zero, then alternately a random corner of the tube and a uniform draw).

Then

    ‖f‖ ≤ α₁ + β₁ ‖q̃̇‖ + γ₁ ‖ξ‖                                                (33)

is fitted as the smallest bound covering every sample: the linear program

    minimise  Σ_k (α₁ + β₁ ‖q̃̇_k‖ + γ₁ ‖ξ_k‖)
    subject to α₁ + β₁ ‖q̃̇_k‖ + γ₁ ‖ξ_k‖ ≥ ‖f_k‖,   α₁, β₁, γ₁ ≥ 0

(``scipy.optimize.linprog``, HiGHS). Eq. (34) adds β₁ > sup ‖M̂⁻¹ ∂(ΔC q̇)/∂q̇‖, taken here
as the sampled sup of the spectral norm of ∂f/∂q̇; the bound keeps the larger β₁, and a
floor of 1e-9 on β₁ and γ₁ (eq. 34 asks for > 0).

A worst-case search then starts ``scipy.optimize.minimize`` (Powell, within the set and
the tube) from the samples closest to the bound, over (x, t, q̃̇, ξ, q̃̈), maximising
‖f‖ − bound. If it finds a larger value than the samples did, α₁ is raised by the excess
(reported). The same kind of search looks for the extreme gains |λ| of G = M′⁻¹ κ M̂ that the
boundary-layer design needs. A share of the plants is held back from the fit and used to
report coverage of unseen samples.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import asdict, dataclass, field
from typing import Any, NamedTuple

import numpy as np
from scipy.interpolate import CubicHermiteSpline
from scipy.optimize import linprog, minimize

from .. import _validation as val
from ..exceptions import InvalidInputError
from ..model.robot import RobotModel
from ..sim.references import Reference
from .modelling_error import ModellingError
from .uncertainty import PlantFamily, plant_family

_FLOOR = 1e-9


@val.known_keywords
@dataclass(frozen=True)
class Tube:
    """Tracking errors the bounds hold for, per joint.

    Attributes:
        velocity_error: ē, bound on |q̃̇_j| [rad/s], > 0.
        position_error: ξ̄, bound on |ξ_j| [rad], > 0.
        acceleration_error: ā, bound on |q̃̈_j| [rad/s²], >= 0 (default 3 = C ē with the
            paper's C = 60 1/s: on the surface s = 0, q̃̈ = −C q̃̇).
    """

    velocity_error: float = 0.05
    position_error: float = 0.01
    acceleration_error: float = 3.0

    def __post_init__(self) -> None:
        for name, unit in (("velocity_error", "rad/s"), ("position_error", "rad")):
            x = val.scalar(getattr(self, name), f"tube {name}", minimum=0.0, unit=unit)
            if x == 0.0:
                raise InvalidInputError(
                    f"tube {name} = 0 {unit} is a tube of zero size: eq. 33 needs errors to "
                    "fit β₁ and γ₁; give a bound > 0"
                )
            object.__setattr__(self, name, x)
        a = val.scalar(self.acceleration_error, "tube acceleration_error", minimum=0.0)
        object.__setattr__(self, "acceleration_error", a)


@val.known_keywords
class WorstCase(NamedTuple):
    """What the worst-case search found.

    Attributes:
        excess: largest ‖f‖ − bound found [rad/s²] (≤ 0: no sample was missed).
        sample_excess: the same over the samples (0 for the fit, by construction).
        f_norm: ‖f‖ at that point [rad/s²].
        plant: the plant's quantities there (name → value).
        time: the reference time [s].
        evaluations: evaluations of f made by the search.
        raised: whether α₁ was raised to cover what it found.
    """

    excess: float
    sample_excess: float
    f_norm: float
    plant: dict[str, float]
    time: float
    evaluations: int
    raised: bool


@val.known_keywords
@dataclass(frozen=True)
class UncertaintyBounds:
    """Eq. (33)'s bounds over a set of true plants, with what the design needs besides.

    Attributes:
        alpha1, beta1, gamma1: the bounds of eq. (33) [rad/s²], [1/s], [1/s²] (LP fit,
            α₁ raised by the worst-case search if it found more, β₁ at least eq. 34's).
        fit: (α₁, β₁, γ₁) of the linear program alone.
        sup_f: sup ‖f‖ over the samples and the search [rad/s²] (eq. 34: α₁ > sup ‖f‖).
        beta1_derivative: sampled sup ‖∂f/∂q̇‖ [1/s] (eq. 34).
        samples, plants: samples and plants of the fit; held_back: held-back samples.
        held_back_covered: share of the held-back samples under the bound (1.0 = all).
        held_back_worst_ratio: largest ‖f‖ / bound over the held-back samples.
        search: the worst-case search (:class:`WorstCase`).
        loop_gain: (min, max) of |λ(M′⁻¹ κ M̂)| over the samples and the search.
        loop_gain_phase: largest |arg λ| [deg] (0 when κ is the same on every joint).
        time_constant: (min, max) of the motors' L/R over the plants [s].
        tube: the tube of tracking errors.
        nv: the number of joints.
        sensing_delay: the largest sensing delay of the set [controller periods].
        description: the set, the reference and the sampling (for the design file).
    """

    alpha1: float
    beta1: float
    gamma1: float
    fit: tuple[float, float, float]
    sup_f: float
    beta1_derivative: float
    samples: int
    plants: int
    held_back: int
    held_back_covered: float
    held_back_worst_ratio: float
    search: WorstCase
    loop_gain: tuple[float, float]
    loop_gain_phase: float
    time_constant: tuple[float, float]
    tube: Tube
    nv: int = 1
    sensing_delay: int = 0
    description: dict[str, Any] = field(default_factory=dict)

    def bound(self, velocity_error_norm: Any, position_error_norm: Any) -> Any:
        """α₁ + β₁ ‖q̃̇‖ + γ₁ ‖ξ‖ [rad/s²] (eq. 33), elementwise on arrays of norms."""
        return (
            self.alpha1
            + self.beta1 * np.asarray(velocity_error_norm)
            + self.gamma1 * (np.asarray(position_error_norm))
        )

    def as_dict(self) -> dict[str, Any]:
        out = asdict(self)
        out["search"] = self.search._asdict()
        return out


class _Motions:
    """Reference-plus-tube motions: builds (q, q̇, q̈, q⃛, q̃̇, ξ) from times and unit errors.

    ψ_d comes from a table of the trip at 1 ms steps (``Reference.table``) through its cubic
    Hermite interpolant with q̇_d as the slope (error ~1e-11 rad for the paper's profile);
    q⃛_d is the central difference of q̈_d over ±10 µs.
    """

    def __init__(self, reference: Reference, q0: np.ndarray, duration: float, tube: Tube):
        self.reference, self.q0, self.duration, self.tube = reference, q0, duration, tube
        grid = np.linspace(0.0, duration, max(2, math.ceil(duration / 1e-3) + 1))
        tab = reference.table(grid)
        self._psi = CubicHermiteSpline(grid, tab[:, 2], tab[:, 0], axis=0)

    def psi(self, t: np.ndarray) -> np.ndarray:
        """ψ_d(t) [rad], shape (K, n)."""
        return np.asarray(self._psi(np.clip(t, 0.0, self.duration)))

    def at(self, t: np.ndarray, units: np.ndarray) -> list[tuple[np.ndarray, ...]]:
        """units: (K, 3, n) in [−1, 1] (velocity, position, acceleration errors)."""
        ref, tube = self.reference, self.tube
        eps = 1e-5
        vel, acc = ref.velocity_and_acceleration(t)
        jerk = (ref.acceleration(t + eps) - ref.acceleration(t - eps)) / (2 * eps)
        e = units[:, 0] * tube.velocity_error
        xi = units[:, 1] * tube.position_error
        ea = units[:, 2] * tube.acceleration_error
        q = self.q0 + self.psi(t) - xi
        return list(zip(q, vel - e, acc - ea, jerk, e, xi, strict=True))


def _unit_errors(rng: np.random.Generator, count: int, n: int) -> np.ndarray:
    """(count, 3, n): zero first, then a random corner, then a uniform draw, alternately."""
    out = np.zeros((count, 3, n))
    for k in range(1, count):
        out[k] = rng.choice([-1.0, 1.0], size=(3, n)) if k % 2 else rng.uniform(-1, 1, (3, n))
    return out


class _Evaluator:
    """f and the loop gains for plants of a family, with the plants' error models cached."""

    def __init__(self, nominal: RobotModel, family: PlantFamily, motions: _Motions) -> None:
        self.nominal, self.family, self.motions = nominal, family, motions
        self._cache: dict[bytes, ModellingError] = {}
        self.evaluations = 0

    def model(self, x: np.ndarray) -> ModellingError:
        key = np.asarray(x, dtype=float).tobytes()
        me = self._cache.get(key)
        if me is None:
            if len(self._cache) > 256:
                self._cache.clear()
            me = ModellingError(self.nominal, self.family.plant(x))
            self._cache[key] = me
        return me

    def rows(self, x: np.ndarray, t: np.ndarray, units: np.ndarray) -> np.ndarray:
        """(K, 4): ‖f‖, ‖q̃̇‖, ‖ξ‖, ‖∂f/∂q̇‖₂ for one plant at K motions."""
        me = self.model(x)
        motions = self.motions.at(t, units)
        f = np.empty((len(t), me.n))
        jac = np.empty((len(t), me.n, me.n))
        for k, (q, v, a, jerk, _, _) in enumerate(motions):
            f[k], _, jac[k] = me.evaluate(q, v, a, jerk)
        e = units[:, 0] * self.motions.tube.velocity_error
        xi = units[:, 1] * self.motions.tube.position_error
        self.evaluations += len(t)
        return np.column_stack(
            [
                np.linalg.norm(f, axis=1),
                np.linalg.norm(e, axis=1),
                np.linalg.norm(xi, axis=1),
                np.linalg.norm(jac, 2, axis=(1, 2)),
            ]
        )

    def gains(self, x: np.ndarray, t: np.ndarray) -> np.ndarray:
        """|λ| (K, n) and |arg λ| [rad] (K, n) of G at the reference positions, stacked."""
        me = self.model(x)
        q = self.motions.q0 + self.motions.psi(t)
        lam = np.array([me.loop_gains(qk) for qk in q])
        return np.stack([np.abs(lam), np.abs(np.angle(lam))])


def _fit(rows: np.ndarray) -> tuple[float, float, float]:
    """The linear program of eq. (33) (see the module docstring)."""
    f, e, xi = rows[:, 0], rows[:, 1], rows[:, 2]
    A = -np.column_stack([np.ones_like(e), e, xi])
    res = linprog(c=-A.sum(axis=0), A_ub=A, b_ub=-f, bounds=[(0, None)] * 3, method="highs")
    if res.status != 0:  # pragma: no cover - the LP is always feasible (α₁ = max ‖f‖)
        raise InvalidInputError(f"the bound fit (eq. 33) failed: {res.message}")
    a1, b1, g1 = (float(x) for x in res.x)
    # HiGHS meets constraints to ~1e-9 relative: close the last gap with α₁
    gap = float(np.max(f - (a1 + b1 * e + g1 * xi)))
    return a1 + max(gap, 0.0), b1, g1


def _search(
    objective: Callable[[np.ndarray], float], starts: list[np.ndarray], bounds: list[tuple]
) -> tuple[float, np.ndarray]:
    """Largest ``objective`` evaluated by bounded Powell searches from ``starts`` (the best
    point evaluated is kept: bounded Powell may end elsewhere when it starts on a bound)."""
    best: list[Any] = [-math.inf, np.asarray(starts[0], dtype=float)]

    def negative(z: np.ndarray) -> float:
        value = objective(z)
        if value > best[0]:
            best[0], best[1] = value, np.array(z, dtype=float)
        return -value

    for z0 in starts:
        minimize(
            negative,
            z0,
            method="Powell",
            bounds=bounds,
            options={"maxfev": 40 * len(z0), "xtol": 1e-3, "ftol": 1e-6},
        )
    return float(best[0]), best[1]


@val.known_keywords
def estimate_bounds(
    nominal: RobotModel,
    uncertainty: Any,
    reference: Reference,
    *,
    q0: Any = None,
    duration: float = 4.0,
    tube: Tube | None = None,
    plants: int = 48,
    times: int = 60,
    errors: int = 4,
    held_back: float = 0.2,
    search_starts: int = 4,
    seed: int = 0,
) -> UncertaintyBounds:
    """Estimate α₁, β₁, γ₁ of eq. (33) over an uncertainty set (see the module docstring).

    Args:
        nominal: the controller's model.
        uncertainty: the set, specified as for the robustness studies: a
            :class:`~smcvel_pin.studies.Study` (or its tables, a TOML file, a shipped
            study's name; :func:`~smcvel_pin.design.design_study` builds one from ranges),
            or a :class:`~smcvel_pin.design.uncertainty.PlantFamily`. Its ``[motor]`` is
            the nominal motor (the amplifier's).
        reference: the velocity reference of the trips the gains are for.
        q0: start pose [rad] (default zeros).
        duration: trip time T [s]; states are sampled along [0, T].
        tube: the tracking errors covered (default ``Tube()``).
        plants: plants sampled (the corners x = 0, x = 1 and a Latin hypercube), >= 3.
        times: reference times per plant (stratified), >= 1.
        errors: error draws per (plant, time), >= 1 (the first is zero).
        held_back: share of the sampled plants kept out of the fit, in [0, 0.5].
        search_starts: starts of each worst-case search (0: no search).
        seed: seed of every random draw.
    """
    family = plant_family(nominal, uncertainty)
    tube = tube if tube is not None else Tube()
    if not isinstance(tube, Tube):
        raise InvalidInputError(f"tube must be a Tube, got {tube!r}")
    if not isinstance(reference, Reference) or reference.nv != nominal.nv:
        raise InvalidInputError(
            f"reference must be a Reference with nv = {nominal.nv}, got {reference!r}"
        )
    T = val.scalar(duration, "duration", minimum=0.0, strict=True, unit="s")
    for name, value, low in (("plants", plants, 3), ("times", times, 1), ("errors", errors, 1)):
        if isinstance(value, bool) or not isinstance(value, int) or value < low:
            raise InvalidInputError(
                f"{name} = {value!r} is not allowed: it must be an integer >= {low}"
            )
    share = val.scalar(held_back, "held_back", minimum=0.0, maximum=0.5)
    if isinstance(search_starts, bool) or not isinstance(search_starts, int) or search_starts < 0:
        raise InvalidInputError(f"search_starts = {search_starts!r} must be an integer >= 0")
    n = nominal.nv
    start = val.vector(np.zeros(n) if q0 is None else q0, n, "q0", f"the model has nv = {n}")
    rng = np.random.default_rng(seed)
    motions = _Motions(reference, start, T, tube)
    ev = _Evaluator(nominal, family, motions)
    xs = family.sample(plants, rng)
    n_held = min(round(share * plants), plants - 2)
    # ---- the samples: per plant, stratified times × error draws
    blocks, owner_l, time_l, unit_l, gains_l, gain_tl = [], [], [], [], [], []
    for p, x in enumerate(xs):
        t = (np.arange(times) + rng.uniform(0, 1, times)) * (T / times)
        tt = np.repeat(t, errors)
        uu = np.concatenate([_unit_errors(rng, errors, n) for _ in range(times)])
        blocks.append(ev.rows(x, tt, uu))
        owner_l.append(np.full(len(tt), p))
        time_l.append(tt)
        unit_l.append(uu)
        gains_l.append(ev.gains(x, t).reshape(2, -1))
        gain_tl.append(t)
    rows, owner = np.vstack(blocks), np.concatenate(owner_l)
    sample_t, sample_u = np.concatenate(time_l), np.concatenate(unit_l)
    lam_abs, lam_arg = np.hstack(gains_l)
    gain_t = np.concatenate(gain_tl)
    in_fit = owner < plants - n_held  # the held-back plants: the last (Latin-hypercube) ones
    a1, b1, g1 = _fit(rows[in_fit])
    beta_d = float(np.max(rows[:, 3]))
    beta1 = max(b1, beta_d * (1 + 1e-9), _FLOOR)
    gamma1 = max(g1, _FLOOR)

    def excess_of(r: np.ndarray) -> Any:
        return r[..., 0] - (a1 + beta1 * r[..., 1] + gamma1 * r[..., 2])

    sample_excess = float(np.max(excess_of(rows[in_fit])))
    # ---- the worst-case search over z = (x, t/T, unit errors), from the worst fit samples
    d = family.dimension
    box = [(0.0, 1.0)] * (d + 1) + [(-1.0, 1.0)] * (3 * n)

    def point(z: np.ndarray) -> np.ndarray:
        return ev.rows(z[:d], np.array([z[d] * T]), z[d + 1 :].reshape(1, 3, n))[0]

    found, where, evals0 = -math.inf, None, ev.evaluations
    if search_starts:
        order = np.flatnonzero(in_fit)[np.argsort(-excess_of(rows[in_fit]))]
        starts = [
            np.concatenate([xs[owner[k]], [sample_t[k] / T], sample_u[k].ravel()])
            for k in order[:search_starts]
        ]
        found, where = _search(lambda z: float(excess_of(point(z))), starts, box)
    raised = found > 0.0
    alpha1 = a1 + (found * (1 + 1e-9) if raised else 0.0)
    at = None if where is None else point(where)
    search = WorstCase(
        excess=float(found),
        sample_excess=sample_excess,
        f_norm=float("nan") if at is None else float(at[0]),
        plant={} if where is None else family.quantities(where[:d]),
        time=float("nan") if where is None else float(where[d] * T),
        evaluations=ev.evaluations - evals0,
        raised=bool(raised),
    )
    # ---- the extreme loop gains |λ| (samples, then a search over (x, t) from the extremes)
    lo, hi = float(np.min(lam_abs)), float(np.max(lam_abs))
    if search_starts:
        box2 = [(0.0, 1.0)] * (d + 1)
        per_state = lam_abs.reshape(-1, n)  # row c: plant c // times at time gain_t[c]
        for sign in (1.0, -1.0):
            key = -per_state.max(axis=1) if sign > 0 else per_state.min(axis=1)
            starts2 = [np.append(xs[c // times], gain_t[c] / T) for c in np.argsort(key)[:2]]

            def gain(z: np.ndarray, sign: float = sign) -> float:
                g = ev.gains(z[:d], np.array([z[d] * T]))[0]
                return sign * float(np.max(g) if sign > 0 else np.min(g))

            best, _ = _search(gain, starts2, box2)
            hi, lo = (max(hi, best), lo) if sign > 0 else (hi, min(lo, -best))
    final = rows[:, 0] - excess_of(rows) + (alpha1 - a1)
    held = ~in_fit
    covered = float(np.mean(rows[held, 0] <= final[held])) if held.any() else 1.0
    ratio = float(np.max(rows[held, 0] / final[held])) if held.any() else 0.0
    taus = [family.plant(x).motor.for_joints(n).time_constant for x in xs]
    return UncertaintyBounds(
        alpha1=float(alpha1),
        beta1=float(beta1),
        gamma1=float(gamma1),
        fit=(a1, b1, g1),
        sup_f=max(float(np.max(rows[:, 0])), 0.0 if at is None else float(at[0])),
        beta1_derivative=beta_d,
        samples=int(in_fit.sum()),
        plants=plants - n_held,
        held_back=int(held.sum()),
        held_back_covered=covered,
        held_back_worst_ratio=ratio,
        search=search,
        loop_gain=(lo, hi),
        loop_gain_phase=float(np.degrees(np.max(lam_arg))),
        time_constant=(float(np.min(taus)), float(np.max(taus))),
        tube=tube,
        nv=n,
        sensing_delay=family.delay,
        description={
            **family.describe(),
            "robot": nominal.name,
            "reference": reference.describe(),
            "duration": T,
            "q0": start.tolist(),
            "sampling": {"plants": plants, "times": times, "errors": errors, "seed": seed},
        },
    )


__all__ = ["Tube", "UncertaintyBounds", "WorstCase", "estimate_bounds"]
