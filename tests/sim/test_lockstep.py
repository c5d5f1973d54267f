"""simulate_lockstep against simulate's Python loop, run by run, bit for bit: every law,
switching function and reading of β, each drive, friction, sensors (encoder, differencing,
noise, delay), controller and log periods, runs that diverge in the middle of a group,
and the runs it leaves to the Python loop (trips of 10-200 ms)."""

from __future__ import annotations

import dataclasses
from typing import Any

import numpy as np
import pytest
from native.nativeutil import assert_same

from smcvel_pin import RobotModel
from smcvel_pin.control import (
    LAWS,
    PAPER_VELOCITY_GAINS,
    InverseDynamicsVelocityController,
    SlidingModeCompensatedController,
    SlidingModeGains,
    VelocityGains,
)
from smcvel_pin.control.lockstep import LOCKSTEP_LAWS
from smcvel_pin.control.switching import SWITCHING_FUNCTIONS
from smcvel_pin.exceptions import DimensionError, InvalidInputError, SimulationStoppedError
from smcvel_pin.model.motor import Drive, MotorParameters
from smcvel_pin.sim import PaperReference, Sensing, SimulationSettings, simulate
from smcvel_pin.sim.lockstep import lockstep_supported, simulate_lockstep
from smcvel_pin.sim.plant import Plant

SHORT = SimulationSettings(step=1e-5, duration=0.01, log_rate=10_000.0)


def plants(arm: RobotModel, count: int, drive: Drive | None = None, friction: bool = True) -> list:
    """Different true plants: inertia, payload, motor and friction vary run to run (the
    Coulomb law: the lockstep loop has no stiction, Karnopp's plants run alone)."""
    out = []
    for r in range(count):
        true = arm.perturbed(
            1.0 + 0.2 * r,
            payload=1.5 * r,
            viscous=0.5 * r if friction else None,
            coulomb=0.8 * r if friction else None,
        )
        motor = MotorParameters(resistance=1.26 * (1 + 0.05 * r), inductance=1e-3 * (1 + 0.1 * r))
        drive = drive if drive is not None else Drive(nominal_motor=MotorParameters())
        out.append(Plant(true, motor, drive, friction="coulomb"))
    return out


def smc(arm: RobotModel, count: int, **kw: Any) -> list:
    gains = SlidingModeGains(**{"delta": 0.01, **kw})
    return [
        SlidingModeCompensatedController(arm, VelocityGains(kv=60.0 + r, ki=900.0), gains)
        for r in range(count)
    ]


def compare(
    make: Any, settings: SimulationSettings = SHORT, sensing: Any = None, seeds: Any = None,
    alone: list | None = None, reference: Any = PaperReference, **kw: Any,
) -> list:  # fmt: skip
    """Every run of ``make()`` through simulate and through one simulate_lockstep call;
    every run in lockstep, or as ``alone`` says (per run: None, or "python")."""
    ps, cs = make()
    sensings = sensing if isinstance(sensing, list) else [sensing or Sensing()] * len(ps)
    expected = []
    for r, (p, c) in enumerate(zip(ps, cs, strict=True)):
        s = settings if seeds is None else dataclasses.replace(settings, seed=seeds[r])
        try:
            expected.append(
                simulate(p, c, reference(), s, sensing=sensings[r], backend="python", **kw)
            )
        except SimulationStoppedError as exc:
            expected.append(exc)
    ps, cs = make()
    got = simulate_lockstep(ps, cs, reference(), settings, sensing=sensing, seeds=seeds, **kw)
    backends = []
    for e, g in zip(expected, got, strict=True):
        res = getattr(g, "result", g)
        backends.append(res.backend)
        assert_same(e, g, res.backend)
    assert backends == [loop or "lockstep" for loop in (alone or [None] * len(ps))], backends
    return got


@pytest.mark.parametrize("switching", sorted(SWITCHING_FUNCTIONS))
@pytest.mark.parametrize("law", LAWS)
def test_every_law_and_switching_function(arm: RobotModel, law: str, switching: str) -> None:
    out = compare(lambda: (plants(arm, 3), smc(arm, 3, law=law, switching=switching)))
    assert all(r.backend == "lockstep" for r in out)


def test_inverse_dynamics_and_beta_on_the_velocity(arm: RobotModel) -> None:
    ids = [
        InverseDynamicsVelocityController(arm, VelocityGains(kv=50.0 + 5 * r, ki=800.0))
        for r in range(3)
    ]
    compare(lambda: (plants(arm, 3), ids))
    per_joint = dict(alpha=(700.0, 750.0, 800.0), beta_on="velocity")
    compare(lambda: (plants(arm, 3), smc(arm, 3, **per_joint)))


@pytest.mark.parametrize(
    "drive",
    [Drive("ideal"), Drive("voltage"), Drive("torque", voltage_limit=40.0)],
    ids=["ideal", "voltage", "torque-limit"],
)
def test_every_drive(arm: RobotModel, drive: Drive) -> None:
    compare(lambda: (plants(arm, 3, drive), smc(arm, 3)))


@pytest.mark.parametrize(
    "sensing",
    [
        Sensing(encoder_resolution=2 * np.pi / 4096, velocity="difference"),
        Sensing(position_noise=1e-4, velocity_noise=1e-2, delay=2),
        Sensing(encoder_resolution=1e-5, position_noise=1e-5, velocity="difference", delay=1),
    ],
    ids=["encoder-difference", "noise-delay", "all"],
)
def test_sensors_with_a_seed_per_run(arm: RobotModel, sensing: Sensing) -> None:
    compare(lambda: (plants(arm, 3), smc(arm, 3)), sensing=sensing, seeds=[3, 1, 4])


def test_sensors_that_differ_from_run_to_run(arm: RobotModel) -> None:
    sensing = [Sensing(encoder_resolution=r) for r in (1e-4, 1e-5, 1e-6)]
    compare(lambda: (plants(arm, 3), smc(arm, 3)), sensing=sensing)


@pytest.mark.parametrize(("every", "rate"), [(4, 10_000.0), (3, 1_000.0), (1, 100.0)])
def test_controller_and_log_periods(arm: RobotModel, every: int, rate: float) -> None:
    s = dataclasses.replace(SHORT, controller_period=every * 1e-5, log_rate=rate, duration=0.012)
    compare(lambda: (plants(arm, 2), smc(arm, 2)), settings=s, chunk=500)


def test_runs_that_diverge_in_the_middle_of_a_group(arm: RobotModel) -> None:
    """Runs that stop (here on the current limit: the heavier payloads need more than
    4 kA) are dropped from the group at their chunk; the others go on, each as alone."""
    s = dataclasses.replace(SHORT, duration=0.2, log_rate=1000.0, max_current=4000.0)
    out = compare(lambda: (plants(arm, 4), smc(arm, 4)), settings=s, chunk=1000)
    stopped = [isinstance(x, SimulationStoppedError) for x in out]
    assert stopped == [False, False, True, True]
    assert out[2].step != out[3].step
    # a stopped run's error is a record: no traceback keeping the group's arrays alive
    assert out[2].__traceback__ is None and out[3].result is not None


class _FailingReference(PaperReference):
    """The paper's reference, raising after t = 6 ms (a user's reference that fails)."""

    def velocity_and_acceleration(self, t: Any) -> Any:
        if (np.atleast_1d(t) > 0.006).any():
            raise RuntimeError("boom")
        return super().velocity_and_acceleration(t)


def test_a_reference_that_fails_mid_trip(arm: RobotModel) -> None:
    """The group's shared reference raises: its runs go alone on the Python loop, which
    reports where it failed, each with what it recorded."""
    out = compare(
        lambda: (plants(arm, 3), smc(arm, 3)),
        reference=_FailingReference,
        chunk=1000,
        alone=["python"] * 3,
    )
    assert all(type(x).__name__ == "ReferenceFailedError" for x in out)


def test_what_it_leaves_to_the_python_loop(arm: RobotModel) -> None:
    """RK4, another controller class: the same outcome, from the Python loop."""
    rk4 = dataclasses.replace(SHORT, integrator="rk4")
    assert not lockstep_supported(plants(arm, 1)[0], smc(arm, 1)[0], rk4)
    stiction = Plant(arm.perturbed(coulomb=1.0))  # Karnopp's law, f_s = f_c = 1 N m
    assert not lockstep_supported(stiction, smc(arm, 1)[0], SHORT)
    assert lockstep_supported(Plant(arm), smc(arm, 1)[0], SHORT)  # f_s = 0: no stiction
    limited = Plant(arm, drive=Drive(current_limit=10.0))
    assert not lockstep_supported(limited, smc(arm, 1)[0], SHORT)

    class Mine(SlidingModeCompensatedController):
        pass

    def make() -> tuple[list, list]:
        ps = plants(arm, 3)
        return ps, [Mine(arm, PAPER_VELOCITY_GAINS, SlidingModeGains(delta=0.01)), *smc(arm, 2)]

    compare(make, alone=["python", None, None])
    assert Mine not in LOCKSTEP_LAWS
    compare(lambda: (plants(arm, 2), smc(arm, 2)), settings=rk4, alone=["python", "python"])


def test_signals_of_the_runs_left_after_one_stops(arm: RobotModel) -> None:
    """A run stops (the heaviest, first in the group); the next log row comes before the
    next control step (a controller period of 10 steps, a log row every 3, a chunk that
    divides neither): the survivors' logged signals are their own."""
    s = SimulationSettings(
        step=1e-5, duration=0.2, log_rate=1e5 / 3, max_current=2500.0, controller_period=1e-4
    )
    ids = [InverseDynamicsVelocityController(arm) for _ in range(4)]
    out = compare(lambda: (plants(arm, 4)[::-1], ids), settings=s, chunk=997)
    assert [isinstance(x, SimulationStoppedError) for x in out] == [True, True, False, False]
    short = dataclasses.replace(s, duration=0.01003, controller_period=4e-5, log_rate=1e5)
    compare(lambda: (plants(arm, 4)[::-1], ids), settings=short, chunk=500)  # t = T


def test_a_run_whose_controller_fails_to_start(arm: RobotModel) -> None:
    """One run's reset() raises: that run's outcome is the error simulate raises, the
    others run."""

    class Broken(SlidingModeCompensatedController):
        def reset(self, t0: float, q0: Any, v0: Any, period: float) -> None:
            raise RuntimeError("no calibration file")

    cs = [*smc(arm, 2), Broken(arm)]
    out = simulate_lockstep(plants(arm, 3), cs, PaperReference(), SHORT)
    assert [type(x).__name__ for x in out] == [
        "SimulationResult",
        "SimulationResult",
        "ControllerFailedError",
    ]
    assert "no calibration file" in str(out[2]) and out[2].__traceback__ is None


def test_the_objects_end_as_after_simulate(arm: RobotModel) -> None:
    """The plant's state, the controller's integrators and its last signals end where
    simulate leaves them; a run left alone is reset once."""
    p1, c1 = plants(arm, 1)[0], smc(arm, 1)[0]
    simulate(p1, c1, PaperReference(), SHORT, backend="python")
    p2, c2 = plants(arm, 1)[0], smc(arm, 1)[0]
    simulate_lockstep([p2], [c2], PaperReference(), SHORT)
    for name in ("q", "v", "i", "voltage", "mean_current", "torque"):
        assert getattr(p1, name) == getattr(p2, name), name
    np.testing.assert_array_equal(p1.qa, p2.qa)
    assert c1._zeta == c2._zeta and c1._xi_prev == c2._xi_prev
    assert list(c1.signals()) == list(c2.signals())
    for name, value in c1.signals().items():
        np.testing.assert_array_equal(value, c2.signals()[name], err_msg=name)

    class Counting(SlidingModeCompensatedController):
        resets = 0

        def reset(self, t0: float, q0: Any, v0: Any, period: float) -> None:
            type(self).resets += 1
            super().reset(t0, q0, v0, period)

    simulate_lockstep(plants(arm, 1), [Counting(arm)], PaperReference(), SHORT)
    assert Counting.resets == 1


def test_bad_input_before_any_step(arm: RobotModel) -> None:
    ps, cs = plants(arm, 2), smc(arm, 2)
    with pytest.raises(DimensionError, match="one controller per plant"):
        simulate_lockstep(ps, cs[:1], PaperReference(), SHORT)
    with pytest.raises(DimensionError, match="one seed per run"):
        simulate_lockstep(ps, cs, PaperReference(), SHORT, seeds=[1])
    with pytest.raises(InvalidInputError, match="one Sensing or one per run"):
        simulate_lockstep(ps, cs, PaperReference(), SHORT, sensing=[Sensing()])
    with pytest.raises(DimensionError, match="q0"):
        simulate_lockstep(ps, cs, PaperReference(), SHORT, q0=[0.0])
    with pytest.raises(InvalidInputError, match="controllers must be a list of Controller"):
        simulate_lockstep(ps, cs[0], PaperReference(), SHORT)
    with pytest.raises(InvalidInputError, match=r"plants\[1\] must be a Plant"):
        simulate_lockstep([ps[0], "plant"], cs, PaperReference(), SHORT)
    with pytest.raises(InvalidInputError, match="no runs"):
        simulate_lockstep([], [], PaperReference(), SHORT)
    with pytest.raises(InvalidInputError, match="one SimulationSettings shared by every run"):
        simulate_lockstep(ps, cs, PaperReference(), [SHORT, SHORT])
