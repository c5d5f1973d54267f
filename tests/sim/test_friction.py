"""Dry friction with stiction (Karnopp's stick band) against known answers, on both loops.

- a held arm stays at rest (the old Coulomb law chatters: DESIGN.md fact 21);
- a joint under a ramp of torque breaks away when the ramp reaches f_s, at t* = f_s / r,
  then slides under r t − f_c;
- a mass on a spring dragged at constant speed sticks and slips with the period derived
  in :func:`stick_slip_period`.
"""

from __future__ import annotations

import math
from dataclasses import replace

import numpy as np
import pytest
from helpers import needs_native, rotor
from native.nativeutil import assert_same

from smcvel_pin import Drive, Plant, RobotModel, load_robot
from smcvel_pin.control import (
    ConstantCommand,
    SlidingModeCompensatedController,
    SlidingModeGains,
    VelocityGains,
)
from smcvel_pin.exceptions import InvalidInputError
from smcvel_pin.sim import PaperReference, SimulationSettings, SinusoidReference, simulate

HELD = SimulationSettings(duration=0.2, initial_current="holding")


def _held(true: RobotModel, q0: list[float], law: str) -> tuple[Plant, ConstantCommand, object]:
    """The true arm commanded its own gravity torque from the holding current."""
    n = true.nv
    ref = PaperReference() if true.is_paper_arm else SinusoidReference([0.0] * n, [1.0] * n)
    return Plant(true, friction=law), ConstantCommand(n, true.gravity(q0).tolist()), ref


ARMS = {
    "paper-fc2": (lambda: load_robot("paper").perturbed(coulomb=2.0), [0.3, -0.5, 0.8]),
    "xarm7-urdf": (lambda: load_robot("xarm7"), [0.3] * 7),
}


@pytest.mark.parametrize("arm", list(ARMS))
@pytest.mark.parametrize("integrator", ["euler", "rk4"])
def test_a_held_arm_with_coulomb_friction_rests(arm: str, integrator: str) -> None:
    make, q0 = ARMS[arm]
    true = make()
    assert np.all(true.model.friction > 0.0)
    settings = replace(HELD, integrator=integrator)
    rest = simulate(*_held(true, q0, "karnopp"), settings, q0=q0, loop="python")
    assert np.max(np.abs(rest.log.v)) <= 1e-9
    if integrator == "euler":  # the old law: the round-off velocity draws ±f_c, it chatters
        old = simulate(*_held(true, q0, "coulomb"), settings, q0=q0, loop="python")
        assert np.max(np.abs(old.log.v)) > 1e-5


@needs_native
@pytest.mark.parametrize("arm", list(ARMS))
@pytest.mark.parametrize("law", ["karnopp", "coulomb"])
@pytest.mark.parametrize("integrator", ["euler", "rk4"])
def test_a_held_arm_the_same_on_both_loops(arm: str, law: str, integrator: str) -> None:
    make, q0 = ARMS[arm]
    true = make()
    settings = replace(HELD, duration=0.05, integrator=integrator)
    py, nat = (
        simulate(*_held(true, q0, law), settings, q0=q0, loop=b) for b in ("python", "native")
    )
    assert_same(py, nat)
    if law == "karnopp":
        assert np.max(np.abs(nat.log.v)) <= 1e-9


def _ramp(plant: Plant, rate: float, h: float, steps: int) -> tuple[np.ndarray, np.ndarray]:
    """Velocities and positions of a rotor at rest under the torque u = rate·t_k."""
    plant.reset([0.0], [0.0])
    plant.configure(h)
    v, q = np.empty(steps), np.empty(steps)
    for k in range(steps):
        plant.step([rate * k * h])
        v[k], q[k] = plant.v[0], plant.q[0]
    return v, q


def test_a_joint_under_a_ramp_breaks_away_when_the_torque_reaches_static_friction() -> None:
    """J q̈ = r t − τ_f: stuck while r t <= f_s, so the break-away time is t* = f_s / r; then
    it slides, v(t) = (r (t² − t*²)/2 − f_c (t − t*)) / J. With the Euler step the command
    of step k is r k h: the first step that moves is the first k with r k h > f_s."""
    J, fs, fc, rate, h, dv = 0.5, 3.0, 2.0, 100.0, 1e-5, 1e-6
    true = rotor(J).perturbed(coulomb=fc, static=fs)
    v, _ = _ramp(Plant(true, drive=Drive("ideal"), stick_velocity=dv), rate, h, 4000)
    moved = int(np.argmax(v > 0.0))
    assert np.all(v[:moved] == 0.0)  # exactly at rest before
    t_star = fs / rate  # 0.03 s
    # the first step whose command exceeds f_s (3000 here: 100·3000·1e-5 rounds above 3)
    assert rate * (moved - 1) * h <= fs < rate * moved * h
    assert abs(moved * h - t_star) <= h
    t = (np.arange(4000) + 1) * h  # v[k] is the velocity at the end of step k
    sliding = t > t_star + 2e-4  # out of the stick band (dv = 1e-6 rad/s)
    # In the band the friction stays f_s (not stuck: it breaks away) until q̇ = dv, which the
    # net torque r (t − t*) reaches after t_b = sqrt(2 dv J / r) = 1e-4 s: a velocity deficit
    # (f_s − f_c) t_b / J = 2e-4 rad/s on the closed form of sliding from t*.
    t_b = math.sqrt(2 * dv * J / rate)
    expected = (rate * (t**2 - t_star**2) / 2 - fc * (t - t_star) - (fs - fc) * t_b) / J
    # the step grid: t* and t* + t_b land within h (each moves v by <= (r t − f_c) h / J)
    tol = 2 * (rate * t[-1]) * h / J
    np.testing.assert_allclose(v[sliding], expected[sliding], rtol=0, atol=tol)
    # the old law has no stiction: the first nonzero command moves the joint
    v_old, _ = _ramp(Plant(true, drive=Drive("ideal"), friction="coulomb"), rate, h, 10)
    assert v_old[1] != 0.0


def stick_slip_period(J: float, k: float, w: float, fs: float, fc: float) -> float:
    """Period of the stick-slip cycle of a rotor J on a torsion spring k whose far end turns
    at w, under static friction fs > fc (Coulomb): e = w t − q the spring's twist.

    Stick: it slips when k e = fs, and it stopped with k e = 2 fc − fs (below), so the stick
    phase lasts 2 (fs − fc) / (k w). Slip: with y = q − w t + fc/k, J ÿ = −k y, starting at
    y0 = −Δ, ẏ0 = −w (Δ = (fs − fc)/k); y = A cos(ω τ + φ), ω = √(k/J), φ = π − β,
    β = atan(w / (ω Δ)); the slip (q̇ > 0, ẏ > −w) lasts while sin(ωτ + φ) < sin φ, i.e.
    ω τ = 3π − 2φ = π + 2β, and it ends at y = Δ: k e = fc − (fs − fc) = 2 fc − fs.
    """
    delta = (fs - fc) / k
    omega = math.sqrt(k / J)
    beta = math.atan(w / (omega * delta))
    return 2.0 * delta / w + (math.pi + 2.0 * beta) / omega


def _dragged(plant: Plant, k: float, w: float, h: float, steps: int) -> np.ndarray:
    plant.reset([0.0], [0.0])
    plant.configure(h)
    v = np.empty(steps)
    for s in range(steps):
        plant.step([k * (w * s * h - plant.q[0])])
        v[s] = plant.v[0]
    return v


def test_a_dragged_spring_sticks_and_slips_with_the_derived_period() -> None:
    J, k, w, fs, fc, h = 0.01, 100.0, 0.1, 2.0, 1.0, 1e-5
    dv = 1e-7
    true = rotor(J).perturbed(coulomb=fc, static=fs)
    v = _dragged(Plant(true, drive=Drive("ideal"), stick_velocity=dv), k, w, h, 100_000)
    starts = np.flatnonzero((v[1:] > 0.0) & (v[:-1] == 0.0)) + 1  # break-aways
    # every slip starts as the first (at rest, k e = f_s): the cycle is periodic from there
    periods = np.diff(starts) * h
    assert len(periods) >= 3
    expected = stick_slip_period(J, k, w, fs, fc)  # 0.23341 s
    # Tolerance: in the band the friction stays f_s until |q̇| > dv, which the net torque
    # (growing at k w after break-away) reaches after t_b = sqrt(2 dv J / (k w)) = 1.4e-5 s;
    # measured, the period grows by 2 t_b (2.8e-4 s at dv = 1e-5, 9e-5 at 1e-6, scaling as
    # sqrt(dv)); the events (break-away, stop) land on the step grid and the spring is
    # sampled per step: 3h. Semi-implicit Euler's phase error, (ω h)²/24, is negligible.
    t_b = math.sqrt(2 * dv * J / (k * w))
    np.testing.assert_allclose(periods, expected, rtol=0, atol=2 * t_b + 3 * h)
    # the stuck joint rests exactly, between slips
    assert np.count_nonzero(v == 0.0) > 0.8 * len(v) * (2 * (fs - fc) / (k * w)) / expected


def test_static_friction_below_coulomb_is_refused() -> None:
    with pytest.raises(InvalidInputError, match=r"static friction 1.0 N m is below its Coulomb"):
        Plant(rotor(1.0).perturbed(coulomb=2.0, static=1.0))
    with pytest.raises(InvalidInputError, match="friction"):
        Plant(rotor(1.0), friction="lugre")


def test_without_static_friction_the_laws_agree_bit_for_bit() -> None:
    """f_s = f_c = 0: Karnopp's law is the frictionless plant, the same numbers."""
    nominal = load_robot("paper")
    arm = nominal.perturbed(1.5, payload=3.0, viscous=0.5)
    runs = []
    for law in ("karnopp", "coulomb"):
        controller = SlidingModeCompensatedController(
            nominal, VelocityGains(kv=60.0, ki=900.0), SlidingModeGains()
        )
        runs.append(
            simulate(
                Plant(arm, friction=law),
                controller,
                PaperReference(),
                SimulationSettings(duration=0.02),
                loop="python",
            )
        )
    np.testing.assert_array_equal(runs[0].log.v, runs[1].log.v)


@needs_native
@pytest.mark.parametrize("integrator", ["euler", "rk4"])
def test_stick_slip_in_a_tracking_trip_is_the_same_on_both_loops(integrator: str) -> None:
    """The paper's SMC trip with stiction: the joints stick where the reference turns
    round and slip again; every stick decision the same on both loops."""
    nominal = load_robot("paper")
    true = nominal.perturbed(1.5, payload=3.0, coulomb=[3.0, 2.0, 1.0], static=[4.5, 3.0, 1.2])
    settings = SimulationSettings(duration=0.3, integrator=integrator)

    def run(loop: str):  # type: ignore[no-untyped-def]
        controller = SlidingModeCompensatedController(
            nominal, VelocityGains(kv=60.0, ki=900.0), SlidingModeGains()
        )
        return simulate(
            Plant(true, stick_velocity=1e-3),
            controller,
            PaperReference(),
            settings,
            loop=loop,
        )

    py, nat = run("python"), run("native")
    assert_same(py, nat)
    stuck = np.count_nonzero(py.log.v == 0.0)
    assert stuck > 0  # the joints did stick (the reference starts at rest)


@needs_native
def test_a_geared_arm_at_its_current_limit_is_the_same_on_both_loops() -> None:
    """UR5 on its sized geared motors, both amplifier limits on: the SMC saturates the
    current of several joints (the command is clipped); both loops agree bit for bit."""
    from smcvel_pin.model.motor import geared_actuators

    nominal = load_robot("ur5")
    motor, drive = geared_actuators(nominal.model.effortLimit, nominal.model.velocityLimit)
    reference, q0 = SinusoidReference.for_robot(nominal)
    true = nominal.perturbed(1.2, payload=3.0)

    def run(loop: str):  # type: ignore[no-untyped-def]
        controller = SlidingModeCompensatedController(
            nominal, VelocityGains(kv=60.0, ki=900.0), SlidingModeGains()
        )
        return simulate(
            Plant(true, motor, drive),
            controller,
            reference,
            SimulationSettings(duration=0.03),
            q0=q0,
            loop=loop,
        )

    py, nat = run("python"), run("native")
    assert_same(py, nat)
    i_max = np.array(drive.current_limit)
    peak = np.max(np.abs(py.log.current), axis=0)
    assert np.any(peak > 0.99 * i_max)  # the limit is reached
    assert np.all(peak < 1.01 * i_max)  # and holds (the current lags the clipped command)
    assert np.max(np.abs(py.log.voltage)) <= drive.voltage_limit
