"""Family 4 of the bad-input battery: faults inside the loop are told truly: blamed on the
reference or the controller, with the time, the step and the partial result; runaway
position, current and voltage; a log too large for memory refused up front."""

from __future__ import annotations

import pickle
from typing import Any

import numpy as np
import pytest

from smcvel_pin import (
    Controller,
    FloatController,
    PaperReference,
    Plant,
    Reference,
    SimulationSettings,
    SimulationStoppedError,
    SlidingModeCompensatedController,
    load_robot,
    simulate,
)
from smcvel_pin.control import ConstantCommand
from smcvel_pin.exceptions import (
    CommandSizeError,
    ControllerFailedError,
    DimensionError,
    LogTooLargeError,
    ReferenceFailedError,
    SimulationDivergedError,
)
from smcvel_pin.sim import CallableReference

SHORT = SimulationSettings(duration=0.05)  # 5000 steps: two chunks


def _run(controller: Any = None, reference: Any = None, settings: Any = SHORT) -> Any:
    arm = load_robot("paper")
    ctrl = SlidingModeCompensatedController.paper(arm) if controller is None else controller
    return simulate(Plant(arm), ctrl, reference or PaperReference(), settings)


def _assert_partial(error: SimulationStoppedError, step: int, done: int) -> None:
    """The error's time and step agree, and its result stops before them (``done`` steps
    folded into its metrics)."""
    assert error.step == step and error.time == pytest.approx(step * 1e-5)
    assert f"step {step}" in str(error) and "error.result" not in str(error)
    result = error.result
    assert result is not None and not result.completed
    assert len(result.log) > 0 and result.log.t[-1] < error.time
    assert result.metrics.steps == done


def test_a_nan_from_the_reference_is_blamed_on_the_reference() -> None:
    ref = CallableReference(
        lambda t: np.where(t[:, None] >= 0.03, np.nan, 0.1 * np.ones((len(t), 3))),
        3,
        acceleration=lambda t: np.zeros((len(t), 3)),
        vectorized=True,
    )
    with pytest.raises(ReferenceFailedError) as info:
        _run(reference=ref)
    message = str(info.value)
    assert "the reference CallableReference gave a value that is not finite" in message
    assert "velocity q̇_d of joint 'joint1' is nan" in message
    assert "command" not in message
    _assert_partial(info.value, 3000, done=2999)


def test_an_exception_from_the_reference_carries_the_time_and_the_result() -> None:
    def velocity(t: float) -> list[float]:
        if t >= 0.02:
            raise RuntimeError("the trajectory server hung up")
        return [0.0, 0.0, 0.0]

    ref = CallableReference(velocity, 3, acceleration=lambda t: [0.0, 0.0, 0.0])
    with pytest.raises(ReferenceFailedError) as info:
        _run(reference=ref)
    assert "raised RuntimeError: the trajectory server hung up" in str(info.value)
    assert isinstance(info.value.__cause__, RuntimeError)
    _assert_partial(info.value, 2000, done=1999)


def test_a_reference_of_the_wrong_shape_is_blamed_on_it() -> None:
    class TwoJoints(Reference):
        def __init__(self) -> None:
            super().__init__(3)

        def velocity(self, t: Any) -> np.ndarray:
            return np.zeros((np.size(t), 2))

        def acceleration(self, t: Any) -> np.ndarray:
            return np.zeros((np.size(t), 2))

    with pytest.raises(ReferenceFailedError) as info:
        _run(reference=TwoJoints())
    message = str(info.value)
    assert "the reference TwoJoints raised DimensionError" in message
    assert "TwoJoints.velocity gave shape (1, 2)" in message and "expected (1, 3)" in message
    assert info.value.step == 0 and info.value.result is None


class Failing(Controller):
    """Raises ZeroDivisionError from t = 0.015 s on."""

    def compute(self, t, q, v, ref):  # type: ignore[no-untyped-def]
        if t >= 0.015:
            raise ZeroDivisionError("gain schedule: division by zero")
        return np.zeros(3)


def test_an_exception_from_the_controller_carries_the_time_and_the_result() -> None:
    with pytest.raises(ControllerFailedError) as info:
        _run(controller=Failing(3))
    message = str(info.value)
    assert message.startswith("the controller Failing raised ZeroDivisionError: gain schedule")
    assert isinstance(info.value.__cause__, ZeroDivisionError)
    _assert_partial(info.value, 1500, done=1500)


def test_the_error_pickles_with_its_fields() -> None:
    with pytest.raises(ControllerFailedError) as info:
        _run(controller=Failing(3), settings=SimulationSettings(duration=0.02))
    back = pickle.loads(pickle.dumps(info.value))
    assert type(back) is ControllerFailedError and str(back) == str(info.value)
    assert back.step == 1500 and len(back.result.log) == len(info.value.result.log)


class Short(FloatController):
    def step(self, t, q, v, qa, va, ref):  # type: ignore[no-untyped-def]
        return [0.0, 0.0] if t >= 0.01 else [0.0, 0.0, 0.0]


class Words(FloatController):
    def step(self, t, q, v, qa, va, ref):  # type: ignore[no-untyped-def]
        return ["up", "down", "stop"] if t >= 0.01 else [0.0, 0.0, 0.0]


def test_a_command_of_the_wrong_size_is_blamed_on_the_controller() -> None:
    with pytest.raises(CommandSizeError) as info:
        _run(controller=Short(3))
    assert "the controller Short returned [0.0, 0.0], expected a list of 3 numbers" in str(
        info.value
    )
    assert isinstance(info.value, DimensionError)
    _assert_partial(info.value, 1000, done=1000)


def test_a_command_that_is_not_numbers_is_blamed_on_the_controller() -> None:
    with pytest.raises(ControllerFailedError, match=r"Words returned \['up', 'down', 'stop'\]"):
        _run(controller=Words(3))


def test_an_exception_in_reset_is_blamed_on_the_controller() -> None:
    class NoReset(ConstantCommand):
        def reset(self, *args: Any) -> None:
            raise OSError("calibration file missing")

    with pytest.raises(ControllerFailedError, match="NoReset raised OSError in reset()") as info:
        _run(controller=NoReset(3))
    assert info.value.step == 0 and info.value.result is None


def test_ctrl_c_in_a_controller_still_stops_the_run() -> None:
    class Interrupted(FloatController):
        def step(self, t, q, v, qa, va, ref):  # type: ignore[no-untyped-def]
            raise KeyboardInterrupt

    with pytest.raises(KeyboardInterrupt):
        _run(controller=Interrupted(3))


@pytest.mark.parametrize(
    ("limit", "quantity", "unit"),
    [
        ({"max_position": 0.05}, "position", "rad"),
        ({"max_current": 50.0}, "current", "A"),
        ({"max_voltage": 100.0}, "voltage", "V"),
    ],
)
def test_runaway_position_current_and_voltage_are_divergence(
    limit: dict[str, float], quantity: str, unit: str
) -> None:
    settings = SimulationSettings(duration=0.5, **limit)
    with pytest.raises(SimulationDivergedError) as info:
        _run(settings=settings)
    error = info.value
    assert error.quantity == quantity and abs(error.value) > next(iter(limit.values()))
    message = str(error)
    assert f"the {quantity} of joint '{error.joint_name}' is" in message
    assert f"beyond the limit {next(iter(limit.values())):g} {unit}" in message
    assert "joint 0" not in message and "error.result" not in message
    assert error.result is not None and error.step >= 1


def test_the_default_limits_are_far_above_the_papers_run() -> None:
    s = SimulationSettings()
    # the paper's experiment peaks at 5.2e4 V, 8.9e3 A, 5 rad/s and 2.9 rad
    assert s.max_voltage >= 100 * 5.2e4 and s.max_current >= 100 * 8.9e3
    assert s.max_speed >= 1000 * 5.0 and s.max_position >= 1000 * 2.9


def test_a_log_too_large_for_memory_is_refused_before_the_run() -> None:
    settings = SimulationSettings(duration=1e5, log_rate=1e5)
    with pytest.raises(LogTooLargeError) as info:
        _run(controller=ConstantCommand(3), settings=settings)
    message = str(info.value)
    assert "the log of this run would need about" in message and "TB" in message
    assert "10,000,000,001 rows at log_rate = 100000 Hz over duration = 100000 s" in message
    assert "memory available" in message


def test_bad_limits_are_refused() -> None:
    with pytest.raises(ValueError, match="max_current = 0.0 A is not allowed: it must be > 0"):
        SimulationSettings(max_current=0.0)
