"""Sensors between the plant and the controller: quantization, differencing, noise, delay."""

from __future__ import annotations

import numpy as np
import pytest

from smcvel_pin import (
    Controller,
    Drive,
    PaperReference,
    Plant,
    RobotModel,
    Sensing,
    SimulationSettings,
    SlidingModeCompensatedController,
    simulate,
)
from smcvel_pin.control import ConstantCommand
from smcvel_pin.exceptions import InvalidInputError, UnknownNameError


class Recorder(Controller):
    """Zero command; keeps what it was given to measure."""

    def __init__(self, nv: int) -> None:
        super().__init__(nv)
        self.seen: list[tuple[np.ndarray, np.ndarray]] = []

    def compute(self, t, q, v, ref):  # type: ignore[no-untyped-def]
        self.seen.append((np.array(q), np.array(v)))
        return np.zeros(self.nv)


def free_run(arm: RobotModel, sensing: Sensing, period: float = 1e-4, **settings):  # type: ignore[no-untyped-def]
    """The passive arm falling from q = 0 (ideal drive, zero torque), seen by the sensors."""
    rec = Recorder(3)
    s = SimulationSettings(step=1e-5, duration=0.05, controller_period=period, **settings)
    res = simulate(Plant(arm, drive=Drive("ideal")), rec, PaperReference(), s, sensing=sensing)
    q_true = simulate(
        Plant(arm, drive=Drive("ideal")),
        ConstantCommand(3),
        PaperReference(),
        SimulationSettings(step=1e-5, duration=0.05, log_rate=1 / period),
    ).log
    return rec.seen, res, q_true


def test_exact_sensing_sees_the_state(arm: RobotModel) -> None:
    seen, _, truth = free_run(arm, Sensing())
    q = np.array([s[0] for s in seen])
    np.testing.assert_array_equal(q, truth.q[: len(q)])


def test_quantization_and_differenced_velocity(arm: RobotModel) -> None:
    r = 2 * np.pi / 4096
    seen, _, truth = free_run(arm, Sensing(encoder_resolution=r, velocity="difference"))
    q = np.array([s[0] for s in seen])
    v = np.array([s[1] for s in seen])
    qt = truth.q[: len(q)]
    np.testing.assert_allclose(q, r * np.round(qt / r), rtol=0, atol=1e-15)  # whole counts
    assert np.max(np.abs(q - qt)) <= r / 2 + 1e-15
    np.testing.assert_allclose(v[1:], np.diff(q, axis=0) / 1e-4, rtol=1e-12, atol=1e-9)
    assert np.all(v[0] == 0.0)


def test_a_delay_of_d_periods_shows_the_measurement_of_d_periods_earlier(arm: RobotModel) -> None:
    seen0, _, _ = free_run(arm, Sensing())
    seen2, _, _ = free_run(arm, Sensing(delay=2))
    q0 = np.array([s[0] for s in seen0])
    q2 = np.array([s[0] for s in seen2])
    np.testing.assert_array_equal(q2[2:], q0[:-2])
    np.testing.assert_array_equal(q2[:2], q0[:1].repeat(2, axis=0))


def test_noise_is_white_seeded_and_chunk_invariant(arm: RobotModel) -> None:
    sensing = Sensing(position_noise=1e-3, velocity_noise=0.05)
    seen, _, truth = free_run(arm, sensing)
    q = np.array([s[0] for s in seen])
    v = np.array([s[1] for s in seen])
    dq = q - truth.q[: len(q)]
    dv = v - truth.v[: len(v)]
    assert np.std(dq) == pytest.approx(1e-3, rel=0.1) and abs(np.mean(dq)) < 2e-4
    assert np.std(dv) == pytest.approx(0.05, rel=0.1)
    again, _, _ = free_run(arm, sensing)
    np.testing.assert_array_equal(q, np.array([s[0] for s in again]))
    other, _, _ = free_run(arm, sensing, seed=7)
    assert not np.array_equal(q, np.array([s[0] for s in other]))
    settings = SimulationSettings(step=1e-5, duration=0.01, controller_period=2e-5)

    def run(chunk: int):  # type: ignore[no-untyped-def]
        ctrl = SlidingModeCompensatedController.paper(arm, delta=0.05)
        plant = Plant(arm.perturbed(1.5, payload=3.0))
        return simulate(plant, ctrl, PaperReference(), settings, sensing=sensing, chunk=chunk)

    a, b = run(4096), run(37)
    np.testing.assert_array_equal(a.log.v, b.log.v)
    assert a.log.metadata["sensing"]["position_noise"] == 1e-3


@pytest.mark.parametrize(
    ("kwargs", "error", "text"),
    [
        ({"encoder_resolution": 0.0}, InvalidInputError, "encoder_resolution = 0.0 rad"),
        ({"velocity": "observer"}, UnknownNameError, "unknown velocity source 'observer'"),
        ({"position_noise": -1.0}, InvalidInputError, "position_noise = -1.0"),
        ({"delay": 1.5}, InvalidInputError, "delay = 1.5 is not allowed"),
        ({"delay": -1}, InvalidInputError, "delay = -1 is not allowed"),
    ],
)
def test_bad_sensing(kwargs, error, text) -> None:  # type: ignore[no-untyped-def]
    with pytest.raises(error, match=text):
        Sensing(**kwargs)


def test_bad_seed_and_sensing_type(arm: RobotModel) -> None:
    with pytest.raises(InvalidInputError, match="seed = 1.5 is not allowed"):
        SimulationSettings(seed=1.5)  # type: ignore[arg-type]
    with pytest.raises(InvalidInputError, match="sensing must be a Sensing, got dict"):
        simulate(Plant(arm), ConstantCommand(3), PaperReference(), sensing={"delay": 1})  # type: ignore[arg-type]
