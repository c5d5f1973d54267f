"""Helpers of the native-loop tests: run one set-up on both backends and compare."""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import asdict
from typing import Any

import numpy as np
from helpers import REQUIRED, needs_native  # noqa: F401 (re-exported for the tests here)

from smcvel_pin.exceptions import SimulationStoppedError
from smcvel_pin.sim import LOG_FIELDS, SimulationResult, simulate

Setup = Callable[[], tuple[Any, Any, Any]]  # () -> (plant, controller, reference)


def run(setup: Setup, backend: str, settings: Any, **kw: Any) -> SimulationResult | Exception:
    """One run on ``backend`` with fresh objects; a stopped run gives its error."""
    plant, controller, reference = setup()
    try:
        return simulate(plant, controller, reference, settings, loop=backend, **kw)
    except SimulationStoppedError as exc:
        return exc


def assert_same_result(a: SimulationResult, b: SimulationResult) -> None:
    """Bit for bit: every metric, every log column and signal, the metadata but the backend."""
    np.testing.assert_equal(asdict(a.metrics), asdict(b.metrics))  # NaN == NaN here
    assert a.completed == b.completed
    for name in ("t", *LOG_FIELDS):
        np.testing.assert_array_equal(getattr(a.log, name), getattr(b.log, name), err_msg=name)
    assert list(a.log.signals) == list(b.log.signals)
    for name, value in a.log.signals.items():
        np.testing.assert_array_equal(value, b.log.signals[name], err_msg=name)
    meta_a = {k: v for k, v in a.log.metadata.items() if k != "loop"}
    meta_b = {k: v for k, v in b.log.metadata.items() if k != "loop"}
    assert meta_a == meta_b
    assert a.log.joint_names == b.log.joint_names


def assert_same(
    py: SimulationResult | Exception, nat: SimulationResult | Exception, backend: str = "native"
) -> None:
    """The Python and native (or hybrid) outcomes agree bit for bit: the same result, or the
    same error (type, time, step, joint, quantity, value, message) with the same partial
    result."""
    if isinstance(py, Exception) or isinstance(nat, Exception):
        assert type(py) is type(nat), (py, nat)
        assert str(py) == str(nat)
        for attr in ("time", "step", "joint", "joint_name", "quantity", "value"):
            np.testing.assert_equal(getattr(py, attr, None), getattr(nat, attr, None), attr)
        pr, nr = getattr(py, "result", None), getattr(nat, "result", None)
        assert (pr is None) == (nr is None)
        if pr is not None:
            assert pr.loop == "python" and nr.loop == backend
            assert_same_result(pr, nr)
        return
    assert py.loop == "python" and nat.loop == backend
    assert py.log.metadata["loop"] == "python" and nat.log.metadata["loop"] == backend
    assert_same_result(py, nat)


def compare(setup: Setup, settings: Any, backend: str = "native", **kw: Any) -> tuple[Any, Any]:
    """Run on the Python loop and on ``backend``, assert they agree bit for bit, return
    (python, other)."""
    py = run(setup, "python", settings, **kw)
    nat = run(setup, backend, settings, **kw)
    assert_same(py, nat, backend)
    return py, nat
