"""Choosing the loop: loop="auto" | "native" | "python", what runs natively, the result's
record of it, and the fallback when the extension is off (this one runs everywhere)."""

from __future__ import annotations

import os
import subprocess
import sys
from typing import Any

import numpy as np
import pytest
from nativeutil import REQUIRED, needs_native

from smcvel_pin import RobotModel
from smcvel_pin.control import (
    FloatController,
    InverseDynamicsVelocityController,
    SlidingModeCompensatedController,
)
from smcvel_pin.exceptions import InvalidInputError, NativeUnavailableError
from smcvel_pin.model.motor import Drive
from smcvel_pin.sim import SimulationSettings, native, simulate
from smcvel_pin.sim.plant import Plant
from smcvel_pin.sim.references import PaperReference

S = SimulationSettings(step=1e-4, duration=0.01)


class MyController(FloatController):
    def step(self, t, q, v, qa, va, ref):  # type: ignore[no-untyped-def]
        return [0.0] * self.nv


class MySMC(SlidingModeCompensatedController):
    """A subclass may change the law: it runs on the Python path."""


def test_the_fallback_without_the_extension(tmp_path: Any) -> None:
    """SMCVEL_NATIVE=0 stands for a machine with no compiler: install and import work, the
    native loop is off with a reason, auto runs Python, native is refused, info says so."""
    code = (
        "from smcvel_pin.sim import native, simulate, SimulationSettings, PaperReference\n"
        "from smcvel_pin.sim.plant import Plant\n"
        "from smcvel_pin import load_robot, SlidingModeCompensatedController as SMC\n"
        "from smcvel_pin.exceptions import NativeUnavailableError\n"
        "assert not native.available(), native.unavailable_reason()\n"
        "print(native.unavailable_reason())\n"
        "arm = load_robot('paper')\n"
        "s = SimulationSettings(step=1e-4, duration=0.005)\n"
        "r = simulate(Plant(arm), SMC.paper(arm), PaperReference(), s)\n"
        "assert r.loop == 'python', r.loop\n"
        "try:\n"
        "    simulate(Plant(arm), SMC.paper(arm), PaperReference(), s, loop='native')\n"
        "except NativeUnavailableError as e:\n"
        "    print('refused:', e)\n"
    )
    env = {**os.environ, "SMCVEL_NATIVE": "0"}
    out = subprocess.run(
        [sys.executable, "-c", code], env=env, capture_output=True, text=True, check=True
    ).stdout
    assert "SMCVEL_NATIVE=0" in out and "refused: loop='native'" in out
    info = subprocess.run(
        [sys.executable, "-m", "smcvel_pin.cli", "info"],
        env=env,
        capture_output=True,
        text=True,
        check=True,
    ).stdout
    lines = [line for line in info.splitlines() if line.startswith("native closed loop")]
    assert len(lines) == 1 and "off" in lines[0] and "Python loop" in lines[0]


@pytest.mark.skipif(not REQUIRED, reason="SMCVEL_REQUIRE_NATIVE=1 is not set (CI sets it)")
def test_the_extension_is_built_where_it_is_required() -> None:
    assert native.available(), native.unavailable_reason()


def test_availability_is_consistent() -> None:
    assert native.available() == (native.unavailable_reason() is None)
    assert native.available() == (native.build_info() is not None)
    assert native.describe().startswith(
        "native closed loop: " + ("on" if native.available() else "off")
    )


def test_a_bad_loop_name_and_the_old_keyword_are_refused(arm: RobotModel) -> None:
    from smcvel_pin.exceptions import UnknownKeywordError

    args = (Plant(arm), InverseDynamicsVelocityController(arm), PaperReference(), S)
    with pytest.raises(InvalidInputError, match="loop"):
        simulate(*args, loop="c++")
    with pytest.raises(UnknownKeywordError, match=r"^backend='native' is not a keyword .* loop="):
        simulate(*args, backend="native")
    with pytest.raises(UnknownKeywordError, match="unknown keyword 'lop' .did you mean 'loop'"):
        simulate(*args, lop="native")


@pytest.mark.parametrize(
    "make",
    [lambda arm: MyController(3), lambda arm: MySMC(arm)],
    ids=["user controller", "subclass"],
)
def test_what_has_no_native_form_runs_on_python(arm: RobotModel, make: Any) -> None:
    ctrl = make(arm)
    reason = native.supports(Plant(arm), ctrl, PaperReference())
    # the part is named (when the extension is off, that comes first)
    named = type(ctrl).__name__ if native.available() else "the native loop is off"
    assert reason is not None and named in reason
    result = simulate(Plant(arm), ctrl, PaperReference(), S)  # auto
    assert result.loop == "python" and result.log.metadata["loop"] == "python"
    with pytest.raises(NativeUnavailableError, match=named):
        simulate(Plant(arm), make(arm), PaperReference(), S, loop="native")


@needs_native
def test_a_replaced_step_runs_on_python(arm: RobotModel) -> None:
    ctrl = InverseDynamicsVelocityController(arm)
    ctrl.step = ctrl.step  # type: ignore[method-assign]
    assert "replaced" in str(native.supports(Plant(arm), ctrl))


@needs_native
def test_auto_takes_native_when_every_part_is_built_in(arm: RobotModel) -> None:
    plant = Plant(arm.perturbed(1.5, payload=3.0), drive=Drive("torque", voltage_limit=50.0))
    result = simulate(plant, SlidingModeCompensatedController.paper(arm), PaperReference(), S)
    assert result.loop == "native" and result.log.metadata["loop"] == "native"
    assert native.supports(plant, SlidingModeCompensatedController.paper(arm)) is None
    assert "loop='native'" in repr(result) or "native" in repr(result)


@needs_native
def test_the_plant_is_left_as_the_python_loop_leaves_it(arm: RobotModel) -> None:
    ends = {}
    for backend in ("python", "native"):
        plant = Plant(arm.perturbed(1.5, payload=3.0))
        ctrl = SlidingModeCompensatedController.paper(arm)
        simulate(plant, ctrl, PaperReference(), S, loop=backend)
        ends[backend] = (
            plant.q,
            plant.v,
            plant.i,
            plant.voltage,
            plant.mean_current,
            plant.torque,
            plant.qa.tolist(),
            {k: np.asarray(v).tolist() for k, v in ctrl.signals().items()},
        )
    assert ends["python"] == ends["native"]


@needs_native
def test_info_prints_the_build(capsys: Any) -> None:
    from smcvel_pin.cli import main

    assert main(["info"]) == 0
    lines = [x for x in capsys.readouterr().out.splitlines() if x.startswith("native closed")]
    assert len(lines) == 1 and "on (Pinocchio 4.1.0" in lines[0] and "-O3" in lines[0]


@pytest.mark.parametrize("loop", ["python", "native", "auto"])
def test_the_cli_passes_the_loop_through(tmp_path: Any, loop: str) -> None:
    import json

    from smcvel_pin.cli import main

    if loop == "native" and not native.available():
        pytest.skip(f"the native loop is off: {native.unavailable_reason()}")
    out = tmp_path / "paper"
    args = ["paper", "--loop", loop, "--duration", "0.002", "--no-figures", "--no-html"]
    assert main([*args, "--quiet", "--out", str(out)]) == 0
    summary = json.loads((out / "summary.json").read_text())
    ran = "native" if loop == "auto" and native.available() else loop
    ran = "python" if ran == "auto" else ran
    assert summary["settings"]["loop"] == loop
    assert summary["id"]["loop"] == summary["smc"]["loop"] == ran


def test_a_study_passes_the_loop_through(tmp_path: Any) -> None:
    from smcvel_pin.exceptions import StudyError
    from smcvel_pin.studies import Study, StudySettings, run_study

    def study(loop: str) -> Study:
        return Study(
            name="tiny",
            controllers=["id"],
            samples=1,
            settings=StudySettings(step=1e-4, duration=0.002, loop=loop),
        )

    for loop in ("python", "native") if native.available() else ("python",):
        result = run_study(study(loop), tmp_path / loop, executor="serial", progress=False)
        assert result.ran == 1
    with pytest.raises(StudyError, match="loop = 'gpu' is not allowed"):
        run_study(study("gpu"), tmp_path / "gpu", executor="serial", progress=False)
