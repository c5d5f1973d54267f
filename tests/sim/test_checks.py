"""The per-chunk checks: the quick test by largest magnitudes agrees with the full search."""

from __future__ import annotations

import numpy as np

from smcvel_pin.sim.checks import _first_bad, abs_max, within_limits
from smcvel_pin.sim.settings import SimulationSettings


def test_abs_max_is_the_largest_magnitude() -> None:
    rng = np.random.default_rng(5)
    cases = [
        rng.normal(size=(50, 3)),
        -np.abs(rng.normal(size=(7, 2))),
        np.array([[-0.0, -0.0]]),
        np.array([[0.0, -0.0]]),
        np.array([[1.0, -np.inf]]),
        np.array([[np.inf, -2.0]]),
    ]
    for arr in cases:
        got, want = abs_max(arr), float(np.max(np.abs(arr)))
        assert got == want and np.signbit(got) == np.signbit(want)
    assert np.isnan(abs_max(np.array([[1.0, np.nan], [5.0, 2.0]])))
    assert abs_max(np.zeros((0, 3))) == 0.0


def test_within_limits_agrees_with_the_full_search() -> None:
    rng = np.random.default_rng(11)
    s = SimulationSettings(duration=0.01, max_speed=3.0, max_position=4.0, max_current=2.5)
    B, n = 40, 3
    for trial in range(400):
        q, v, V, c = (rng.normal(size=(B, n)) for _ in range(4))
        us = rng.normal(size=(B // 4, n))
        arrays = [q, v, V, c, us]
        if trial % 2:  # one bad value somewhere: beyond a limit, NaN or infinite
            arr = arrays[rng.integers(len(arrays))]
            bad = rng.choice([10.0, -10.0, np.nan, np.inf, -np.inf, 1e8])
            arr[rng.integers(len(arr)), rng.integers(n)] = bad
        fine, V_peak, c_peak = within_limits(v, c, V, us, s, q)
        found = _first_bad(v, c, V, us, np.arange(0, B, 4), s, q)
        assert fine == (found is None)
        if fine:
            assert V_peak == float(np.max(np.abs(V))) and c_peak == float(np.max(np.abs(c)))
    empty = np.zeros((0, n))
    assert within_limits(v[:0] + 0.1, c[:0], V[:0], empty, s, q[:0])[0]
