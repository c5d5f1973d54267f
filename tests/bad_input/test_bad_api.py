"""Family 5 of the bad-input battery: API slips (a misspelt keyword, a seed that is not an
integer, settings given as a dict, φ with δ <= 0, booleans given as numbers)."""

from __future__ import annotations

import dataclasses
from collections.abc import Callable
from typing import Any

import numpy as np
import pytest

from smcvel_pin import (
    Drive,
    FloatController,
    InvalidInputError,
    MotorParameters,
    PaperExperiment,
    PaperReference,
    Plant,
    Sensing,
    SimulationSettings,
    SinusoidReference,
    SlidingModeCompensatedController,
    SlidingModeGains,
    VelocityGains,
    load_robot,
    run_paper_experiment,
    simulate,
)
from smcvel_pin.control import ConstantCommand, phi
from smcvel_pin.exceptions import DimensionError, UnknownKeywordError
from smcvel_pin.sim import SampledReference
from smcvel_pin.studies import StudySettings


def _simulate(**kw: Any) -> Any:
    arm = load_robot("paper")
    ctrl = ConstantCommand(3)
    return simulate(Plant(arm), ctrl, PaperReference(), SimulationSettings(duration=1e-4), **kw)


KEYWORD_CASES: dict[str, tuple[Callable[[], Any], str, str]] = {
    "settings": (lambda: SimulationSettings(delt=1e-5), "SimulationSettings", "duration"),
    "settings replaced": (
        lambda: dataclasses.replace(SimulationSettings(), stpe=1e-4),
        "SimulationSettings",
        "'step'",
    ),
    "sliding-mode gains": (lambda: SlidingModeGains(detla=0.1), "SlidingModeGains", "'delta'"),
    "velocity gains": (lambda: VelocityGains(kp=1.0), "VelocityGains", "kv, ki"),
    "experiment": (lambda: PaperExperiment(payloda=1.0), "PaperExperiment", "'payload'"),
    "experiment replaced": (
        lambda: PaperExperiment().replace(**{"smc.delt": 1.0}),
        "unknown setting smc.delt",
        "known: smc.c",
    ),
    "sensing": (lambda: Sensing(nosie=0.1), "Sensing", "position_noise"),
    "motor": (lambda: MotorParameters(resistence=1.0), "MotorParameters", "'resistance'"),
    "drive": (lambda: Drive(limit=3.0), "Drive", "voltage_limit"),
    "study settings": (lambda: StudySettings(durations=1.0), "StudySettings", "'duration'"),
    "simulate": (lambda: _simulate(q_0=[0, 0, 0]), "simulate()", "'q0'"),
    "perturbed": (
        lambda: load_robot("paper").perturbed(paylod=3.0),
        "RobotModel.perturbed()",
        "'payload'",
    ),
    "controller": (
        lambda: SlidingModeCompensatedController.paper(load_robot("paper"), dleta=1.0),
        "unknown sliding-mode setting(s) dleta",
        "known: c, alpha, beta, gamma, delta",
    ),
    "run_paper_experiment": (
        lambda: run_paper_experiment(confg=None),
        "run_paper_experiment()",
        "'config'",
    ),
    "load_robot": (lambda: load_robot("dd3dof", tool="x"), "load_robot()", "name"),
}


@pytest.mark.parametrize("case", list(KEYWORD_CASES))
def test_a_misspelt_keyword_lists_the_valid_names(case: str) -> None:
    call, owner, valid = KEYWORD_CASES[case]
    with pytest.raises(UnknownKeywordError) as info:
        call()
    message = str(info.value)
    assert owner in message and valid in message, message
    assert isinstance(info.value, TypeError)  # what Python itself would raise


@pytest.mark.parametrize("seed", [1.5, "3", True, -1, None])
def test_a_seed_that_is_not_an_integer(seed: Any) -> None:
    with pytest.raises(InvalidInputError, match=f"seed = {seed!r} is not allowed: it must be an"):
        SimulationSettings(seed=seed)


def test_a_perturbation_seed_that_is_not_an_integer() -> None:
    with pytest.raises(InvalidInputError, match="seed = 1.5 is not allowed: it must be an integer"):
        load_robot("paper").randomly_perturbed(0.1, seed=1.5)


def test_settings_given_as_a_dict() -> None:
    with pytest.raises(InvalidInputError, match=r"settings must be a SimulationSettings, got dict"):
        _simulate_with(settings={"duration": 0.01})
    with pytest.raises(InvalidInputError, match="settings must be a SimulationSettings, got"):
        PaperExperiment(settings={"duration": 0.01})  # type: ignore[arg-type]


def _simulate_with(settings: Any) -> Any:
    arm = load_robot("paper")
    return simulate(Plant(arm), ConstantCommand(3), PaperReference(), settings)


@pytest.mark.parametrize(
    ("delta", "what"),
    [
        (0.0, "delta = 0.0 is not allowed: it must be > 0"),
        (-1.0, "delta = -1.0 is not allowed"),
        (float("nan"), "delta = nan is not allowed"),
        ([1e-3, 0.0, 1e-3], "delta = [0.001, 0.0, 0.001] is not allowed"),
        ("wide", "delta must be numbers, got 'wide'"),
    ],
)
def test_phi_with_delta_not_positive(delta: Any, what: str) -> None:
    with pytest.raises(InvalidInputError) as info:
        phi(np.array([0.1, -0.2, 0.3]), delta)
    assert what in str(info.value)


def test_phi_with_s_not_numbers_or_shapes_that_disagree() -> None:
    with pytest.raises(InvalidInputError, match="s must be numbers, got 'x'"):
        phi("x", 1e-3)
    with pytest.raises(InvalidInputError, match="delta has shape"):
        phi(np.zeros(3), np.ones(2))


BOOLEAN_CASES: dict[str, tuple[Callable[[], Any], str]] = {
    "a configuration": (lambda: load_robot("paper").gravity([True, False, True]), "q must"),
    "a numpy bool array": (
        lambda: load_robot("paper").mass_matrix(np.array([True, False, True])),
        "q must",
    ),
    "an initial state": (lambda: _simulate(q0=[True, False, False]), "q0 must"),
    "a gain vector": (lambda: VelocityGains(kv=[True, True, True]), "kv must"),
    "a reference amplitude": (lambda: SinusoidReference([True, False], 1.0), "amplitude must"),
    "a payload offset": (
        lambda: load_robot("paper").perturbed(payload_offset=[False, False, True]),
        "payload_offset must",
    ),
}


@pytest.mark.parametrize("case", list(BOOLEAN_CASES))
def test_booleans_are_refused_as_vectors(case: str) -> None:
    call, what = BOOLEAN_CASES[case]
    with pytest.raises(InvalidInputError) as info:
        call()
    assert what in str(info.value) and "boolean" in str(info.value)


def test_booleans_are_refused_as_scalars_too() -> None:
    with pytest.raises(InvalidInputError, match="alpha must be a number, got True"):
        SlidingModeGains(alpha=True)


STRING_CASES: dict[str, tuple[Callable[[], Any], str]] = {
    "settings": (
        lambda: SimulationSettings(duration="0.1"),
        "duration must be a number, got the string '0.1'",
    ),
    "perturbation": (
        lambda: load_robot("paper").perturbed(payload="3"),
        "payload must be a number, got the string '3'",
    ),
    "gains": (lambda: SlidingModeGains(delta="0.01"), "delta must be a number, got the string"),
    "vector": (
        lambda: Plant(load_robot("paper")).reset(["0", "0", "0"], [0.0, 0.0, 0.0]),
        r"q0 must be a vector of numbers, got strings: \['0', '0', '0'\]",
    ),
    "array of strings": (
        lambda: Plant(load_robot("paper")).reset(np.array(["0", "0", "0"]), [0.0] * 3),
        "q0 must be a vector of numbers, got strings",
    ),
}


@pytest.mark.parametrize("case", sorted(STRING_CASES))
def test_numbers_written_as_strings_are_refused(case: str) -> None:
    """float("0.1") would take them: a slip from a TOML or JSON file, refused by name."""
    call, message = STRING_CASES[case]
    with pytest.raises(InvalidInputError, match=message):
        call()


@pytest.mark.parametrize("start", ["full", None, 0])
def test_an_initial_current_that_is_not_known(start: Any) -> None:
    from smcvel_pin.exceptions import UnknownNameError

    with pytest.raises(
        UnknownNameError, match=f"unknown initial_current {start!r}; known: holding, zero"
    ):
        SimulationSettings(initial_current=start)


class _NoSuper(FloatController):
    """A newcomer's slip: an __init__ that does not call super().__init__(nv)."""

    def __init__(self, nv: int) -> None:
        self.gain = 1.0

    def step(self, t: float, q: Any, v: Any, qa: Any, va: Any, ref: Any) -> Any:
        return [0.0] * 3


def _configured_plant() -> Plant:
    plant = Plant(load_robot("paper"))
    plant.configure(1e-5)
    return plant


def _run(controller: Any, reference: Any = None, duration: float = 1e-3) -> Any:
    arm = load_robot("paper")
    ref = PaperReference() if reference is None else reference
    return simulate(Plant(arm), controller, ref, SimulationSettings(duration=duration))


NEWCOMER_CASES: dict[str, tuple[Callable[[], Any], type, str]] = {
    "no super().__init__": (
        lambda: _run(_NoSuper(3)),
        InvalidInputError,
        r"the controller _NoSuper has no nv: its __init__ must call super\(\).__init__\(nv\)",
    ),
    "for_robot not unpacked": (
        lambda: _run(ConstantCommand(3), SinusoidReference.for_robot(load_robot("paper"))),
        InvalidInputError,
        r"got tuple whose first item is a Reference; unpack it: reference, q0 = Sinus",
    ),
    "drive as a name": (
        lambda: Plant(load_robot("paper"), drive="torque"),
        InvalidInputError,
        r"drive must be a Drive, got 'torque' \(build one: Drive\(kind='torque'\)\)",
    ),
    "omega of another length": (
        lambda: SinusoidReference([1.0, 1.0, 1.0], [1.0, 1.0]),
        DimensionError,
        r"omega has 2 entries: give one for all joints or one per joint \(amplitude has 3\)",
    ),
    "a short command": (
        lambda: _configured_plant().step([0.0, 0.0]),
        DimensionError,
        r"the command has 2 entries; the plant has nv = 3",
    ),
    "a long command": (
        lambda: _configured_plant().step([0.0, 0.0, 0.0, 1.0]),
        DimensionError,
        r"the command has 4 entries; the plant has nv = 3",
    ),
    "a number for a command": (
        lambda: _configured_plant().step(3.0),
        InvalidInputError,
        r"the command must be a list of 3 numbers, got 3.0",
    ),
    "strings for a command": (
        lambda: _configured_plant().step(["1", "2", "3"]),
        InvalidInputError,
        r"the command must be 3 numbers, got \['1', '2', '3'\]",
    ),
    "a step the default log rate does not fit": (
        lambda: SimulationSettings(step=3e-5, duration=0.3),
        InvalidInputError,
        r"\(log_rate = 1000 Hz, the default; log_rate = 1010.10101 Hz would fit\)",
    ),
    "samples that end before the trip": (
        lambda: _run(
            ConstantCommand(3),
            SampledReference([0.0, 0.005, 0.01], np.zeros((3, 3))),
            duration=0.3,
        ),
        InvalidInputError,
        r"the reference ends at t = 0.01 s, before the trip's duration = 0.3 s",
    ),
}


@pytest.mark.parametrize("case", sorted(NEWCOMER_CASES))
def test_a_newcomers_slips_get_one_line_that_says_what_to_do(case: str) -> None:
    call, kind, message = NEWCOMER_CASES[case]
    with pytest.raises(kind, match=message) as info:
        call()
    assert "\n" not in str(info.value)


def test_samples_may_be_extrapolated_on_request() -> None:
    ref = SampledReference([0.0, 0.005, 0.01], np.zeros((3, 3)), extrapolate=True)
    assert ref.end is None
    assert _run(ConstantCommand(3), ref, duration=0.02).completed
    assert SampledReference([0.0, 0.01], np.zeros((2, 3))).end == 0.01


@pytest.mark.parametrize("integrator", ["euler", "rk4"])
@pytest.mark.parametrize("drive", ["torque", "ideal"])
def test_a_command_of_strings_leaves_the_plant_as_it_was(integrator: str, drive: str) -> None:
    plant = Plant(load_robot("paper"), drive=Drive(drive))
    plant.configure(1e-5, integrator)
    plant.reset([0.1, 0.2, 0.3], [0.5, -0.5, 1.0])
    plant.step([1.0, 2.0, 3.0])
    before = (list(plant.q), list(plant.v), list(plant.i), list(plant.torque))
    with pytest.raises(InvalidInputError, match="must be 3 numbers"):
        plant.step(["1", "2", "3"])
    assert (plant.q, plant.v, plant.i, plant.torque) == before
    for bad in ([float("nan"), 0.0, 0.0], [0.0, float("inf"), 0.0]):  # one's own loop's NaN
        with pytest.raises(InvalidInputError, match="must be finite numbers"):
            plant.step(bad)
        assert (plant.q, plant.v, plant.i, plant.torque) == before
