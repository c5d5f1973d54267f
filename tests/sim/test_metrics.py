"""Metrics: eq. 58 and the chattering/energy figures against direct formulas."""

from __future__ import annotations

import numpy as np
import pytest

from smcvel_pin.sim.metrics import MetricAccumulator, l2_norm


def _feed(acc: MetricAccumulator, e0, e, u, V, i, sizes) -> None:  # type: ignore[no-untyped-def]
    acc.add_errors(e0[None])
    start = 0
    for size in sizes:
        sl = slice(start, start + size)
        acc.add_errors(e[sl])
        acc.add_commands(u[sl])
        acc.add_steps(V[sl], i[sl])
        start += size


def test_accumulated_figures_equal_the_direct_formulas(rng: np.random.Generator) -> None:
    K, n, h = 1000, 3, 1e-3
    T = K * h
    e0 = rng.normal(size=n)
    e, u, V, i = (rng.normal(size=(K, n)) for _ in range(4))
    acc = MetricAccumulator(n, h)
    _feed(acc, e0, e, u, V, i, [K])
    m = acc.result()
    all_e = np.vstack([e0, e])
    # eq. 58: sqrt(1/T * sum_{k=0}^{T/h} ||e_k||^2 h)
    assert m.L2 == pytest.approx(np.sqrt(np.sum(np.linalg.norm(all_e, axis=1) ** 2) * h / T))
    assert m.L2 == pytest.approx(l2_norm(all_e, h, T))
    assert m.L2**2 == pytest.approx(sum(r**2 for r in m.rms_error))
    np.testing.assert_allclose(m.max_error, np.abs(all_e).max(axis=0))
    assert m.max_abs_error == pytest.approx(np.abs(all_e).max())
    np.testing.assert_allclose(m.chattering_per_joint, np.abs(np.diff(u, axis=0)).sum(axis=0) / T)
    assert m.chattering == pytest.approx(np.abs(np.diff(u, axis=0)).sum() / T)
    assert m.voltage_variation == pytest.approx(np.abs(np.diff(V, axis=0)).sum() / T)
    assert m.peak_voltage == pytest.approx(np.abs(V).max())
    assert m.rms_voltage == pytest.approx(np.sqrt(np.mean(V**2)))
    assert m.peak_current == pytest.approx(np.abs(i).max())
    assert m.rms_current == pytest.approx(np.sqrt(np.mean(i**2)))
    assert m.energy == pytest.approx(np.sum(V * i) * h)
    assert m.duration == pytest.approx(T) and m.steps == K


def test_chunking_does_not_change_the_figures(rng: np.random.Generator) -> None:
    K, n, h = 777, 2, 1e-4
    e0 = rng.normal(size=n)
    e, u, V, i = (rng.normal(size=(K, n)) for _ in range(4))
    one, many = MetricAccumulator(n, h), MetricAccumulator(n, h)
    _feed(one, e0, e, u, V, i, [K])
    _feed(many, e0, e, u, V, i, [1, 100, 250, 26, 400])
    a, b = one.result().as_dict(), many.result().as_dict()
    for k in a:
        assert np.allclose(a[k], b[k], rtol=1e-12, atol=0), k


def test_a_constant_command_does_not_chatter() -> None:
    acc = MetricAccumulator(1, 1e-3)
    acc.add_errors(np.zeros((1, 1)))
    acc.add_commands(np.full((10, 1), 5.0))
    acc.add_steps(np.full((10, 1), 2.0), np.full((10, 1), 3.0))
    m = acc.result()
    assert m.chattering == 0.0 and m.voltage_variation == 0.0
    assert m.energy == pytest.approx(10 * 2.0 * 3.0 * 1e-3)


def test_fast_paths_give_the_same_figures(rng: np.random.Generator) -> None:
    """add_errors_by_joint (rows per joint) and add_steps with known peaks are add_errors
    and add_steps to the last bit."""
    K, n, h = 5000, 3, 1e-4
    e, u, V, i = (rng.normal(size=(K, n)) for _ in range(4))
    a, b = MetricAccumulator(n, h), MetricAccumulator(n, h)
    for sl in (slice(0, 1234), slice(1234, 4096), slice(4096, K)):
        a.add_errors(e[sl])
        a.add_commands(u[sl])
        a.add_steps(V[sl], i[sl])
        rows = np.ascontiguousarray(e[sl].T)
        b.add_errors_by_joint(rows)
        b.add_commands(u[sl])
        b.add_steps(V[sl], i[sl], (float(np.max(np.abs(V[sl]))), float(np.max(np.abs(i[sl])))))
    assert a.result() == b.result()
