"""The closed loop: exact tracking, integrator orders, energy, divergence, logs, metrics."""

from __future__ import annotations

from typing import Any

import numpy as np
import pytest

from smcvel_pin import RobotModel
from smcvel_pin.control import (
    ConstantCommand,
    Controller,
    InverseDynamicsVelocityController,
    SlidingModeCompensatedController,
)
from smcvel_pin.exceptions import (
    DimensionError,
    InvalidInputError,
    LogFormatError,
    SimulationDivergedError,
    UnknownNameError,
)
from smcvel_pin.model.motor import Drive, MotorParameters
from smcvel_pin.sim import LOG_FIELDS, SimulationLog, SimulationSettings, simulate
from smcvel_pin.sim.metrics import l2_norm
from smcvel_pin.sim.plant import Plant
from smcvel_pin.sim.references import CallableReference, PaperReference, SampledReference


def ideal(robot: RobotModel) -> Plant:
    return Plant(robot, drive=Drive("ideal"))


def test_exact_model_holds_a_constant_velocity_to_round_off(arm: RobotModel) -> None:
    """Moving at the reference velocity (Coriolis, gravity all active), the exact model and
    the ideal drive keep the error at round-off: ABA undoes the controller's RNEA."""
    vd = np.array([1.5, -2.0, 3.0])
    ref = CallableReference(
        lambda t: np.tile(vd, (len(t), 1)),
        3,
        vectorized=True,
        acceleration=lambda t: np.zeros((len(t), 3)),
    )
    s = SimulationSettings(step=1e-4, duration=0.2, log_rate=1e4)
    res = simulate(ideal(arm), InverseDynamicsVelocityController.paper(arm), ref, s, v0=vd)
    assert np.max(np.abs(res.log.error)) < 1e-12
    assert res.metrics.L2 < 1e-12


@pytest.mark.parametrize("robot_name", ["arm", "ur5"])
def test_exact_model_follows_the_linear_closed_loop_to_round_off(
    robot_name: str, request: pytest.FixtureRequest
) -> None:
    """On the exact model the nonlinear loop (RNEA in the controller, ABA in the plant) must
    coincide with the discrete linear loop v+ = v + h (qdd_d + Kv e + Ki xi), q+ = q + h v+."""
    robot = request.getfixturevalue(robot_name)
    n = robot.nv
    ref = (
        PaperReference()
        if n == 3
        else SampledReference(
            np.linspace(0, 1, 11), 0.5 * np.sin(np.linspace(0, 1, 11))[:, None] * np.ones(n)
        )
    )
    h, T = 1e-4, 0.3
    s = SimulationSettings(step=h, duration=T, log_rate=1.0 / h)
    q0 = np.linspace(0.1, 0.4, n)
    log = simulate(ideal(robot), InverseDynamicsVelocityController.paper(robot), ref, s, q0=q0).log
    tab = ref.table(log.t)
    q, v = q0.copy(), np.zeros(n)
    qs, vs = [q.copy()], [v.copy()]
    for k in range(len(log.t) - 1):
        a = tab[k, 1] + 60.0 * (tab[k, 0] - v) + 900.0 * (tab[k, 2] - (q - q0))
        v = v + h * a
        q = q + h * v
        qs.append(q.copy())
        vs.append(v.copy())
    np.testing.assert_allclose(log.v, np.array(vs), atol=1e-10)
    np.testing.assert_allclose(log.q, np.array(qs), atol=1e-11)
    assert np.max(np.abs(log.error)) < 5e-3  # and it tracks, up to the O(h) discretisation


def _final_state(
    robot: RobotModel, plant_kw: dict[str, Any], h: float, integrator: str
) -> np.ndarray:
    plant = Plant(robot, **plant_kw)
    ctrl = SlidingModeCompensatedController.paper(robot, law="reduced", delta=1.0)
    s = SimulationSettings(
        step=h, duration=0.04, controller_period=1e-3, integrator=integrator, log_rate=1000.0
    )
    log = simulate(plant, ctrl, PaperReference(), s, v0=np.array([0.3, -0.2, 0.1])).log
    return np.concatenate([log.q[-1], log.v[-1]])  # the mechanical state at T


@pytest.mark.parametrize(
    "plant_kw", [{"drive": Drive("ideal")}, {"motor": MotorParameters()}], ids=["ideal", "motor"]
)
def test_rk4_and_euler_converge_with_their_orders(arm: RobotModel, plant_kw: dict) -> None:
    """Controller period fixed at 1 ms (zero-order hold), h = 1 ms / m: both integrators
    converge to the same sampled-data solution, Euler at order 1, RK4 at order 4 (with the
    motor too: integrating-factor RK4 on the current)."""
    plant_model = arm.perturbed(1.5, payload=3.0)
    exact = _final_state(plant_model, plant_kw, 1e-3 / 128, "rk4")
    scale = np.abs(exact).max()
    errs = {
        integ: [
            np.abs(_final_state(plant_model, plant_kw, 1e-3 / m, integ) - exact).max() / scale
            for m in ms
        ]
        for integ, ms in (("euler", (8, 16, 32)), ("rk4", (2, 4, 8)))
    }
    euler, rk4 = errs["euler"], errs["rk4"]  # both at h = 1 ms / 8 in euler[0], rk4[2]
    assert 1.7 < euler[0] / euler[1] < 2.3 and 1.7 < euler[1] / euler[2] < 2.3
    assert rk4[0] / rk4[1] > 10 and rk4[1] / rk4[2] > 10
    assert rk4[2] < 0.01 * euler[0]


@pytest.mark.parametrize(("integrator", "factor"), [("euler", 2.0), ("rk4", 16.0)])
def test_free_motion_conserves_energy_up_to_the_integrator_error(
    arm: RobotModel, integrator: str, factor: float
) -> None:
    """Zero input, no friction, no motor: the arm swings; E = T + V is conserved to a bound
    that shrinks with h at the integrator's order."""
    q0 = np.array([0.3, -0.5, 0.8])

    def drift(h: float) -> float:
        s = SimulationSettings(step=h, duration=0.3, integrator=integrator, log_rate=1.0 / (4 * h))
        log = simulate(ideal(arm), ConstantCommand(3), PaperReference(), s, q0=q0).log
        E = [arm.kinetic_energy(q, v) + arm.potential_energy(q) for q, v in zip(log.q, log.v)]
        assert np.max(np.abs(log.v)) > 10.0  # it really swung
        return float(np.max(np.abs(np.array(E) - E[0]) / abs(E[0])))

    d1, d2 = drift(2e-4), drift(1e-4)
    assert d2 < (0.02 if integrator == "euler" else 1e-10)
    assert d1 / d2 == pytest.approx(factor, rel=0.25)


class Runaway(Controller):
    """Positive velocity feedback: the arm spins up exponentially."""

    def __init__(self, nv: int, gain: float, nan_at: float | None = None) -> None:
        super().__init__(nv)
        self.gain, self.nan_at = gain, nan_at

    def compute(self, t, q, v, ref):  # type: ignore[no-untyped-def]
        if self.nan_at is not None and t >= self.nan_at:
            return np.array([0.0, np.nan, 0.0])
        return self.gain * (v + 0.1)


def test_divergence_is_caught_with_time_joint_and_the_log(arm: RobotModel) -> None:
    s = SimulationSettings(step=1e-4, duration=2.0, max_speed=100.0, log_rate=1000.0)
    with pytest.raises(SimulationDivergedError) as info:
        simulate(ideal(arm), Runaway(3, 5000.0), PaperReference(), s)
    err = info.value
    assert err.quantity == "velocity" and err.joint_name == arm.joint_names[err.joint]
    assert 0.0 < err.time < 2.0 and abs(err.value) > 100.0
    assert f"t = {err.time:.6g} s" in str(err) and "joint" in str(err)
    result = err.result
    assert result is not None and not result.completed
    assert len(result.log) > 0 and result.log.t[-1] < err.time
    assert np.all(np.abs(result.log.v) <= 100.0)
    assert result.metrics.steps == round(err.time / 1e-4) - 1


def test_a_non_finite_command_is_caught(arm: RobotModel) -> None:
    s = SimulationSettings(step=1e-4, duration=0.5)
    with pytest.raises(SimulationDivergedError, match="command of joint 'joint2'") as info:
        simulate(ideal(arm), Runaway(3, 1.0, nan_at=0.25), PaperReference(), s)
    assert info.value.time == pytest.approx(0.25)
    assert info.value.result.log.t[-1] == pytest.approx(0.249)


def _small_run(arm: RobotModel, **kw: Any):  # type: ignore[no-untyped-def]
    s = SimulationSettings(step=1e-5, duration=0.02, **kw)
    plant = Plant(arm.perturbed(1.5, payload=3.0))
    return simulate(plant, SlidingModeCompensatedController.paper(arm), PaperReference(), s)


@pytest.mark.parametrize("suffix", [".npz", ".csv"])
def test_logs_round_trip(arm: RobotModel, tmp_path, suffix: str) -> None:  # type: ignore[no-untyped-def]
    log = _small_run(arm).log
    path = log.save(tmp_path / f"run{suffix}")
    back = SimulationLog.load(path)
    for name in ("t", *LOG_FIELDS):
        np.testing.assert_array_equal(getattr(back, name), getattr(log, name), err_msg=name)
    assert back.signals.keys() == log.signals.keys()
    for k in log.signals:
        np.testing.assert_array_equal(back.signals[k], log.signals[k])
    assert back.joint_names == log.joint_names and back.robot_name == "dd3dof"
    assert back.metadata == log.metadata
    assert log.metadata["controller"]["law"] == "paper"
    assert log.metadata["perturbation"]["payload"] == 3.0


def test_bad_log_files(tmp_path) -> None:  # type: ignore[no-untyped-def]
    with pytest.raises(LogFormatError, match="does not exist"):
        SimulationLog.load(tmp_path / "none.npz")
    bad = tmp_path / "bad.csv"
    bad.write_text("t,q\n1,2\n")
    with pytest.raises(LogFormatError, match="could not be read"):
        SimulationLog.load(bad)
    with pytest.raises(InvalidInputError, match="use a .npz or .csv suffix"):
        _small_log().save(tmp_path / "x.txt")


def _small_log() -> SimulationLog:
    z = np.zeros((2, 1))
    return SimulationLog(np.array([0.0, 1.0]), z, z, z, z, z, z, z, z, z, joint_names=("j",))


def test_save_is_whole_or_nothing(arm: RobotModel, tmp_path, monkeypatch) -> None:  # type: ignore[no-untyped-def]
    log = _small_run(arm).log
    target = tmp_path / "run.npz"
    log.save(target)
    before = target.read_bytes()

    def boom(*args: Any, **kwargs: Any) -> None:
        raise OSError("disk full")

    monkeypatch.setattr(np, "savez_compressed", boom)
    with pytest.raises(OSError, match="disk full"):
        log.save(target)
    assert target.read_bytes() == before
    assert [p.name for p in tmp_path.iterdir()] == ["run.npz"]  # no temporary left


def test_metrics_use_every_step_not_the_log(arm: RobotModel) -> None:
    full = _small_run(arm, log_rate=1e5)  # a row at every step
    coarse = _small_run(arm, log_rate=1e3)
    assert len(full.log) == 2001 and len(coarse.log) == 21
    assert full.metrics.L2 == pytest.approx(l2_norm(full.log.error, 1e-5, 0.02), rel=1e-12)
    assert coarse.metrics == full.metrics  # metrics do not depend on the log rate
    e = full.log.error
    np.testing.assert_allclose(full.metrics.max_error, np.abs(e).max(axis=0), rtol=1e-12)
    u = full.log.command[:-1]  # the last row's command (at t = T) is never applied
    tv = np.abs(np.diff(u, axis=0)).sum()
    assert full.metrics.chattering == pytest.approx(tv / 0.02, rel=1e-9)
    V = full.log.voltage[:-1]
    assert full.metrics.peak_voltage == pytest.approx(np.abs(V).max(), rel=1e-12)
    assert full.metrics.voltage_variation == pytest.approx(
        np.abs(np.diff(V, axis=0)).sum() / 0.02, rel=1e-9
    )


def test_controller_period_holds_the_command(arm: RobotModel) -> None:
    s = SimulationSettings(step=1e-5, duration=0.01, controller_period=1e-4, log_rate=1e5)
    plant = Plant(arm.perturbed(1.5))
    log = simulate(plant, InverseDynamicsVelocityController.paper(arm), PaperReference(), s).log
    u = log.command[:-1].reshape(-1, 10, 3)
    np.testing.assert_array_equal(u, np.repeat(u[:, :1], 10, axis=1))
    assert np.any(u[1:, 0] != u[:-1, 0])


def test_settings_are_checked() -> None:
    with pytest.raises(InvalidInputError, match="controller_period = 1.5e-05 s is not allowed"):
        SimulationSettings(controller_period=1.5e-5)
    with pytest.raises(InvalidInputError, match="duration = 0.100001 s is not allowed: it must"):
        SimulationSettings(duration=0.1000005)
    with pytest.raises(InvalidInputError, match="log_rate = 1e\\+06 Hz is not allowed: at most"):
        SimulationSettings(log_rate=1e6)
    with pytest.raises(UnknownNameError, match="unknown integrator 'rk45'; known: euler, rk4"):
        SimulationSettings(integrator="rk45")
    with pytest.raises(InvalidInputError, match="step = 0.0 s is not allowed"):
        SimulationSettings(step=0.0)


def test_sizes_must_agree(arm: RobotModel, ur5: RobotModel) -> None:
    with pytest.raises(DimensionError, match="the controller has nv = 6, the plant has nv = 3"):
        simulate(ideal(arm), InverseDynamicsVelocityController.paper(ur5), PaperReference())
    with pytest.raises(DimensionError, match="the reference has nv = 3, the plant has nv = 6"):
        simulate(ideal(ur5), InverseDynamicsVelocityController.paper(ur5), PaperReference())
    with pytest.raises(DimensionError, match="q0 has 2 entries"):
        simulate(
            ideal(arm),
            InverseDynamicsVelocityController.paper(arm),
            PaperReference(),
            SimulationSettings(duration=1e-3),
            q0=[0.0, 0.0],
        )

    class Wrong(Controller):
        def compute(self, t, q, v, ref):  # type: ignore[no-untyped-def]
            return np.zeros(2)

    with pytest.raises(
        DimensionError, match=r"Wrong.compute returned shape \(2,\), expected \(3,\)"
    ) as info:
        simulate(ideal(arm), Wrong(3), PaperReference(), SimulationSettings(duration=1e-3))
    assert "raised" not in str(info.value)  # it returned the command, it raised nothing


def test_progress_is_reported(arm: RobotModel) -> None:
    seen: list[float] = []
    s = SimulationSettings(step=1e-5, duration=0.05)
    simulate(ideal(arm), ConstantCommand(3), PaperReference(), s, progress=seen.append, chunk=1000)
    assert seen[-1] == 1.0 and len(seen) == 5 and seen == sorted(seen)


@pytest.mark.parametrize("chunk", [1, 7, 333])
def test_the_chunk_size_changes_nothing(arm: RobotModel, chunk: int) -> None:
    """Records, checks, metrics and the log are handled per chunk: any size gives the same
    states and log bit for bit, and the summed metrics to round-off."""
    s = SimulationSettings(step=1e-5, duration=0.01, log_rate=10_000.0)

    def run(c: int):  # type: ignore[no-untyped-def]
        plant = Plant(arm.perturbed(1.5, payload=3.0))
        ctrl = SlidingModeCompensatedController.paper(arm)
        return simulate(plant, ctrl, PaperReference(), s, chunk=c)

    a, b = run(4096), run(chunk)
    ma, mb = a.metrics.as_dict(), b.metrics.as_dict()  # sums in another order: round-off
    assert ma.keys() == mb.keys()
    for key, value in ma.items():
        assert mb[key] == pytest.approx(value, rel=1e-12, abs=0.0), key
    for name in ("t", *LOG_FIELDS):
        np.testing.assert_array_equal(getattr(a.log, name), getattr(b.log, name), err_msg=name)
    assert a.log.signals.keys() == b.log.signals.keys() and len(a.log.signals) == 9
    for name, value in a.log.signals.items():
        np.testing.assert_array_equal(value, b.log.signals[name], err_msg=name)


@pytest.mark.parametrize("chunk", [0, -5, 2.5, True, "64"])
def test_a_bad_chunk_size_is_refused(arm: RobotModel, chunk: object) -> None:
    with pytest.raises(InvalidInputError, match="chunk = .* integer >= 1"):
        simulate(ideal(arm), ConstantCommand(3), PaperReference(), chunk=chunk)  # type: ignore[arg-type]


@pytest.mark.parametrize("chunk", [7, 4096])
def test_divergence_keeps_the_same_log_whatever_the_chunk(arm: RobotModel, chunk: int) -> None:
    s = SimulationSettings(step=1e-4, duration=2.0, max_speed=100.0, log_rate=1000.0)
    with pytest.raises(SimulationDivergedError) as info:
        simulate(ideal(arm), Runaway(3, 5000.0), PaperReference(), s, chunk=chunk)
    log = info.value.result.log
    assert len(log) == int(info.value.time * 1000 - 1e-9) + 1  # every row before the instant
    np.testing.assert_allclose(np.diff(log.t), 1e-3)


class LateSignal(Controller):
    """Zero command; a signal that exists only from t = 2 ms on, and one that is not per joint."""

    def __init__(self, nv: int) -> None:
        super().__init__(nv)
        self.t = 0.0

    def compute(self, t, q, v, ref):  # type: ignore[no-untyped-def]
        self.t = t
        return np.zeros(self.nv)

    def signals(self) -> dict[str, Any]:
        out: dict[str, Any] = {"time_left": np.full(self.nv, 0.005 - self.t), "scalar": 1.0}
        if self.t >= 0.002:
            out["late"] = np.arange(self.nv) + self.t
        return out


def test_user_signals_may_appear_late(arm: RobotModel) -> None:
    s = SimulationSettings(step=1e-4, duration=0.005, log_rate=10_000.0)
    res = simulate(ideal(arm), LateSignal(3), PaperReference(), s, chunk=7)
    sig = res.log.signals
    assert set(sig) == {"time_left", "late"}  # "scalar" is not one value per joint: dropped
    before = res.log.t < 0.002 - 1e-9
    assert np.all(np.isnan(sig["late"][before])) and not np.any(np.isnan(sig["late"][~before]))
    np.testing.assert_allclose(sig["late"][~before, 2], 2.0 + res.log.t[~before])
    np.testing.assert_allclose(sig["time_left"][:, 0], 0.005 - res.log.t)
