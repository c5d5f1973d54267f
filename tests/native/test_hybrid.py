"""loop="hybrid": a controller's Python step called from the C++ loop of plant, motors
and sensors. Its runs equal the Python loop's bit for bit (a user's controller, numpy or
float; any signals), and it fails as the Python loop does: the same typed error at the
same step with the same partial log."""

from __future__ import annotations

from typing import Any

import numpy as np
import pytest
from nativeutil import compare, needs_native, run

from smcvel_pin import RobotModel
from smcvel_pin.control import Controller, FloatController, SlidingModeCompensatedController
from smcvel_pin.exceptions import (
    CommandSizeError,
    ControllerFailedError,
    NativeUnavailableError,
)
from smcvel_pin.model.motor import Drive
from smcvel_pin.sim import Sensing, SimulationSettings, simulate
from smcvel_pin.sim.plant import Plant
from smcvel_pin.sim.references import PaperReference

pytestmark = needs_native


class PD(FloatController):
    """A user's controller on floats: a PD law on the velocity error plus gravity from the
    nominal model, with signals whose names change during the run."""

    def __init__(self, robot: RobotModel, kv: float = 40.0) -> None:
        super().__init__(robot.nv)
        self.robot, self.kv = robot, kv
        self.calls = 0
        self._signals: dict[str, Any] = {}

    def reset(self, t0: float, q0: Any, v0: Any, period: float) -> None:
        super().reset(t0, q0, v0, period)
        self.calls = 0

    def step(self, t, q, v, qa, va, ref):  # type: ignore[no-untyped-def]
        n = self.nv
        g = self.robot.gravity(qa)
        m = self.robot.mass_matrix(qa)
        e = [ref[j] - v[j] for j in range(n)]
        acc = [ref[n + j] + self.kv * e[j] for j in range(n)]
        u = (m @ np.array(acc) + g).tolist()
        self.calls += 1
        if self.record:
            self._signals = {"e": e, "t_seen": [t] * n}
            if self.calls % 3 == 0:
                self._signals["extra"] = list(q)
        return u

    def signals(self) -> dict[str, Any]:
        return self._signals


class NumpyPD(Controller):
    """The same law through the numpy interface (compute), returning an array."""

    def __init__(self, robot: RobotModel) -> None:
        super().__init__(robot.nv)
        self.robot = robot

    def compute(self, t, q, v, ref):  # type: ignore[no-untyped-def]
        a = ref.acceleration + 40.0 * (ref.velocity - v)
        return self.robot.mass_matrix(q) @ a + self.robot.gravity(q)


def setup(arm: RobotModel, kind: str = "pd", drive: Drive | None = None) -> Any:
    def make() -> tuple[Any, Any, Any]:
        plant = Plant(arm.perturbed(1.5, payload=3.0, viscous=0.5, coulomb=0.2), drive=drive)
        controller: Controller
        if kind == "pd":
            controller = PD(arm)
        elif kind == "numpy":
            controller = NumpyPD(arm)
        else:
            controller = SlidingModeCompensatedController.paper(arm, delta=0.01)
        return plant, controller, PaperReference()

    return make


@pytest.mark.parametrize("kind", ["pd", "numpy", "smc"])
@pytest.mark.parametrize("chunk", [4096, 7])
def test_the_same_run_as_the_python_loop(arm: RobotModel, kind: str, chunk: int) -> None:
    s = SimulationSettings(step=1e-4, duration=0.05, log_rate=2000.0)
    _, hy = compare(setup(arm, kind), s, backend="hybrid", chunk=chunk)
    assert hy.completed and len(hy.log) == 101
    if kind == "pd":
        assert set(hy.log.signals) == {"e", "t_seen", "extra"}
        # each row's signals are those of its own control step: t_seen is the row's t
        np.testing.assert_array_equal(hy.log.signals["t_seen"][:-1, 0], hy.log.t[:-1])


@pytest.mark.parametrize(
    "every, rate", [(3, 1000.0), (3, 5000.0), (1, 3333.333333333333)], ids=["D>N", "D<N", "N=1"]
)
@pytest.mark.parametrize("integrator", ["euler", "rk4"])
def test_control_and_log_periods(arm: RobotModel, every: int, rate: float, integrator: str) -> None:
    s = SimulationSettings(
        step=1e-4,
        duration=0.03,
        controller_period=every * 1e-4,
        log_rate=rate,
        integrator=integrator,
    )
    compare(setup(arm, "pd"), s, backend="hybrid", chunk=50)


@pytest.mark.parametrize(
    "sensing",
    [
        Sensing(encoder_resolution=2 * np.pi / 2**16, velocity="difference"),
        Sensing(position_noise=1e-5, velocity_noise=1e-3, delay=2),
    ],
    ids=["encoder", "noise+delay"],
)
def test_sensors(arm: RobotModel, sensing: Sensing) -> None:
    s = SimulationSettings(step=1e-4, duration=0.03, seed=7)
    compare(setup(arm, "smc", Drive("voltage")), s, backend="hybrid", sensing=sensing)


class Failing(PD):
    """Raises, or returns a bad command, at its ``at``-th call."""

    def __init__(self, robot: RobotModel, at: int, what: str) -> None:
        super().__init__(robot)
        self.at, self.what = at, what

    def step(self, t, q, v, qa, va, ref):  # type: ignore[no-untyped-def]
        u = super().step(t, q, v, qa, va, ref)
        if self.calls == self.at:
            if self.what == "raise":
                raise ZeroDivisionError("boom")
            if self.what == "size":
                return u[:2]
            if self.what == "strings":
                return ["a", "b", "c"]
            if self.what == "nan":
                return [float("nan")] * 3
        return u


@pytest.mark.parametrize("what", ["raise", "size", "strings", "nan"])
@pytest.mark.parametrize("at", [1, 37, 101])
def test_a_controller_that_fails(arm: RobotModel, what: str, at: int) -> None:
    """At the first step, inside a chunk and at the final row (t = T, step 100)."""

    def make() -> tuple[Any, Any, Any]:
        return Plant(arm.perturbed(1.5, payload=3.0)), Failing(arm, at, what), PaperReference()

    s = SimulationSettings(step=1e-4, duration=0.01, log_rate=10_000.0)
    _, hy = compare(make, s, backend="hybrid", chunk=16)
    if what == "nan":
        # a NaN command is recorded (the checks of the records would report it), but the
        # NaN state reaches the next step's model call first; at t = T it is only logged
        if at == 101:
            assert hy.completed and np.isnan(hy.log.command[-1]).all()
        else:
            assert type(hy) is ControllerFailedError and hy.step == at
            assert "not finite" in str(hy)
        return
    kind = {"raise": ControllerFailedError, "size": CommandSizeError}.get(what)
    assert type(hy) is (kind or ControllerFailedError)
    assert hy.step == at - 1
    if what == "raise":
        assert isinstance(hy.__cause__, ZeroDivisionError)


def test_ctrl_c_in_the_controller_propagates(arm: RobotModel) -> None:
    class Interrupting(PD):
        def step(self, t, q, v, qa, va, ref):  # type: ignore[no-untyped-def]
            if t > 0.005:
                raise KeyboardInterrupt
            return super().step(t, q, v, qa, va, ref)

    s = SimulationSettings(step=1e-4, duration=0.01)
    with pytest.raises(KeyboardInterrupt):
        simulate(Plant(arm), Interrupting(arm), PaperReference(), s, loop="hybrid")


def test_what_it_refuses(arm: RobotModel) -> None:
    class MyPlant(Plant):
        pass

    s = SimulationSettings(step=1e-4, duration=0.01)
    with pytest.raises(NativeUnavailableError, match="loop='hybrid'.*MyPlant"):
        simulate(MyPlant(arm), PD(arm), PaperReference(), s, loop="hybrid")


def test_the_objects_are_left_as_the_python_loop_leaves_them(arm: RobotModel) -> None:
    s = SimulationSettings(step=1e-4, duration=0.02)
    states = {}
    for backend in ("python", "hybrid"):
        plant, ctrl, ref = setup(arm, "pd")()
        r = run(lambda p=plant, c=ctrl, f=ref: (p, c, f), backend, s)
        assert r.loop == backend
        states[backend] = (list(plant.q), list(plant.v), list(plant.i), ctrl.calls)
    assert states["python"] == states["hybrid"]


class Returns(PD):
    """The PD law, its command returned as a tuple of ints, a float32 array or the same
    list mutated at every step."""

    def __init__(self, robot: RobotModel, form: str) -> None:
        super().__init__(robot)
        self.form, self.buffer = form, [0.0] * robot.nv

    def step(self, t, q, v, qa, va, ref):  # type: ignore[no-untyped-def]
        u = super().step(t, q, v, qa, va, ref)
        if self.form == "ints":
            return tuple(int(x) for x in u)
        if self.form == "float32":
            return np.array(u, dtype=np.float32)
        self.buffer[:] = u
        return self.buffer


@pytest.mark.parametrize("form", ["ints", "float32", "reused"])
def test_the_command_in_any_form(arm: RobotModel, form: str) -> None:
    """Both loops take the command as doubles, each step's own: a float32 array is not
    computed in float32, a list the controller reuses is logged with each step's values."""

    def make() -> tuple[Any, Any, Any]:
        return Plant(arm.perturbed(1.5, payload=3.0)), Returns(arm, form), PaperReference()

    s = SimulationSettings(step=1e-4, duration=0.02, log_rate=10_000.0)
    py, _ = compare(make, s, backend="hybrid", chunk=64)
    if form == "reused":
        assert len(np.unique(py.log.command[:, 0])) > 100  # not the last value everywhere
    if form == "float32":
        plant, _, ref = make()
        plain = simulate(plant, PD(arm), ref, s, loop="python")
        v32 = np.array(plain.log.command, dtype=np.float32).astype(float)
        np.testing.assert_array_equal(py.log.command[:1], v32[:1])  # the same command ...
        assert py.metrics.L2 != plain.metrics.L2  # ... rounded to float32, then in double


class KeepsInputs(PD):
    """Keeps the previous q list for a difference (what the docs ask not to do)."""

    def reset(self, t0: float, q0: Any, v0: Any, period: float) -> None:
        super().reset(t0, q0, v0, period)
        self.prev: list[float] | None = None

    def step(self, t, q, v, qa, va, ref):  # type: ignore[no-untyped-def]
        u = super().step(t, q, v, qa, va, ref)
        if self.prev is not None:
            u = [x + 1e3 * (a - b) for x, a, b in zip(u, q, self.prev, strict=True)]
        self.prev = q
        return u


@pytest.mark.parametrize("encoder", [False, True], ids=["exact", "encoder"])
def test_a_controller_that_keeps_its_input_lists(arm: RobotModel, encoder: bool) -> None:
    """Without sensors both loops pass lists updated in place, with them new lists per
    step: a controller that keeps them sees the same in both."""

    def make() -> tuple[Any, Any, Any]:
        return Plant(arm.perturbed(1.5, payload=3.0)), KeepsInputs(arm), PaperReference()

    sensing = Sensing(encoder_resolution=2 * np.pi / 2**16) if encoder else Sensing()
    s = SimulationSettings(step=1e-4, duration=0.02)
    compare(make, s, backend="hybrid", sensing=sensing)
