"""A native run that fails fails as the Python run does: the same typed error, time, step,
joint, quantity and partial log. Ctrl-C stops it between chunks; runs in threads are
independent (the GIL is released during a chunk)."""

from __future__ import annotations

import _thread
import threading
import time
from typing import Any

import numpy as np
import pytest
from nativeutil import compare, needs_native, run

from smcvel_pin import RobotModel, load_robot
from smcvel_pin.control import (
    SlidingModeCompensatedController,
    TimeDelayEstimationController,
    TimeDelayGains,
)
from smcvel_pin.exceptions import ReferenceFailedError, SimulationDivergedError
from smcvel_pin.model.motor import Drive
from smcvel_pin.sim import SimulationSettings, simulate
from smcvel_pin.sim.plant import Plant
from smcvel_pin.sim.references import CallableReference, PaperReference

pytestmark = needs_native


def smc(arm: RobotModel, drive: Drive | None = None) -> Any:
    def make() -> tuple[Any, Any, Any]:
        plant = Plant(arm.perturbed(1.5, payload=3.0), drive=drive)
        return plant, SlidingModeCompensatedController.paper(arm, delta=0.01), PaperReference()

    return make


@pytest.mark.parametrize("chunk", [4096, 7])
def test_a_speed_beyond_the_limit(arm: RobotModel, chunk: int) -> None:
    s = SimulationSettings(step=1e-5, duration=0.05, log_rate=10_000.0, max_speed=2e-3)
    _, nat = compare(smc(arm), s, chunk=chunk)
    assert isinstance(nat, SimulationDivergedError) and nat.quantity == "velocity"
    assert 0.0 < nat.time < 0.05 and len(nat.result.log) >= 1


@pytest.mark.parametrize("quantity", ["current", "voltage", "position"])
def test_the_other_limits(arm: RobotModel, quantity: str) -> None:
    limit = {"current": 5.0, "voltage": 20.0, "position": 1e-4}[quantity]
    s = SimulationSettings(
        step=1e-5, duration=0.05, log_rate=10_000.0, **{f"max_{quantity}": limit}
    )
    _, nat = compare(smc(arm), s)
    assert isinstance(nat, SimulationDivergedError) and nat.quantity == quantity


@pytest.mark.filterwarnings("ignore:overflow encountered:RuntimeWarning")
def test_a_state_that_goes_non_finite(arm: RobotModel) -> None:
    """TDE with the textbook M̄ = diag M̂ (spectral radius 42 on this arm) overflows within
    milliseconds; with the limits out of the way, the first non-finite record ends the run,
    and the native loop runs its NaNs to the end of the chunk as the Python loop does."""
    mbar = np.diag(arm.mass_matrix(np.zeros(3))).tolist()

    def make() -> tuple[Any, Any, Any]:
        plant = Plant(arm.perturbed(1.5, payload=3.0), drive=Drive("ideal"))
        return plant, TimeDelayEstimationController(3, TimeDelayGains(mbar)), PaperReference()

    big = 1e300
    s = SimulationSettings(
        step=1e-5,
        duration=0.05,
        log_rate=10_000.0,
        max_speed=big,
        max_position=big,
        max_current=big,
        max_voltage=big,
    )
    _, nat = compare(make, s)
    assert isinstance(nat, SimulationDivergedError)
    assert not np.isfinite(nat.value) or abs(nat.value) > 1e300


def test_a_reference_that_goes_non_finite(arm: RobotModel) -> None:
    paper = PaperReference()

    def velocity(t: np.ndarray) -> np.ndarray:
        out = paper.velocity(t)
        out[t > 0.0061, 1] = np.nan
        return out

    def make() -> tuple[Any, Any, Any]:
        ref = CallableReference(velocity, 3, vectorized=True, acceleration=paper.acceleration)
        return (
            Plant(arm.perturbed(1.5, payload=3.0)),
            SlidingModeCompensatedController.paper(arm, delta=0.01),
            ref,
        )

    s = SimulationSettings(step=1e-5, duration=0.01, log_rate=10_000.0)
    _, nat = compare(make, s, chunk=1000)
    assert isinstance(nat, ReferenceFailedError)


def test_ctrl_c_from_the_progress_callback_between_chunks(arm: RobotModel) -> None:
    """KeyboardInterrupt propagates; the plant is left at the end of the last whole chunk,
    as the Python loop leaves it; the same objects run again afterwards."""
    s = SimulationSettings(step=1e-5, duration=0.01)
    states = {}
    for backend in ("python", "native"):
        plant, ctrl, ref = smc(arm)()
        calls: list[float] = []

        def progress(fraction: float, calls: list[float] = calls) -> None:
            calls.append(fraction)
            if len(calls) == 2:
                raise KeyboardInterrupt

        with pytest.raises(KeyboardInterrupt):
            simulate(plant, ctrl, ref, s, progress=progress, chunk=300, loop=backend)
        states[backend] = (list(plant.q), list(plant.v), list(plant.i), list(plant.torque))
        assert calls == [0.3, 0.6]
        again = simulate(plant, ctrl, ref, s, loop=backend)
        assert again.completed and again.loop == backend
    assert states["python"] == states["native"]


def test_ctrl_c_as_a_signal_stops_a_long_native_run() -> None:
    """SIGINT while C++ runs a chunk (GIL released): KeyboardInterrupt right after it."""
    arm = load_robot("paper")
    plant, ctrl, ref = smc(arm)()
    s = SimulationSettings(step=1e-5, duration=20.0, log_rate=100.0)
    timer = threading.Timer(0.3, _thread.interrupt_main)
    t0 = time.perf_counter()
    timer.start()
    try:
        with pytest.raises(KeyboardInterrupt):
            simulate(plant, ctrl, ref, s, loop="native")
    finally:
        timer.cancel()
    assert time.perf_counter() - t0 < 5.0  # the 20 s trip takes about 3 s natively


def test_runs_in_threads_are_independent(arm: RobotModel) -> None:
    from concurrent.futures import ThreadPoolExecutor

    s = SimulationSettings(step=1e-5, duration=0.02)
    serial = run(smc(arm), "native", s)
    with ThreadPoolExecutor(2) as pool:
        results = list(pool.map(lambda _: run(smc(arm), "native", s), range(3)))
    for r in results:
        assert r.metrics == serial.metrics
        np.testing.assert_array_equal(r.log.v, serial.log.v)
