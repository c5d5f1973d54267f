"""The native loop against the Python loop, bit for bit: every drive, integrator, law, φ,
baseline, controller period, sensor, friction, robot and chunk size (short trips: the
Python side of each comparison is the slow one)."""

from __future__ import annotations

import dataclasses
from typing import Any

import numpy as np
import pytest
from nativeutil import compare, needs_native, run

from smcvel_pin import RobotModel
from smcvel_pin.control import (
    LAWS,
    PAPER_VELOCITY_GAINS,
    InverseDynamicsVelocityController,
    SlidingModeCompensatedController,
    SlidingModeGains,
)
from smcvel_pin.experiments import PaperExperiment, controller_factories
from smcvel_pin.experiments.compare import COMPARE_CONTROLLERS
from smcvel_pin.model.motor import Drive
from smcvel_pin.sim import Sensing, SimulationSettings
from smcvel_pin.sim.plant import Plant
from smcvel_pin.sim.references import PaperReference, SinusoidReference

pytestmark = needs_native


def reference_for(robot: RobotModel) -> tuple[Any, np.ndarray]:
    if robot.name == "dd3dof":
        return PaperReference(), np.zeros(3)
    return SinusoidReference.for_robot(robot)


def smc_setup(
    robot: RobotModel,
    *,
    drive: Drive | None = None,
    smc: SlidingModeGains | None = None,
    viscous: float | None = None,
    coulomb: float | None = None,
) -> Any:
    smc = smc if smc is not None else SlidingModeGains(delta=0.01)

    def make() -> tuple[Any, Any, Any]:
        true = robot.perturbed(1.5, payload=3.0, viscous=viscous, coulomb=coulomb)
        plant = Plant(true, drive=drive if drive is not None else Drive())
        return (
            plant,
            SlidingModeCompensatedController(robot, PAPER_VELOCITY_GAINS, smc),
            (reference_for(robot)[0]),
        )

    return make


SHORT = SimulationSettings(step=1e-5, duration=0.01, log_rate=10_000.0)


@pytest.mark.parametrize("integrator", ["euler", "rk4"])
@pytest.mark.parametrize(
    "drive",
    [Drive("torque"), Drive("ideal"), Drive("voltage"), Drive("torque", voltage_limit=40.0)],
    ids=["torque", "ideal", "voltage", "torque-limit"],
)
def test_every_drive_and_integrator(arm: RobotModel, drive: Drive, integrator: str) -> None:
    s = SimulationSettings(step=1e-5, duration=0.01, log_rate=10_000.0, integrator=integrator)
    py, _ = compare(smc_setup(arm, drive=drive), s)
    if drive.voltage_limit is not None and not isinstance(py, Exception):
        assert np.max(np.abs(py.log.voltage)) == pytest.approx(40.0)  # the limit is hit


def test_voltage_drive_with_nominal_motor(arm: RobotModel) -> None:
    from smcvel_pin.model.motor import MotorParameters

    drive = Drive("torque", nominal_motor=MotorParameters(resistance=1.0, back_emf=0.3))
    compare(smc_setup(arm, drive=drive), SHORT)


@pytest.mark.parametrize("switching", ["eq56", "sat", "tanh", "sign"])
@pytest.mark.parametrize("law", LAWS)
def test_every_law_and_switching_function(arm: RobotModel, law: str, switching: str) -> None:
    smc = SlidingModeGains(delta=0.01, law=law, switching=switching)
    compare(smc_setup(arm, smc=smc), SHORT)


def test_beta_on_the_velocity_and_per_joint_gains(arm: RobotModel) -> None:
    smc = SlidingModeGains(
        c=(50.0, 60.0, 70.0),
        alpha=(700.0, 750.0, 800.0),
        delta=(0.01, 0.02, 0.05),
        beta_on="velocity",
    )
    compare(smc_setup(arm, smc=smc), SHORT)


@pytest.mark.parametrize("name", COMPARE_CONTROLLERS)
def test_every_baseline(arm: RobotModel, name: str) -> None:
    """oracle (ID on the true model), id, smc, pi, bl-smc, st-smc, tde as `compare` tunes
    them; the native run's signals are the Python controller's, in its order."""
    config = PaperExperiment()

    def make() -> tuple[Any, Any, Any]:
        plant = config.plant(arm)
        return (
            plant,
            controller_factories(config, arm, plant, names=[name])[name](),
            (PaperReference()),
        )

    py, _ = compare(make, SHORT)
    assert py.log.signals  # every built-in logs its signals


def test_constant_command_and_a_start_in_motion(arm: RobotModel) -> None:
    from smcvel_pin.control import ConstantCommand

    def make() -> tuple[Any, Any, Any]:
        return (
            Plant(arm, drive=Drive("ideal")),
            ConstantCommand(3, [1.0, -2.0, 0.5]),
            (PaperReference()),
        )

    compare(make, SHORT, q0=[0.1, -0.2, 0.3], v0=[0.5, 0.0, -1.0])


@pytest.mark.parametrize("integrator", ["euler", "rk4"])
def test_a_trip_that_starts_held(arm: RobotModel, integrator: str) -> None:
    s = SimulationSettings(duration=0.01, integrator=integrator, initial_current="holding")
    py, _ = compare(smc_setup(arm, coulomb=2.0), s, q0=[0.1, -0.2, 0.3], v0=[0.5, 0.0, -1.0])
    zero = run(
        smc_setup(arm, coulomb=2.0),
        "native",
        dataclasses.replace(s, initial_current="zero"),
        q0=[0.1, -0.2, 0.3],
        v0=[0.5, 0.0, -1.0],
    )
    assert py.log.current[0].tolist() != zero.log.current[0].tolist()  # the start differs


@pytest.mark.parametrize("integrator", ["euler", "rk4"])
def test_controller_period_is_not_the_step(arm: RobotModel, integrator: str) -> None:
    """Tc = 5 h, log period 3 h (not a multiple of Tc), T not a multiple of Tc, odd chunks."""
    s = SimulationSettings(
        step=1e-5,
        duration=0.00999,
        controller_period=5e-5,
        log_rate=1 / 3e-5,
        integrator=integrator,
    )
    compare(smc_setup(arm), s, chunk=7)
    compare(smc_setup(arm), SimulationSettings(step=1e-5, duration=0.01, controller_period=1e-4))


@pytest.mark.parametrize(
    "sensing",
    [
        Sensing(encoder_resolution=2 * np.pi / 2**16, velocity="difference"),
        Sensing(position_noise=1e-5, velocity_noise=1e-3),
        Sensing(delay=3),
        Sensing(
            encoder_resolution=2 * np.pi / 2**14,
            velocity="difference",
            position_noise=2e-5,
            velocity_noise=1e-2,
            delay=2,
        ),
        Sensing(velocity_noise=1e-3),  # σ_q = 0: the zero samples are added too
    ],
    ids=["quantized-difference", "noise", "delay", "all", "velocity-noise"],
)
def test_every_sensor(arm: RobotModel, sensing: Sensing) -> None:
    s = SimulationSettings(
        step=1e-5, duration=0.01, controller_period=2e-5, log_rate=10_000.0, seed=3
    )
    compare(smc_setup(arm), s, sensing=sensing)


@pytest.mark.parametrize("drive", [Drive("ideal"), Drive("torque")], ids=["ideal", "torque"])
def test_joint_friction(arm: RobotModel, drive: Drive) -> None:
    compare(smc_setup(arm, drive=drive, viscous=0.5, coulomb=2.0), SHORT)
    s = SimulationSettings(step=1e-5, duration=0.01, log_rate=10_000.0, integrator="rk4")
    compare(smc_setup(arm, drive=drive, viscous=(0.1, 0.2, 0.3), coulomb=1.0), s)


@pytest.mark.parametrize("name", ["ur5", "panda"])
def test_ur5_and_panda(name: str, request: pytest.FixtureRequest) -> None:
    robot = request.getfixturevalue(name)
    _, q0 = reference_for(robot)
    compare(smc_setup(robot), SHORT, q0=q0)
    s = SimulationSettings(step=1e-5, duration=0.005, log_rate=10_000.0, integrator="rk4")

    def make() -> tuple[Any, Any, Any]:
        plant = Plant(robot.perturbed(1.5, payload=3.0), drive=Drive("torque", voltage_limit=30.0))
        return plant, InverseDynamicsVelocityController(robot), reference_for(robot)[0]

    compare(make, s, q0=q0)


@pytest.mark.parametrize("chunk", [1, 7, 333, 100_000])
def test_any_chunk_size(arm: RobotModel, chunk: int) -> None:
    s = SimulationSettings(step=1e-5, duration=0.004, log_rate=20_000.0)
    compare(smc_setup(arm), s, chunk=chunk)


def test_the_paper_delta_chatters_identically(arm: RobotModel) -> None:
    """δ = 0.001 (the paper's: a limit cycle of the sampled switching term): the same L2_T
    (within 1 % is asked; bit for bit is what is got) and the same limit-cycle frequency,
    from a log at 100 kHz over a short window."""
    s = SimulationSettings(step=1e-5, duration=0.02, log_rate=100_000.0)
    py, nat = compare(smc_setup(arm, smc=SlidingModeGains()), s)
    assert abs(nat.metrics.L2 - py.metrics.L2) <= 0.01 * py.metrics.L2

    def cycle_frequency(result: Any) -> float:
        u = result.log.command[len(result.log) // 2 :, 0]  # the last 10 ms
        spectrum = np.abs(np.fft.rfft(u - u.mean()))
        freqs = np.fft.rfftfreq(len(u), 1e-5)
        return float(freqs[np.argmax(spectrum[1:]) + 1])

    assert cycle_frequency(py) == cycle_frequency(nat) > 1000.0  # a fast limit cycle
    assert py.metrics.chattering == nat.metrics.chattering > 0.0
