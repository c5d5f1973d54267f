"""simulate_batch: each of many mixed runs (laws, plants, drives, sensors, integrators,
controller periods, stick-slip friction and a current limit, a diverging one, a failing
reference, a user's Python controller) gets, bit for bit, the outcome simulate gives it
alone."""

from __future__ import annotations

import dataclasses
from typing import Any

import numpy as np
import pytest
from helpers import gravity_pd
from nativeutil import assert_same_result, needs_native

from smcvel_pin import RobotModel, simulate, simulate_batch
from smcvel_pin.control import (
    PAPER_VELOCITY_GAINS,
    BoundaryLayerSlidingModeController,
    ConstantCommand,
    InverseDynamicsVelocityController,
    PIGravityController,
    PIGravityGains,
    SlidingModeCompensatedController,
    SlidingModeGains,
    SuperTwistingController,
    TimeDelayEstimationController,
    TimeDelayGains,
    VelocityGains,
)
from smcvel_pin.exceptions import (
    InvalidInputError,
    SimulationDivergedError,
    SimulationStoppedError,
    UnknownKeywordError,
)
from smcvel_pin.model.motor import Drive
from smcvel_pin.sim import CallableReference, Run, Sensing, SimulationSettings
from smcvel_pin.sim.plant import Plant
from smcvel_pin.sim.references import PaperReference

pytestmark = needs_native

BASE = SimulationSettings(step=1e-5, duration=0.006, log_rate=20_000.0)
SENSORS = [
    Sensing(),
    Sensing(encoder_resolution=2 * np.pi / 2**16, velocity="difference"),
    Sensing(position_noise=1e-5, velocity_noise=1e-3),
    Sensing(delay=2),
]
DRIVES = [Drive("torque"), Drive("ideal"), Drive("voltage"), Drive("torque", voltage_limit=40.0)]


def _controller(k: int, arm: RobotModel) -> Any:
    laws = [
        lambda: SlidingModeCompensatedController(arm, smc=SlidingModeGains(delta=0.01)),
        lambda: InverseDynamicsVelocityController(arm),
        lambda: SlidingModeCompensatedController.paper(arm, law="reduced", switching="sat"),
        lambda: PIGravityController(arm, PIGravityGains(kp=(20.0, 10.0, 5.0), ki=50.0)),
        lambda: BoundaryLayerSlidingModeController(arm),
        lambda: SuperTwistingController(arm),
        lambda: TimeDelayEstimationController(3, TimeDelayGains(mbar=(1.0, 0.5, 0.2))),
        lambda: ConstantCommand(3, [0.5, -0.2, 0.1]),
    ]
    return laws[k % len(laws)]()


def _make(k: int, arm: RobotModel, reference: Any) -> tuple[Run, dict[str, Any]]:
    """Run k of the mix (fresh objects each call), and the keywords of simulate for it."""
    true = arm.perturbed(1.0 + 0.5 * (k % 3) / 2, payload=float(k % 4), coulomb=0.5 * (k % 2))
    plant = Plant(true, drive=DRIVES[(k // 8) % 4])
    if k % 8 == 5:  # stick-slip (f_s = 1.5 > f_c = 0.5) behind an amplifier's current limit
        limited = Drive("torque", voltage_limit=40.0, current_limit=(1.5, 0.8, 0.3))
        plant = Plant(true.perturbed(static=1.5), drive=limited, stick_velocity=1e-3)
    elif k % 16 == 7:  # the old Coulomb law, no stiction
        plant = Plant(true, drive=DRIVES[(k // 8) % 4], friction="coulomb")
    controller = _controller(k, arm)
    settings = dataclasses.replace(
        BASE,
        integrator="rk4" if k % 5 == 0 else "euler",
        controller_period=3e-5 if k % 7 == 3 else None,
        seed=k,
        duration=0.004 if k % 6 == 1 else BASE.duration,
    )
    if k == 9:  # diverges: a velocity gain far too high, a speed limit of 1 rad/s
        controller = InverseDynamicsVelocityController(arm, VelocityGains(kv=5e5, ki=0.0))
        settings = dataclasses.replace(settings, max_speed=1.0)
        # the Coulomb law, the default before Karnopp's: with Karnopp's this run completes
        plant = Plant(true, drive=DRIVES[(k // 8) % 4], friction="coulomb")
    if k == 13:  # a user's own controller: on the Python loop, by itself
        controller = gravity_pd(arm)
    sensing = SENSORS[(k // 2) % 4]
    run = Run(plant, controller, reference, settings, sensing, q0=[0.01 * k, 0.0, -0.02])
    return run, {"sensing": sensing, "q0": run.q0}


def _failing_reference() -> Any:
    def velocity(t: float) -> Any:
        if t > 0.003:
            raise RuntimeError("no reference after 3 ms")
        return [0.1 * t] * 3

    return CallableReference(
        velocity, 3, acceleration=lambda t: [0.1] * 3, integral=lambda t: [0.05 * t * t] * 3
    )


def _alone(k: int, arm: RobotModel, reference: Any, chunk: int) -> Any:
    run, kw = _make(k, arm, reference)
    try:
        return simulate(run.plant, run.controller, run.reference, run.settings, chunk=chunk, **kw)
    except SimulationStoppedError as exc:
        return exc


def assert_same_outcome(a: Any, b: Any) -> None:
    assert type(a) is type(b), (a, b)
    if isinstance(a, Exception):
        assert str(a) == str(b)
        for attr in ("time", "step", "joint", "joint_name", "quantity", "value"):
            np.testing.assert_equal(getattr(a, attr, None), getattr(b, attr, None), attr)
        assert (a.result is None) == (b.result is None)
        if a.result is not None:
            assert a.result.loop == b.result.loop
            assert_same_result(a.result, b.result)
        return
    assert a.loop == b.loop and a.log.metadata["loop"] == b.log.metadata["loop"]
    assert_same_result(a, b)


@pytest.mark.parametrize("threads", [2, 1])
def test_each_of_64_mixed_runs_is_its_single_run(arm: RobotModel, threads: int) -> None:
    shared = PaperReference()  # one object: its table is made once per round of chunks
    refs = [_failing_reference() if k == 21 else shared for k in range(64)]
    chunk = 250
    batch = simulate_batch(
        [_make(k, arm, refs[k])[0] for k in range(64)], threads=threads, chunk=chunk
    )
    loops = []
    for k, outcome in enumerate(batch):
        ref = _failing_reference() if k == 21 else PaperReference()
        assert_same_outcome(outcome, _alone(k, arm, ref, chunk))
        result = outcome if not isinstance(outcome, Exception) else outcome.result
        loops.append(result.loop)
    assert isinstance(batch[9], SimulationDivergedError) and batch[9].result.log.t.size
    assert type(batch[21]).__name__ == "ReferenceFailedError" and batch[21].step > 250
    assert loops[13] == "python" and loops.count("native") == 63
    kinds = {type(o).__name__ for o in batch}
    assert kinds == {"SimulationResult", "SimulationDivergedError", "ReferenceFailedError"}


def test_hybrid_and_python_batches_step_each_run_alone(arm: RobotModel) -> None:
    for loop in ("hybrid", "python"):
        runs = [_make(k, arm, PaperReference())[0] for k in (0, 13, 9)]
        out = simulate_batch(runs, loop=loop, chunk=300)
        for k, outcome in zip((0, 13, 9), out, strict=True):
            run, kw = _make(k, arm, PaperReference())
            try:
                alone: Any = simulate(
                    run.plant, run.controller, run.reference, run.settings, chunk=300,
                    loop=loop, **kw,
                )  # fmt: skip
            except SimulationStoppedError as exc:
                alone = exc
            assert_same_outcome(outcome, alone)


def test_bad_batches_are_refused_before_any_step(arm: RobotModel) -> None:
    run, _ = _make(0, arm, PaperReference())
    with pytest.raises(InvalidInputError, match="runs 0 and 1 share one plant"):
        simulate_batch([run, run._replace(controller=_controller(1, arm))])
    with pytest.raises(InvalidInputError, match="threads = 0"):
        simulate_batch([run], threads=0)
    with pytest.raises(UnknownKeywordError, match="backend='native' is not a keyword.*loop="):
        simulate_batch([run], backend="native")
    with pytest.raises(UnknownKeywordError, match="backend='python' is not a keyword.*loop="):
        simulate(run.plant, run.controller, run.reference, backend="python")
    assert simulate_batch([]) == []
    assert PAPER_VELOCITY_GAINS.kv == 60.0


@pytest.mark.parametrize("k", [0, 5, 21])
def test_the_reference_made_ahead_changes_nothing(
    arm: RobotModel, k: int, monkeypatch: pytest.MonkeyPatch
) -> None:
    """A single native run with the next chunk's reference tabulated beside the C++ steps
    (NativeLoop.prefetch, on by itself only on an idle machine) is the Python loop's run,
    a reference that fails mid-trip too."""
    from nativeutil import assert_same

    from smcvel_pin.sim.native import NativeLoop

    monkeypatch.setattr(NativeLoop, "prefetch", True)
    outcomes = {}
    for loop in ("python", "native"):
        ref = _failing_reference() if k == 21 else PaperReference()
        run, kw = _make(k, arm, ref)
        try:
            outcomes[loop] = simulate(
                run.plant, run.controller, ref, run.settings, chunk=250, loop=loop, **kw
            )
        except SimulationStoppedError as exc:
            outcomes[loop] = exc
    assert_same(outcomes["python"], outcomes["native"])
