"""A user's law compiled by numba (smcvel_pin.control.compiled): the native loop calls it
without the interpreter and gives the Python loop's log to the last bit; it fails as a
built-in law fails (typed errors with time and step); without numba the same law runs on
the Python or hybrid loop and says so once."""

from __future__ import annotations

import re
import sys
import warnings
from typing import Any

import numpy as np
import pytest
from helpers import needs_native
from jitlaws import (
    id_smc_law,
    leaves_nan,
    out_of_bounds,
    pd_gravity,
    pd_gravity_law,
    raises,
    returns_code,
    skips_a_joint,
)
from nativeutil import compare, run

from smcvel_pin import RobotModel, load_robot
from smcvel_pin.control import compiled
from smcvel_pin.control.compiled import CompiledLaw, CompiledLawError, JitUnavailableWarning
from smcvel_pin.exceptions import (
    ControllerFailedError,
    DimensionError,
    InvalidInputError,
    NativeUnavailableError,
    SimulationDivergedError,
)
from smcvel_pin.model.motor import Drive
from smcvel_pin.sim import Sensing, SimulationSettings, simulate
from smcvel_pin.sim.plant import Plant
from smcvel_pin.sim.references import PaperReference

numba = pytest.importorskip("numba")
pytestmark = needs_native

SHORT = SimulationSettings(step=1e-4, duration=0.05, log_rate=2000.0)


def setup(arm: RobotModel, make: Any, drive: Drive | None = None) -> Any:
    def build() -> tuple[Any, Any, Any]:
        plant = Plant(arm.perturbed(1.5, payload=3.0, viscous=0.5, coulomb=0.2), drive=drive)
        return plant, make(arm), PaperReference()

    return build


@pytest.mark.parametrize("law", [pd_gravity_law, id_smc_law], ids=["pd+g", "id+smc"])
@pytest.mark.parametrize("loop", ["native", "hybrid"])
def test_the_native_run_is_the_python_run_to_the_last_bit(
    arm: RobotModel, law: Any, loop: str
) -> None:
    """Every log field, signal and metric (nativeutil.assert_same: np.array_equal)."""
    py, other = compare(setup(arm, law), SHORT, loop, chunk=333)
    assert py.completed and other.loop == loop and len(other.log) == 101
    assert set(other.log.signals) == ({"xi"} if law is pd_gravity_law else {"s", "z", "a"})
    assert np.all(np.isfinite(other.log.command)) and np.any(other.log.command != 0.0)


@pytest.mark.parametrize("every", [1, 3])
def test_periods_sensors_and_the_voltage_drive(arm: RobotModel, every: int) -> None:
    s = SimulationSettings(
        step=1e-4, duration=0.03, controller_period=every * 1e-4, log_rate=5000.0, seed=3
    )
    sensing = Sensing(
        encoder_resolution=2 * np.pi / 2**16, velocity="difference", position_noise=1e-6, delay=1
    )
    compare(setup(arm, id_smc_law, Drive("voltage")), s, sensing=sensing)


def test_numba_performs_the_same_operations() -> None:
    """No FMA in the compiled entry point and law (LLVM contracts a*b+c only under
    fastmath), and a law already compiled with fastmath is refused."""
    law = pd_gravity_law(load_robot("paper"))
    law.entry_point()
    dispatcher = compiled._COMPILED[
        (law.law, law.nv, law.state0.size, law.params.size, law.boundscheck)
    ][0]
    asm = dispatcher._library.get_asm_str()
    assert "call" in asm and not re.search(r"\bv?fn?m(add|sub)\d", asm)

    # what fastmath would do: a*b + c fused into one rounding
    a, b = 1.0 + 2.0**-30, 1.0 - 2.0**-30
    fused = numba.njit(fastmath=True)(lambda x, y, z: x * y + z)
    plain = numba.njit(lambda x, y, z: x * y + z)
    assert plain(a, b, -1.0) == a * b - 1.0 == 0.0
    from llvmlite import binding

    fma = binding.get_host_cpu_features().flatten().find("+fma") >= 0
    assert fused(a, b, -1.0) == (-(2.0**-60) if fma else 0.0)  # one rounding where fused
    with pytest.raises(CompiledLawError, match="fastmath"):
        CompiledLaw(
            numba.njit(fastmath=True)(pd_gravity),
            load_robot("paper"),
            params=[1.0, 1.0],
            state=[0.0] * 6,
        )
    # njit without fastmath: its Python function is taken
    ok = CompiledLaw(
        numba.njit(pd_gravity), load_robot("paper"), params=[1.0, 1.0], state=[0.0] * 6
    )
    assert ok.law is pd_gravity


def failing(law: Any, at: float) -> Any:
    return lambda robot: CompiledLaw(law, robot, params=[at], state=[0.0] * 3)


@pytest.mark.parametrize(
    "law, kind, says",
    [
        (returns_code, ControllerFailedError, "returned 7 (0 is success)"),
        (raises, ControllerFailedError, "raised ZeroDivisionError: the law divides by zero"),
        (out_of_bounds, ControllerFailedError, "raised IndexError"),
        (leaves_nan, SimulationDivergedError, "command of joint"),
    ],
    ids=["code", "raise", "index", "nan"],
)
@pytest.mark.parametrize("at", [0.0, 0.0037, 0.01], ids=["first", "mid", "final-row"])
def test_a_law_that_fails_fails_the_same_on_both_loops(
    arm: RobotModel, law: Any, kind: type, says: str, at: float
) -> None:
    """At the first step, inside a chunk and at the final row (t = T): the same error
    type, message, time, step and partial log on the Python and the native loop."""
    s = SimulationSettings(step=1e-4, duration=0.01, log_rate=10_000.0)
    _, nat = compare(setup(arm, failing(law, at)), s, chunk=16)
    if law is leaves_nan and at == 0.01:  # t = T: the command is logged, never applied
        assert nat.completed and np.isnan(nat.log.command[-1, 1])
        return
    assert type(nat) is kind and says in str(nat), str(nat)
    assert nat.step == round(at / 1e-4) and nat.time == pytest.approx(at)
    if kind is ControllerFailedError:
        assert "CompiledLaw" in str(nat) and nat.__cause__ is not None


def test_a_command_entry_not_written_stops_the_run_at_the_first_step(arm: RobotModel) -> None:
    _, nat = compare(setup(arm, lambda r: CompiledLaw(skips_a_joint, r)), SHORT)
    assert type(nat) is SimulationDivergedError and nat.step == 0
    assert nat.quantity == "command" and nat.joint == 2 and "not finite" in str(nat)


def test_what_is_refused_when_it_is_wrapped(arm: RobotModel) -> None:
    def seven(t, q, v, ref, state, params, u):  # type: ignore[no-untyped-def]
        pass

    with pytest.raises(CompiledLawError, match=r"must take the 8 arguments \(t, q, v, ref"):
        CompiledLaw(seven, arm)
    with pytest.raises(CompiledLawError, match="must be a Python function"):
        CompiledLaw(len, arm)
    with pytest.raises(DimensionError, match="nv = 2 but the model has nv = 3"):
        CompiledLaw(pd_gravity, arm, nv=2)
    with pytest.raises(InvalidInputError, match="give nv"):
        CompiledLaw(pd_gravity)
    with pytest.raises(CompiledLawError, match=r"need 6 state values .* the state has 3"):
        CompiledLaw(pd_gravity, arm, state=[0.0] * 3, signals=("a", "b"))
    with pytest.raises(InvalidInputError, match=r"params\[1\] = nan is not finite"):
        CompiledLaw(pd_gravity, arm, params=[1.0, np.nan])
    with pytest.raises(DimensionError, match="params must be a 1-D array"):
        CompiledLaw(pd_gravity, arm, params=np.ones((2, 2)))


def test_a_law_that_returns_its_command_is_refused_at_compile_time(arm: RobotModel) -> None:
    def returns_u(t, q, v, ref, state, params, model, u):  # type: ignore[no-untyped-def]
        return u

    law = CompiledLaw(returns_u, arm)
    with pytest.raises(CompiledLawError, match="returns array.*write the command into u"):
        simulate(Plant(arm), law, PaperReference(), SHORT, loop="native")
    py = run(setup(arm, lambda r: CompiledLaw(returns_u, r)), "python", SHORT)
    assert type(py) is ControllerFailedError and "write the command into u" in str(py)


def test_a_law_numba_cannot_type_is_a_typed_error_naming_it(arm: RobotModel) -> None:
    def uses_a_dict(t, q, v, ref, state, params, model, u):  # type: ignore[no-untyped-def]
        u[:] = {"a": 1}["a"] + len(model.__dict__)

    with pytest.raises(CompiledLawError, match="numba cannot compile the law .*uses_a_dict"):
        simulate(Plant(arm), CompiledLaw(uses_a_dict, arm), PaperReference(), SHORT, loop="native")


def test_compiled_once_per_process_for_every_law_object(arm: RobotModel) -> None:
    before = dict(compiled._COMPILED)
    laws = [pd_gravity_law(arm, kd=k) for k in (10.0, 20.0, 30.0)]
    addresses = {law.entry_point() for law in laws}
    assert len(addresses) == 1
    assert len(compiled._COMPILED) - len(before) <= 1


def test_without_numba_it_runs_on_the_python_or_hybrid_loop_and_says_so_once(
    arm: RobotModel, monkeypatch: pytest.MonkeyPatch
) -> None:
    monkeypatch.setitem(sys.modules, "numba", None)  # `import numba` raises ImportError
    monkeypatch.setattr(compiled, "_WARNED", False)
    with pytest.warns(JitUnavailableWarning, match=r"numba is not installed .*smcvel-pin\[jit\]"):
        py = run(setup(arm, pd_gravity_law), "auto", SHORT)
    assert py.loop == "python"
    with warnings.catch_warnings():
        warnings.simplefilter("error")  # once: not again
        again = run(setup(arm, pd_gravity_law), "auto", SHORT)
        hybrid = run(setup(arm, pd_gravity_law), "hybrid", SHORT)
    assert again.loop == "python" and hybrid.loop == "hybrid"
    np.testing.assert_array_equal(hybrid.log.command, py.log.command)
    with pytest.raises(NativeUnavailableError, match="numba is not installed"):
        simulate(*setup(arm, pd_gravity_law)(), SHORT, loop="native")


def test_it_pickles_and_runs_natively_after(arm: RobotModel) -> None:
    import pickle

    law = pickle.loads(pickle.dumps(id_smc_law(arm)))
    assert law.law.__qualname__ == "id_smc" and law.describe()["signals"] == ["s", "z", "a"]
    a = simulate(*setup(arm, lambda r: law)(), SHORT, loop="native")
    b = simulate(*setup(arm, id_smc_law)(), SHORT, loop="python")
    np.testing.assert_array_equal(a.log.command, b.log.command)


def test_beside_the_baselines_in_the_comparison_table_and_figure(tmp_path: Any) -> None:
    """compare's run_comparison takes built-in names; a user's law joins its runs by
    run_controller, and write_comparison puts it in the table, the figure and the logs."""
    import json

    from smcvel_pin.experiments import PaperExperiment
    from smcvel_pin.experiments.compare import run_comparison, write_comparison
    from smcvel_pin.experiments.paper import run_controller

    config = PaperExperiment(settings=SimulationSettings(duration=0.01))
    runs = run_comparison(config, controllers=("id", "smc"))
    runs["own"] = run_controller(config, "own", controller=id_smc_law(config.nominal()))
    assert runs["own"].result.loop == "native"
    written = write_comparison(config, runs, tmp_path / "cmp")
    table = written["table.txt"].read_text()
    assert re.search(r"^own\s+\d", table, re.M), table
    summary = json.loads(written["summary.json"].read_text())
    assert list(summary["controllers"]) == ["id", "smc", "own"]
    assert written["compare_errors.png"].stat().st_size > 0 and written["own.npz"].is_file()


def test_the_viewer_replays_its_saved_log(arm: RobotModel, tmp_path: Any) -> None:
    from smcvel_pin.sim import SimulationLog
    from smcvel_pin.viz import export_log_html
    from smcvel_pin.viz.html import read_html_commands

    result = simulate(*setup(arm, id_smc_law)(), SHORT, loop="native")
    saved = SimulationLog.load(result.log.save_npz(tmp_path / "own.npz"))
    np.testing.assert_array_equal(saved.signals["s"], result.log.signals["s"])
    path = export_log_html(saved, tmp_path / "own.html", fps=10)
    assert path.read_text(encoding="utf-8").startswith("<!DOCTYPE html>")
    assert len(read_html_commands(path)) > 10


def test_a_batch_mixing_compiled_and_built_in_laws_on_two_threads(arm: RobotModel) -> None:
    """simulate_batch steps compiled laws beside built-in ones on 2 threads, the GIL
    released: each run owns its law's state and model workspace (two runs of one law with
    other gains do not mix), and a failing law's error callback takes the GIL from its
    thread and stops that run only, with simulate's own error. Each outcome is bit for bit
    the single run's."""
    from test_batch import assert_same_outcome

    from smcvel_pin.control import InverseDynamicsVelocityController
    from smcvel_pin.sim import Run, simulate_batch

    makes = [
        lambda r: pd_gravity_law(r, kd=30.0),
        InverseDynamicsVelocityController,
        id_smc_law,
        failing(raises, 0.0037),
        lambda r: pd_gravity_law(r, kd=50.0, kp=200.0),
        failing(returns_code, 0.011),
        lambda r: id_smc_law(r),
        InverseDynamicsVelocityController,
    ]
    s = SimulationSettings(step=1e-4, duration=0.02, log_rate=2000.0)

    def alone(k: int) -> Any:
        plant, ctrl, ref = setup(arm, makes[k])()
        try:
            return simulate(plant, ctrl, ref, s, chunk=32, loop="native")
        except ControllerFailedError as exc:
            return exc

    batch = simulate_batch(
        [Run(*setup(arm, make)(), s) for make in makes], loop="native", threads=2, chunk=32
    )
    for k, outcome in enumerate(batch):
        assert_same_outcome(outcome, alone(k))
    assert [type(o).__name__ for o in batch].count("ControllerFailedError") == 2
    assert batch[3].step == 37 and "ZeroDivisionError" in str(batch[3])
    assert abs(batch[5].step - 110) <= 1 and "returned 7" in str(batch[5])
    assert not np.array_equal(batch[0].log.command, batch[4].log.command)
    assert all(o.loop == "native" for o in batch if not isinstance(o, Exception))
