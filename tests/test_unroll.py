"""The straight-line (unrolled) hot paths are the joint loops to the last bit."""

from __future__ import annotations

import math
import traceback

import numpy as np
import pytest

from smcvel_pin import (
    Drive,
    InverseDynamicsVelocityController,
    MotorParameters,
    PaperReference,
    Plant,
    RobotModel,
    SimulationSettings,
    SlidingModeCompensatedController,
    SlidingModeGains,
    VelocityGains,
    _unroll,
    simulate,
)


@pytest.fixture
def loops(monkeypatch: pytest.MonkeyPatch):  # type: ignore[no-untyped-def]
    """A context in which nothing is unrolled (the reference loops run)."""

    class Loops:
        def __enter__(self) -> None:
            monkeypatch.setattr(_unroll, "UNROLL_MAX_DOF", 0)

        def __exit__(self, *exc: object) -> None:
            monkeypatch.undo()

    return Loops()


def _controllers(robot: RobotModel, rng: np.random.Generator) -> list:  # type: ignore[type-arg]
    n = robot.nv
    gains = VelocityGains(kv=rng.uniform(10, 80, n), ki=rng.uniform(100, 900, n))
    out: list = [InverseDynamicsVelocityController(robot, gains)]  # type: ignore[type-arg]
    smc = SlidingModeGains(
        c=rng.uniform(20, 80, n),
        alpha=rng.uniform(100, 900, n),
        beta=1650.0,
        gamma=rng.uniform(0, 10, n),
        delta=rng.uniform(1e-3, 1e-1, n),
    )
    for switching in ("eq56", "sat", "tanh", "sign"):
        for law in ("paper", "reduced"):
            for beta_on in ("error", "velocity"):
                out.append(
                    SlidingModeCompensatedController(
                        robot, gains, smc, switching=switching, law=law, beta_on=beta_on
                    )
                )
    return out


@pytest.mark.parametrize("robot_name", ["arm", "ur5"])
def test_controller_kernels_match_the_loops_bit_for_bit(
    robot_name: str, request: pytest.FixtureRequest, loops, rng: np.random.Generator
) -> None:  # type: ignore[no-untyped-def]
    robot: RobotModel = request.getfixturevalue(robot_name)
    n = robot.nv
    q0 = rng.uniform(-1, 1, n)
    for fast, slow in zip(
        _controllers(robot, np.random.default_rng(7)),
        _controllers(robot, np.random.default_rng(7)),
        strict=True,
    ):
        fast.reset(0.0, q0, np.zeros(n), 1e-4)
        with loops:
            slow.reset(0.0, q0, np.zeros(n), 1e-4)
        f, s = fast._step_function(), slow._step_function()
        assert fast._fast is f and f.__name__.endswith("_kernel")
        assert slow._fast is None
        for k in range(40):  # the integrators (ζ, ξ_prev) evolve: compared every step
            qa = q0 + rng.uniform(-0.3, 0.3, n)
            va = rng.uniform(-2, 2, n)
            ref = rng.uniform(-1, 1, 3 * n).tolist()
            tf = f(k * 1e-4, qa.tolist(), va.tolist(), qa, va, ref)
            ts = s(k * 1e-4, qa.tolist(), va.tolist(), qa, va, ref)
            assert tf == ts, (type(fast).__name__, k)
        for name, value in fast.signals().items():
            np.testing.assert_array_equal(value, slow.signals()[name], err_msg=name)


@pytest.mark.parametrize(
    "drive",
    [Drive("torque"), Drive("torque", 5.0), Drive("voltage", 24.0), Drive("ideal")],
    ids=["torque", "torque-clipped", "voltage-clipped", "ideal"],
)
@pytest.mark.parametrize("robot_name", ["arm", "panda"])
@pytest.mark.parametrize("integrator", ["euler", "rk4"])
def test_plant_step_matches_the_loop_bit_for_bit(
    drive: Drive,
    robot_name: str,
    integrator: str,
    request: pytest.FixtureRequest,
    loops,
    rng: np.random.Generator,
) -> None:  # type: ignore[no-untyped-def]
    robot: RobotModel = request.getfixturevalue(robot_name).perturbed(1.2, payload=1.0)
    n = robot.nv
    motor = MotorParameters(resistance=rng.uniform(0.5, 2.0, n))
    fast, slow = Plant(robot, motor, drive), Plant(robot, motor, drive)
    q0, v0 = rng.uniform(-1, 1, n), rng.uniform(-1, 1, n)
    for p in (fast, slow):
        p.reset(q0, v0)
    fast.configure(2e-4, integrator)
    with loops:
        slow.configure(2e-4, integrator)
    assert fast.step.__name__ == f"{integrator}_step"
    assert slow.step == getattr(
        slow, f"_{integrator}_{'ideal' if drive.kind == 'ideal' else 'motor'}"
    )
    for k in range(100):
        u = rng.uniform(-30, 30, n).tolist()
        fast.step(u)
        slow.step(u)
        assert (fast.q, fast.v, fast.i) == (slow.q, slow.v, slow.i), k
        assert fast.voltage_current == slow.voltage_current and fast.torque == slow.torque, k
        np.testing.assert_array_equal(fast.qa, fast.q)  # the numpy mirrors follow
        np.testing.assert_array_equal(fast.va, fast.v)


def test_plant_reset_after_configure_keeps_the_step_function_valid(arm: RobotModel) -> None:
    """The generated step holds on to the state lists: reset() writes into them."""
    true = arm.perturbed(1.5, payload=3.0)
    used, fresh = Plant(true), Plant(true)
    used.configure(1e-4)
    for _ in range(50):
        used.step([1.0, -2.0, 3.0])
    used.reset([0.1, 0.2, 0.3], [0.0, 1.0, 0.0])
    fresh.reset([0.1, 0.2, 0.3], [0.0, 1.0, 0.0])
    fresh.configure(1e-4)
    assert used.i == [0.0, 0.0, 0.0] and used.voltage_current == [0.0] * 6
    for _ in range(20):
        used.step([1.0, 0.5, -0.5])
        fresh.step([1.0, 0.5, -0.5])
    assert (used.q, used.v, used.i) == (fresh.q, fresh.v, fresh.i)


def test_simulation_is_the_same_with_and_without_unrolling(arm: RobotModel, loops) -> None:  # type: ignore[no-untyped-def]
    true = arm.perturbed(1.5, payload=3.0)
    st = SimulationSettings(duration=0.05, log_rate=2000.0)

    def run() -> tuple[dict, dict]:  # type: ignore[type-arg]
        res = simulate(
            Plant(true), SlidingModeCompensatedController.paper(arm), PaperReference(), st
        )
        return {
            f: getattr(res.log, f) for f in ("q", "v", "command", "current")
        }, res.metrics.as_dict()

    log_fast, m_fast = run()
    with loops:
        log_slow, m_slow = run()
    for f in log_fast:
        np.testing.assert_array_equal(log_fast[f], log_slow[f], err_msg=f)
    assert m_fast == m_slow


@pytest.mark.parametrize(
    "x", [0.1, -0.0, 1e-310, -1.7976931348623157e308, 1 / 3, 60.0, 5e-324, math.pi]
)
def test_float_literals_round_trip_exactly(x: float) -> None:
    y = eval(_unroll.literal(x))
    assert y == x and math.copysign(1.0, y) == math.copysign(1.0, x)


@pytest.mark.parametrize("bad", [math.nan, math.inf, -math.inf, True])
def test_non_finite_or_bool_constants_are_refused(bad: object) -> None:
    with pytest.raises((ValueError, TypeError)):
        _unroll.literal(bad)


def test_generated_code_shows_in_tracebacks(arm: RobotModel) -> None:
    ctrl = InverseDynamicsVelocityController.paper(arm)
    ctrl.reset(0.0, np.zeros(3), np.zeros(3), 1e-5)
    kernel = ctrl._step_function()
    qa = np.zeros(3)
    with pytest.raises(IndexError) as info:
        kernel(0.0, [0.0] * 3, [0.0] * 3, qa, qa, [0.0] * 4)  # a reference row too short
    text = "".join(traceback.format_exception(info.value))
    assert (
        "smcvel_pin generated InverseDynamicsVelocityController_kernel" in text
        and "aa[0] = ref[3]" in text
    )


def test_large_robots_keep_the_loops(monkeypatch: pytest.MonkeyPatch, arm: RobotModel) -> None:
    monkeypatch.setattr(_unroll, "UNROLL_MAX_DOF", 2)
    ctrl = SlidingModeCompensatedController.paper(arm)
    ctrl.reset(0.0, np.zeros(3), np.zeros(3), 1e-5)
    assert ctrl._fast is None and ctrl._step_function() == ctrl._kernel
    plant = Plant(arm)
    plant.configure(1e-5)
    assert plant.step == plant._euler_motor


def test_subclasses_that_change_the_kernel_or_step_keep_their_code(arm: RobotModel) -> None:
    class Doubled(SlidingModeCompensatedController):
        def _kernel(self, t, q, v, qa, va, ref):  # type: ignore[no-untyped-def]
            return [2.0 * x for x in super()._kernel(t, q, v, qa, va, ref)]

    class Tuned(SlidingModeCompensatedController):  # same kernel: still straight-line
        pass

    ctrl, plain = Doubled.paper(arm), Tuned.paper(arm)
    for c in (ctrl, plain):
        c.reset(0.0, np.zeros(3), np.zeros(3), 1e-5)
    assert ctrl._fast is None and plain._fast is not None
    qa = np.array([0.1, 0.2, 0.3])
    ref = [0.5] * 9
    tau = ctrl._step_function()(0.0, qa.tolist(), qa.tolist(), qa, qa, ref)
    assert tau == [
        2.0 * x for x in plain._step_function()(0.0, qa.tolist(), qa.tolist(), qa, qa, ref)
    ]

    class Damped(Plant):
        def _euler_motor(self, u: list[float]) -> None:
            super()._euler_motor([0.5 * x for x in u])

    plant = Damped(arm)
    plant.configure(1e-5)
    assert plant.step == plant._euler_motor


def test_the_compiled_sources_are_bounded(monkeypatch: pytest.MonkeyPatch) -> None:
    import linecache

    monkeypatch.setattr(_unroll, "CACHE_SIZE", 3)
    monkeypatch.setattr(_unroll, "_compiled", type(_unroll._compiled)())
    fns = [
        _unroll.straight_line("f", "x", [["y{j} = x * {c}"], "return y0"], [{"c": c}], {})
        for c in (1.0, 2.0, 3.0, 4.0, 5.0)
    ]
    assert [f(2.0) for f in fns] == [2.0, 4.0, 6.0, 8.0, 10.0]
    files = [f.__code__.co_filename for f in fns]
    assert len(_unroll._compiled) == 3
    assert [name in linecache.cache for name in files] == [False, False, True, True, True]
    again = _unroll.straight_line("f", "x", [["y{j} = x * {c}"], "return y0"], [{"c": 5.0}], {})
    assert again.__code__ is fns[-1].__code__  # the same source is compiled once
