"""Joint-velocity references q̇_d(t), with q̈_d(t) and ψ_d(t) = ∫₀ᵗ q̇_d.

The velocity controller of eqs. (4)-(6) needs, at every control instant, the desired
velocity q̇_d, its derivative q̈_d (in r = q̈_d + Kv q̇_d + Ki ψ_d) and its integral ψ_d.
A :class:`Reference` gives all three on an array of times, vectorized.

- :class:`PaperReference`: the profile of Sec. VIII-A, with its analytic derivative.
- :class:`CallableReference`: any function of time (vectorized or scalar).
- :class:`SampledReference`: samples interpolated by a cubic spline, which is
  differentiated and integrated exactly.

Integrals without a closed form are computed by composite 5-point Gauss–Legendre
quadrature on each interval between requested times (subdivided to at most
``max_quadrature_step``), accurate to round-off for smooth profiles.
"""

from __future__ import annotations

from abc import ABC, abstractmethod
from collections import OrderedDict
from collections.abc import Callable
from typing import Any, NamedTuple

import numpy as np
from scipy.interpolate import CubicSpline

from .. import _validation as val
from ..exceptions import DimensionError, InvalidInputError

_GL_NODES, _GL_WEIGHTS = np.polynomial.legendre.leggauss(5)


@val.known_keywords
class ReferenceSample(NamedTuple):
    """The reference at one instant, as numpy vectors of nv entries."""

    velocity: np.ndarray  # q̇_d [rad/s]
    acceleration: np.ndarray  # q̈_d [rad/s²]
    integral: np.ndarray  # ψ_d = ∫ q̇_d [rad]


def _times(t: Any) -> np.ndarray:
    arr = np.atleast_1d(np.asarray(t, dtype=np.float64))
    if arr.ndim != 1:
        raise InvalidInputError(f"times must be a 1-D array, got shape {arr.shape}")
    if not np.all(np.isfinite(arr)):
        raise InvalidInputError("times must be finite")
    return arr


@val.known_keywords
class Reference(ABC):
    """A desired joint-velocity profile for ``nv`` joints.

    Subclasses implement :meth:`velocity` and :meth:`acceleration` (vectorized over an
    array of K times, returning (K, nv) arrays); :meth:`integral` defaults to Gauss–Legendre
    quadrature of :meth:`velocity` from t = 0.
    """

    #: longest sub-interval of the quadrature in [s]
    max_quadrature_step: float = 1e-3
    #: the last time [s] the profile is defined for (None: every t >= 0); simulate()
    #: refuses a longer trip
    end: float | None = None

    def __init__(self, nv: int) -> None:
        if not isinstance(nv, int | np.integer) or nv < 1:
            raise InvalidInputError(f"nv = {nv!r} is not allowed: it must be an integer >= 1")
        self.nv = int(nv)

    @abstractmethod
    def velocity(self, t: Any) -> np.ndarray:
        """q̇_d at the times t, shape (K, nv), in [rad/s]."""

    @abstractmethod
    def acceleration(self, t: Any) -> np.ndarray:
        """q̈_d at the times t, shape (K, nv), in [rad/s²]."""

    def integral(self, t: Any) -> np.ndarray:
        """ψ_d(t) = ∫₀ᵗ q̇_d(σ) dσ at the times t (any order), shape (K, nv), in [rad]."""
        t = _times(t)
        order = np.argsort(t, kind="stable")
        ts = t[order]
        pieces = np.zeros((len(ts), self.nv))
        if len(ts):
            pieces[:1] = self._quad(np.zeros(1), ts[:1])
            pieces[1:] = self._quad(ts[:-1], ts[1:])
        out = np.empty_like(pieces)
        out[order] = np.cumsum(pieces, axis=0)
        return out

    def _quad(self, a: np.ndarray, b: np.ndarray) -> np.ndarray:
        """∫ q̇_d over each [a_k, b_k]: composite 5-point Gauss–Legendre, sub-intervals of at
        most ``max_quadrature_step``."""
        out = np.zeros((len(a), self.nv))
        if not len(a):
            return out
        parts = np.maximum(1, np.ceil(np.abs(b - a) / self.max_quadrature_step)).astype(int)
        for m in np.unique(parts):
            sel = parts == m
            frac = np.arange(int(m) + 1) / m
            edges = a[sel, None] + (b[sel] - a[sel])[:, None] * frac[None, :]
            lo, hi = edges[:, :-1], edges[:, 1:]
            half = 0.5 * (hi - lo)
            nodes = 0.5 * (hi + lo)[..., None] + half[..., None] * _GL_NODES  # (K, m, 5)
            # C order, as einsum's summation order follows the memory layout
            f = np.ascontiguousarray(self.velocity(nodes.ravel())).reshape(*nodes.shape, self.nv)
            out[sel] = np.einsum("kmpj,p,km->kj", f, _GL_WEIGHTS, half)
        return out

    def sample(self, t: float) -> ReferenceSample:
        """The reference at one instant t in [s]."""
        ts = np.array([val.scalar(t, "t")])
        return ReferenceSample(self.velocity(ts)[0], self.acceleration(ts)[0], self.integral(ts)[0])

    def velocity_and_acceleration(self, t: Any) -> tuple[np.ndarray, np.ndarray]:
        """(q̇_d, q̈_d) at the times t; subclasses may share work between the two."""
        return self.velocity(t), self.acceleration(t)

    @val.known_keywords
    def table(self, t: Any, psi0: Any = None) -> np.ndarray:
        """(K, 3, nv) array of q̇_d, q̈_d, ψ_d at increasing times t (what the simulator uses).

        ψ_d is carried from ``psi0`` = ψ_d(t[0]) when given (so that a long trip can be
        tabulated piece by piece), else integrated from 0. Between consecutive times no
        more than ``max_quadrature_step`` apart it uses the trapezoid rule with its
        end-point derivative correction, h/2 (f_a + f_b) + h²/12 (f'_a − f'_b), which is
        exact for cubics (error O(h⁵) per interval) and reuses the tabulated q̇_d, q̈_d.
        """
        t = _times(t)
        dt = np.diff(t)
        if len(t) > 1 and not np.all(dt > 0):
            raise InvalidInputError("table times must be strictly increasing")
        out = np.empty((len(t), 3, self.nv))
        vel, acc = self.velocity_and_acceleration(t)
        for what, arr in (("velocity", vel), ("acceleration", acc)):
            if np.shape(arr) != (len(t), self.nv):
                raise DimensionError(
                    f"{type(self).__name__}.{what} gave shape {np.shape(arr)} at {len(t)} "
                    f"instant(s), expected ({len(t)}, {self.nv}): one value per instant and joint"
                )
        out[:, 0], out[:, 1] = vel, acc
        if not len(t):
            return out
        if psi0 is None:
            start = self.integral(t[:1])[0]
        else:
            start = val.vector(psi0, self.nv, "psi0", f"the reference has nv = {self.nv}")
        # the sums run along each joint's row, (nv, K): numpy's elementwise loops are then
        # long ones (along (K, nv) they are nv long, several times slower); the same floats
        vj, aj = np.asarray(vel, dtype=np.float64).T, np.asarray(acc, dtype=np.float64).T
        h = dt[None, :]
        # ψ_d from ψ0 = start, then the pieces, in one row per joint
        psi = np.empty((self.nv, len(t)))
        psi[:, 0] = start
        pieces = psi[:, 1:]
        np.multiply(0.5 * h, vj[:, :-1] + vj[:, 1:], out=pieces)
        pieces += h**2 / 12.0 * (aj[:, :-1] - aj[:, 1:])
        long = dt > self.max_quadrature_step
        if np.any(long):
            pieces[:, long] = self._quad(t[:-1][long], t[1:][long]).T
        # summed left to right from the start, ((ψ0 + p0) + p1) + ...: a table made piece by
        # piece (the simulator's chunks) is then the same to the last bit as one made whole
        np.cumsum(psi, axis=1, out=psi)
        out[:, 2] = psi.T
        return out

    def describe(self) -> dict[str, Any]:
        """A JSON-friendly description, for summaries."""
        return {"type": type(self).__name__, "nv": self.nv}

    def __repr__(self) -> str:
        items = ", ".join(f"{k}={v!r}" for k, v in self.describe().items() if k != "type")
        if len(items) > 200:
            items = items[:197] + "..."
        return f"{type(self).__name__}({items})"


@val.known_keywords
class PaperReference(Reference):
    """The velocity reference of Sec. VIII-A (3 joints), q̇_d(0) = 0:

        q̇_dj(t) = A_j t² e^(−2t³) + B_j t² e^(−2t³) sin(ω_j t) + D_j (1 − e^(−2t³)) cos(ω_j t)

    with (A, B, D, ω) = (4.7124, 4.2, 4.2, 6), (6.2832, 7.089, 3.5448, 3), (7.88, 9.88, 2.75, 1.5).
    The A-term integrates in closed form (A (1 − e^(−2t³)) / 6); the rest by quadrature.
    """

    A = np.array([4.7124, 6.2832, 7.88])
    B = np.array([4.2, 7.089, 9.88])
    D = np.array([4.2, 3.5448, 2.75])
    OMEGA = np.array([6.0, 3.0, 1.5])

    def __init__(self) -> None:
        super().__init__(3)

    def velocity_and_acceleration(self, t: Any) -> tuple[np.ndarray, np.ndarray]:
        # computed as (3, K) rows, one per joint (numpy's loops along K: several times
        # faster than along the 3 joints of (K, 3)); returned as their (K, 3) views
        t = _times(t)[None, :]
        A, B, D, W = (x[:, None] for x in (self.A, self.B, self.D, self.OMEGA))
        t2 = t * t
        e = np.exp(-2.0 * t2 * t)
        wt = W * t
        s, c = np.sin(wt), np.cos(wt)
        amp = A + B * s  # A + B sin(ωt)
        vel = amp * t2 * e + D * (1.0 - e) * c
        de = -6.0 * t2 * e  # d/dt e^(-2t³)
        acc = (
            amp * (2.0 * t * e + t2 * de)
            + (self.B * self.OMEGA)[:, None] * c * t2 * e
            - D * de * c
            - D * (1.0 - e) * W * s
        )
        return vel.T, acc.T

    def velocity(self, t: Any) -> np.ndarray:
        t = _times(t)[:, None]
        e = np.exp(-2.0 * t**3)
        wt = self.OMEGA * t
        return (self.A + self.B * np.sin(wt)) * t**2 * e + self.D * (1.0 - e) * np.cos(wt)

    def acceleration(self, t: Any) -> np.ndarray:
        return self.velocity_and_acceleration(t)[1]

    def describe(self) -> dict[str, Any]:
        return {"type": "PaperReference", "nv": 3, "section": "VIII-A"}


@val.known_keywords
class SinusoidReference(Reference):
    """One velocity sinusoid per joint, starting at rest:

        q̇_dj(t) = A_j sin(ω_j t),   q̈_dj = A_j ω_j cos(ω_j t),   ψ_dj = A_j (1 − cos(ω_j t)) / ω_j.

    Args:
        amplitude: A per joint [rad/s].
        omega: ω per joint [rad/s], > 0.
    """

    def __init__(self, amplitude: Any, omega: Any) -> None:
        for name, value in (("amplitude", amplitude), ("omega", omega)):
            for kind, found in (("booleans", val.has_bool), ("strings", val.has_string)):
                if found(value):
                    raise InvalidInputError(f"{name} must be numbers, got {kind}: {value!r}")
        try:
            a = np.atleast_1d(np.asarray(amplitude, dtype=float))
            w = np.atleast_1d(np.asarray(omega, dtype=float))
        except (TypeError, ValueError) as exc:
            raise InvalidInputError(
                f"amplitude and omega must be numbers, got {amplitude!r} and {omega!r}"
            ) from exc
        super().__init__(int(a.shape[0]))
        self.amplitude = val.vector(a, self.nv, "amplitude", f"the reference has nv = {self.nv}")
        if w.ndim != 1 or w.shape[0] not in (1, self.nv):
            raise DimensionError(
                f"omega has {w.size} entries: give one for all joints or one per joint "
                f"(amplitude has {self.nv})"
            )
        w = val.vector(np.broadcast_to(w, a.shape).copy(), self.nv, "omega", "one per joint")
        if not np.all(w > 0):
            raise InvalidInputError(f"omega = {w.tolist()} is not allowed: it must be > 0")
        self.omega = w

    @classmethod
    @val.known_keywords
    def for_robot(
        cls, robot: Any, *, speed_fraction: float = 0.3, max_speed: float = 2.0
    ) -> tuple[SinusoidReference, np.ndarray]:
        """The default reference of a robot other than the paper's, with its start pose.

        Joint j gets ω_j = 2π (0.5 + 0.1 j) rad/s and A_j = the smallest of
        ``speed_fraction`` × its velocity limit, ``max_speed`` [rad/s] and ω_j/4 × its
        range, so that the motion, q0 ± A_j/ω_j, stays inside the joint limits; q0 is the
        middle of the range less A_j/ω_j (0 for joints without finite limits).
        """
        model = robot.model
        n = robot.nv
        omega = 2 * np.pi * (0.5 + 0.1 * np.arange(n))
        lo, hi = np.array(model.lowerPositionLimit), np.array(model.upperPositionLimit)
        finite = np.isfinite(lo) & np.isfinite(hi) & (hi > lo) & (hi - lo < 1e3)
        span = np.where(finite, hi - lo, np.inf)
        vmax = np.where(np.array(model.velocityLimit) > 0, np.array(model.velocityLimit), np.inf)
        amp = np.minimum(np.minimum(speed_fraction * vmax, max_speed), omega / 4 * span)
        q0 = np.where(finite, 0.5 * (lo + hi), 0.0) - np.where(finite, amp / omega, 0.0)
        return cls(amp, omega), q0

    def velocity_and_acceleration(self, t: Any) -> tuple[np.ndarray, np.ndarray]:
        # (nv, K) rows, one per joint (long loops for numpy), returned as (K, nv) views
        amp, w = self.amplitude[:, None], self.omega[:, None]
        wt = w * _times(t)[None, :]
        vel, acc = amp * np.sin(wt), (self.amplitude * self.omega)[:, None] * np.cos(wt)
        return vel.T, acc.T

    def velocity(self, t: Any) -> np.ndarray:
        return self.velocity_and_acceleration(t)[0]

    def acceleration(self, t: Any) -> np.ndarray:
        return self.velocity_and_acceleration(t)[1]

    def integral(self, t: Any) -> np.ndarray:
        wt = self.omega * _times(t)[:, None]
        return self.amplitude * (1.0 - np.cos(wt)) / self.omega

    def describe(self) -> dict[str, Any]:
        return {
            "type": "SinusoidReference",
            "nv": self.nv,
            "amplitude": self.amplitude.tolist(),
            "omega": self.omega.tolist(),
        }


@val.known_keywords
class CallableReference(Reference):
    """A reference from a function of time.

    Args:
        velocity: q̇_d(t); with ``vectorized=True`` it takes an array of K times and returns
            (K, nv); otherwise it takes one float and returns nv values.
        nv: number of joints.
        acceleration: q̈_d(t) in the same calling convention; if None, central finite
            differences of ``velocity`` with step ``fd_step`` (error O(fd_step²)).
        integral: ψ_d(t); if None, Gauss–Legendre quadrature of ``velocity``.
    """

    def __init__(
        self,
        velocity: Callable[[Any], Any],
        nv: int,
        *,
        acceleration: Callable[[Any], Any] | None = None,
        integral: Callable[[Any], Any] | None = None,
        vectorized: bool = False,
        fd_step: float = 1e-5,
    ) -> None:
        super().__init__(nv)
        if not callable(velocity):
            raise InvalidInputError(f"velocity must be callable, got {velocity!r}")
        self._v, self._a, self._i = velocity, acceleration, integral
        self._vectorized = bool(vectorized)
        self._fd = val.scalar(fd_step, "fd_step", minimum=0.0, strict=True, unit="s")

    def _call(self, fn: Callable[[Any], Any], t: np.ndarray, what: str) -> np.ndarray:
        if self._vectorized:
            out = np.asarray(fn(t), dtype=np.float64).reshape(len(t), -1)
        else:
            out = np.array([np.asarray(fn(float(x)), dtype=np.float64).ravel() for x in t])
            out = out.reshape(len(t), -1)
        if out.shape[1] != self.nv:
            raise DimensionError(
                f"{what}(t) returned {out.shape[1]} values, the reference has nv = {self.nv}"
            )
        return out

    def velocity(self, t: Any) -> np.ndarray:
        return self._call(self._v, _times(t), "velocity")

    def acceleration(self, t: Any) -> np.ndarray:
        t = _times(t)
        if self._a is not None:
            return self._call(self._a, t, "acceleration")
        h = self._fd
        return (self.velocity(t + h) - self.velocity(t - h)) / (2.0 * h)

    def integral(self, t: Any) -> np.ndarray:
        if self._i is not None:
            return self._call(self._i, _times(t), "integral")
        return super().integral(t)


@val.known_keywords
class SampledReference(Reference):
    """Velocity samples q̇_d(t_k), interpolated by a cubic spline.

    The spline's derivative gives q̈_d and its antiderivative ψ_d, both exact for the
    spline. Before the first sample the profile is held at its first value (q̈_d = 0).
    It ends at the last sample (:attr:`end`: simulate() refuses a longer trip) unless
    ``extrapolate=True``, which extends the last cubic piece, as scipy does. ψ_d counts
    from t = 0.

    Args:
        t: sample times in [s], strictly increasing, at least 2.
        velocity: (K, nv) samples in [rad/s] (or (K,) for one joint).
        boundary: scipy ``CubicSpline`` boundary condition ("not-a-knot", "natural"...).
        extrapolate: allow times after the last sample.
    """

    def __init__(
        self, t: Any, velocity: Any, *, boundary: str = "not-a-knot", extrapolate: bool = False
    ) -> None:
        ts = _times(t)
        vs = np.asarray(velocity, dtype=np.float64)
        if vs.ndim == 1:
            vs = vs[:, None]
        if vs.ndim != 2 or vs.shape[0] != ts.shape[0]:
            raise DimensionError(
                f"velocity has shape {vs.shape}, expected ({ts.shape[0]}, nv) "
                f"to match {ts.shape[0]} sample times"
            )
        if ts.shape[0] < 2 or not np.all(np.diff(ts) > 0):
            raise InvalidInputError("sample times must be strictly increasing, at least 2 of them")
        if not np.all(np.isfinite(vs)):
            raise InvalidInputError("velocity samples must be finite")
        super().__init__(vs.shape[1])
        self._t0 = float(ts[0])
        self._v0 = vs[0].copy()
        if not isinstance(extrapolate, bool):
            raise InvalidInputError(f"extrapolate must be True or False, got {extrapolate!r}")
        self.end = None if extrapolate else float(ts[-1])
        self._spline = CubicSpline(ts, vs, axis=0, bc_type=boundary)
        self._dspline = self._spline.derivative()
        self._ispline = self._spline.antiderivative()

    def velocity(self, t: Any) -> np.ndarray:
        t = _times(t)
        out = self._spline(t)
        out[t < self._t0] = self._v0
        return out

    def acceleration(self, t: Any) -> np.ndarray:
        t = _times(t)
        out = self._dspline(t)
        out[t < self._t0] = 0.0
        return out

    def _from_t0(self, t: np.ndarray) -> np.ndarray:
        """∫ from t_0 to t of the held-then-spline profile."""
        late = self._ispline(np.maximum(t, self._t0)) - self._ispline(self._t0)
        early = self._v0 * (np.minimum(t, self._t0) - self._t0)[:, None]
        return late + early

    def integral(self, t: Any) -> np.ndarray:
        t = _times(t)
        return self._from_t0(t) - self._from_t0(np.zeros(1))

    def describe(self) -> dict[str, Any]:
        return {"type": "SampledReference", "nv": self.nv, "t0": self._t0, "end": self.end}


@val.known_keywords
class CachedReference(Reference):
    """Another reference whose tables are remembered, for many runs on one time grid.

    A robustness study runs hundreds of trips through the same reference at the same
    steps; tabulating it is then about a sixth of a native trip. This wrapper keeps the
    last tables :meth:`table` gave (keyed by the exact times and ``psi0``, up to
    ``max_bytes`` in all, the least recently used dropped first) and hands them out
    read-only: the same values bit for bit, as the table is a function of those inputs.
    Everything else is the wrapped reference's; a pickled copy starts empty.

    Args:
        reference: the reference to remember.
        max_bytes: memory for the tables [bytes] (default 64 MB: a 4 s trip at
            h = 1e-5 s of a 3-joint arm takes 29 MB).
    """

    def __init__(self, reference: Reference, max_bytes: int = 64_000_000) -> None:
        if not isinstance(reference, Reference):
            raise InvalidInputError(f"reference must be a Reference, got {reference!r}")
        super().__init__(reference.nv)
        self.reference = reference
        self.end = reference.end
        self.max_bytes = int(val.scalar(max_bytes, "max_bytes", minimum=0.0, unit="bytes"))
        self._tables: OrderedDict[tuple[bytes, bytes | None], np.ndarray] = OrderedDict()
        self._bytes = 0

    def velocity(self, t: Any) -> np.ndarray:
        return self.reference.velocity(t)

    def acceleration(self, t: Any) -> np.ndarray:
        return self.reference.acceleration(t)

    def velocity_and_acceleration(self, t: Any) -> tuple[np.ndarray, np.ndarray]:
        return self.reference.velocity_and_acceleration(t)

    def integral(self, t: Any) -> np.ndarray:
        return self.reference.integral(t)

    @val.known_keywords
    def table(self, t: Any, psi0: Any = None) -> np.ndarray:
        times = _times(t)
        key = (times.tobytes(), None if psi0 is None else np.asarray(psi0, float).tobytes())
        tab = self._tables.get(key)
        if tab is not None:
            self._tables.move_to_end(key)
            return tab
        tab = np.asarray(self.reference.table(times, psi0=psi0), dtype=np.float64)
        if tab.nbytes <= self.max_bytes:
            tab.flags.writeable = False
            self._tables[key] = tab
            self._bytes += tab.nbytes
            while self._bytes > self.max_bytes:
                self._bytes -= self._tables.popitem(last=False)[1].nbytes
        return tab

    def __getstate__(self) -> dict[str, Any]:
        return {**self.__dict__, "_tables": OrderedDict(), "_bytes": 0}

    def describe(self) -> dict[str, Any]:
        return self.reference.describe()


__all__ = [
    "CachedReference",
    "CallableReference",
    "PaperReference",
    "Reference",
    "ReferenceSample",
    "SampledReference",
    "SinusoidReference",
]
