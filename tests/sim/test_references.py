"""References: the paper's profile, its derivative and integral; user references."""

from __future__ import annotations

import numpy as np
import pytest
from scipy.integrate import quad

from smcvel_pin.exceptions import DimensionError, InvalidInputError
from smcvel_pin.sim.references import CallableReference, PaperReference, SampledReference


def printed_profile(t: float) -> np.ndarray:
    """Sec. VIII-A, typed in independently of the library."""
    e = np.exp(-2 * t**3)
    return np.array(
        [
            4.7124 * t**2 * e + 4.2 * t**2 * e * np.sin(6 * t) + 4.2 * (1 - e) * np.cos(6 * t),
            6.2832 * t**2 * e + 7.089 * t**2 * e * np.sin(3 * t) + 3.5448 * (1 - e) * np.cos(3 * t),
            7.88 * t**2 * e + 9.88 * t**2 * e * np.sin(1.5 * t) + 2.75 * (1 - e) * np.cos(1.5 * t),
        ]
    )


def test_paper_profile_values_start_at_rest() -> None:
    ref = PaperReference()
    ts = np.array([0.0, 0.1, 0.5, 1.0, 2.5, 4.0])
    np.testing.assert_allclose(ref.velocity(ts), [printed_profile(t) for t in ts], atol=1e-14)
    np.testing.assert_array_equal(ref.velocity([0.0])[0], np.zeros(3))
    np.testing.assert_array_equal(ref.acceleration([0.0])[0], np.zeros(3))


def test_paper_acceleration_matches_finite_differences() -> None:
    ref = PaperReference()
    ts = np.linspace(0.0, 4.0, 97)
    eps = 1e-5
    fd = (ref.velocity(ts + eps) - ref.velocity(ts - eps)) / (2 * eps)
    np.testing.assert_allclose(ref.acceleration(ts), fd, rtol=1e-8, atol=1e-7)
    va, aa = ref.velocity_and_acceleration(ts)
    np.testing.assert_allclose(va, ref.velocity(ts), rtol=1e-14, atol=1e-15)
    np.testing.assert_allclose(aa, ref.acceleration(ts), rtol=1e-14, atol=1e-15)


def test_paper_integral_matches_adaptive_quadrature() -> None:
    ref = PaperReference()
    ts = np.array([0.3, 1.0, 2.2, 4.0])
    psi = ref.integral(ts)
    for k, t in enumerate(ts):
        for j in range(3):
            exact, _ = quad(
                lambda s, j=j: printed_profile(s)[j], 0.0, t, epsabs=1e-13, epsrel=1e-13, limit=200
            )
            assert psi[k, j] == pytest.approx(exact, abs=1e-12)
    # the A-term alone integrates in closed form: A (1 - exp(-2 t^3)) / 6
    assert PaperReference.A[0] / 6 == pytest.approx(np.pi / 4, rel=1e-5)


def test_table_is_consistent_and_can_be_built_in_pieces() -> None:
    ref = PaperReference()
    t = np.arange(0, 20001) * 1e-4  # 2 s
    whole = ref.table(t)
    np.testing.assert_allclose(whole[:, 2][::2500], ref.integral(t[::2500]), atol=1e-12)
    first = ref.table(t[:7001])
    second = ref.table(t[7000:], psi0=first[-1, 2])
    np.testing.assert_allclose(np.concatenate([first, second[1:]]), whole, atol=1e-13)
    with pytest.raises(InvalidInputError, match="strictly increasing"):
        ref.table(t[::-1])


def test_integral_accepts_any_order_and_long_steps() -> None:
    ref = PaperReference()
    t = np.array([3.0, 0.5, 2.0])
    np.testing.assert_allclose(ref.integral(t), ref.integral(np.sort(t))[[2, 0, 1]], atol=1e-14)
    coarse = ref.table(np.array([0.0, 1.0, 4.0]))  # steps longer than max_quadrature_step
    np.testing.assert_allclose(coarse[:, 2], ref.integral([0.0, 1.0, 4.0]), atol=1e-12)


def sinusoid(t):  # type: ignore[no-untyped-def]
    t = np.asarray(t, dtype=float)
    return np.stack([np.sin(2 * t), 0.5 * np.cos(t)], axis=-1)


def test_callable_reference_scalar_and_vectorized_agree() -> None:
    vec = CallableReference(sinusoid, 2, vectorized=True)
    sca = CallableReference(lambda t: sinusoid(t), 2)
    t = np.linspace(0, 3, 31)
    np.testing.assert_allclose(vec.velocity(t), sca.velocity(t))
    # finite-difference acceleration, and the quadrature integral, against closed forms
    acc = np.stack([2 * np.cos(2 * t), -0.5 * np.sin(t)], axis=-1)
    np.testing.assert_allclose(vec.acceleration(t), acc, atol=1e-8)
    integral = np.stack([(1 - np.cos(2 * t)) / 2, 0.5 * np.sin(t)], axis=-1)
    np.testing.assert_allclose(vec.integral(t), integral, atol=1e-13)
    np.testing.assert_allclose(vec.table(t)[:, 2], integral, atol=1e-12)


def test_callable_reference_with_given_derivatives() -> None:
    ref = CallableReference(
        sinusoid,
        2,
        vectorized=True,
        acceleration=lambda t: np.stack([2 * np.cos(2 * t), -0.5 * np.sin(t)], axis=-1),
        integral=lambda t: np.stack([(1 - np.cos(2 * t)) / 2, 0.5 * np.sin(t)], axis=-1),
    )
    s = ref.sample(1.0)
    np.testing.assert_allclose(s.acceleration, [2 * np.cos(2.0), -0.5 * np.sin(1.0)])
    np.testing.assert_allclose(s.integral, [(1 - np.cos(2.0)) / 2, 0.5 * np.sin(1.0)])


def test_sampled_reference_reproduces_a_cubic_exactly() -> None:
    t = np.linspace(0.0, 2.0, 41)
    f = lambda x: np.stack([x**3 - x, 2 * x**2], axis=-1)  # noqa: E731
    ref = SampledReference(t, f(t))
    x = np.linspace(0.0, 2.0, 17)
    np.testing.assert_allclose(ref.velocity(x), f(x), atol=1e-12)
    np.testing.assert_allclose(ref.acceleration(x), np.stack([3 * x**2 - 1, 4 * x], -1), atol=1e-10)
    np.testing.assert_allclose(
        ref.integral(x), np.stack([x**4 / 4 - x**2 / 2, 2 * x**3 / 3], -1), atol=1e-12
    )


def test_sampled_reference_holds_its_first_value_before_t0() -> None:
    ref = SampledReference([1.0, 2.0, 3.0], [2.0, 2.0, 2.0])
    np.testing.assert_allclose(ref.velocity([0.0, 0.5])[:, 0], [2.0, 2.0])
    np.testing.assert_allclose(ref.acceleration([0.5])[:, 0], [0.0])
    np.testing.assert_allclose(ref.integral([0.5, 1.0, 3.0])[:, 0], [1.0, 2.0, 6.0], atol=1e-13)


def test_bad_references() -> None:
    with pytest.raises(DimensionError, match=r"velocity has shape \(3, 2\), expected \(4, nv\)"):
        SampledReference([0, 1, 2, 3], np.zeros((3, 2)))
    with pytest.raises(InvalidInputError, match="strictly increasing"):
        SampledReference([0, 2, 1], np.zeros(3))
    with pytest.raises(InvalidInputError, match="must be finite"):
        SampledReference([0, 1, 2], [0.0, np.nan, 1.0])
    with pytest.raises(InvalidInputError, match="velocity must be callable"):
        CallableReference(3.0, 2)  # type: ignore[arg-type]
    with pytest.raises(
        DimensionError, match=r"velocity\(t\) returned 2 values, the reference has nv = 3"
    ):
        CallableReference(sinusoid, 3, vectorized=True).velocity([0.0])
    with pytest.raises(InvalidInputError, match="nv = 0 is not allowed"):
        CallableReference(sinusoid, 0)


def test_cached_reference_gives_the_same_tables_read_only_and_bounded(arm) -> None:  # type: ignore[no-untyped-def]
    import pickle

    from smcvel_pin.control import SlidingModeCompensatedController
    from smcvel_pin.sim import CachedReference, Plant, SimulationSettings, simulate

    inner = PaperReference()
    ref = CachedReference(inner, max_bytes=3 * 101 * 3 * 3 * 8)  # room for three tables
    grids = [np.arange(k, k + 101) * 1e-3 for k in range(0, 500, 100)]
    for t in grids:  # each table equals the wrapped one's, bit for bit, also when remembered
        for _ in range(2):
            got = ref.table(t, psi0=np.ones(3))
            np.testing.assert_array_equal(got, inner.table(t, psi0=np.ones(3)))
            assert not got.flags.writeable
    assert len(ref._tables) == 3 and ref._bytes <= ref.max_bytes  # the oldest were dropped
    assert ref.table(grids[-1], psi0=np.ones(3)) is ref.table(grids[-1], psi0=np.ones(3))
    assert ref.table(grids[-1]) is not ref.table(grids[-1], psi0=np.ones(3))  # psi0 in the key
    copy = pickle.loads(pickle.dumps(ref))
    assert copy._tables == {} and copy.describe() == inner.describe()
    # a whole run through the cache (twice: then from memory) equals one without it
    plant = Plant(arm.perturbed(1.5, payload=3.0))
    controller = SlidingModeCompensatedController.paper(arm)
    settings = SimulationSettings(duration=0.05)
    cached = CachedReference(PaperReference())
    base = simulate(plant, controller, PaperReference(), settings)
    for _ in range(2):
        again = simulate(plant, controller, cached, settings)
        assert again.metrics == base.metrics
        np.testing.assert_array_equal(again.log.v, base.log.v)
    with pytest.raises(InvalidInputError, match="must be a Reference"):
        CachedReference(lambda t: t)  # type: ignore[arg-type]


def _table_per_instant(vel: np.ndarray, acc: np.ndarray, t: np.ndarray, psi0: np.ndarray):  # type: ignore[no-untyped-def]
    """The table as (K, nv) arrays, instant by instant (the layout the library computed in
    before it went per joint row): trapezoid + end-point correction, summed left to right."""
    dt = np.diff(t)[:, None]
    pieces = 0.5 * dt * (vel[:-1] + vel[1:]) + dt**2 / 12.0 * (acc[:-1] - acc[1:])
    psi = np.cumsum(np.concatenate([psi0[None, :], pieces]), axis=0)
    return np.stack([vel, acc, psi], axis=1)


def _paper_per_instant(t: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """PaperReference's q̇_d and q̈_d as (K, 3) arrays, the operations in the library's order."""
    r, tt = PaperReference, t[:, None]
    t2 = tt * tt
    e = np.exp(-2.0 * t2 * tt)
    wt = r.OMEGA * tt
    s, c = np.sin(wt), np.cos(wt)
    amp = r.A + r.B * s
    vel = amp * t2 * e + r.D * (1.0 - e) * c
    de = -6.0 * t2 * e
    acc = (
        amp * (2.0 * tt * e + t2 * de)
        + r.B * r.OMEGA * c * t2 * e
        - r.D * de * c
        - r.D * (1.0 - e) * r.OMEGA * s
    )
    return vel, acc


def test_tables_per_joint_row_are_the_per_instant_floats() -> None:
    """The tables are computed one row per joint (fast); the floats are those of the
    formulas evaluated instant by instant, bit for bit, chunk after chunk of a trip."""
    from smcvel_pin.sim.references import SinusoidReference

    sine = SinusoidReference([0.3, 1.2, 2.0, 0.7], [1.0, 6.0, 2.5, 0.2])

    def sine_per_instant(t: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        wt = sine.omega * t[:, None]
        return sine.amplitude * np.sin(wt), sine.amplitude * sine.omega * np.cos(wt)

    h, chunk, K = 1e-5, 4096, 30_000
    for ref, per_instant in ((PaperReference(), _paper_per_instant), (sine, sine_per_instant)):
        psi = ref.integral(np.zeros(1))[0]
        for k0 in range(0, K, chunk):
            t = np.arange(k0, min(K, k0 + chunk) + 1) * h
            got = ref.table(t, psi0=psi)
            np.testing.assert_array_equal(got, _table_per_instant(*per_instant(t), t, psi))
            vel, acc = ref.velocity_and_acceleration(t)
            np.testing.assert_array_equal(np.stack([vel, acc], axis=1), got[:, :2])
            psi = got[-1, 2]
