"""Messages that used to mislead: ``gravity(None)`` said "q has 1 entries", a
``Controller.compute`` returning strings was "the controller raised ValueError", an empty
``joint_names`` in a CSV log's side file was blamed on columns it never had."""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any

import numpy as np
import pytest
from helpers import needs_native

from smcvel_pin import (
    Controller,
    InvalidInputError,
    PaperReference,
    Plant,
    SimulationLog,
    SimulationSettings,
    load_robot,
    simulate,
)
from smcvel_pin.exceptions import ControllerFailedError, DimensionError, LogFormatError
from smcvel_pin.sim.log import csv_metadata_path


@pytest.mark.parametrize(
    "call",
    ["gravity", "mass_matrix", "potential_energy", "tool_position"],
)
def test_none_for_q_is_called_none(call: str) -> None:
    arm = load_robot("paper")
    with pytest.raises(InvalidInputError) as info:
        getattr(arm, call)(None)
    text = str(info.value)
    assert text.startswith("q is None") and "3 numbers" in text and "nq = 3" in text
    assert "1 entries" not in text


def test_none_for_v_or_a_is_named() -> None:
    arm = load_robot("paper")
    with pytest.raises(InvalidInputError, match=r"^v is None: .*nv = 3"):
        arm.inverse_dynamics(np.zeros(3), None, np.zeros(3))
    with pytest.raises(InvalidInputError, match=r"^a is None"):
        arm.inverse_dynamics(np.zeros(3), np.zeros(3), None)


def test_a_single_number_for_q_is_called_so() -> None:
    with pytest.raises(DimensionError) as info:
        load_robot("paper").gravity(0.5)
    assert "q is a single number (0.5), expected a vector of 3" in str(info.value)


class Strings(Controller):
    def compute(self, t, q, v, ref):  # type: ignore[no-untyped-def]
        return ["up", "down", "stop"] if t >= 0.01 else np.zeros(3)


class Booleans(Controller):
    def compute(self, t, q, v, ref):  # type: ignore[no-untyped-def]
        return np.array([True, False, True])


def _run(controller: Any, backend: str = "python") -> Any:
    arm = load_robot("paper")
    settings = SimulationSettings(duration=0.02)
    return simulate(Plant(arm), controller, PaperReference(), settings, loop=backend)


@pytest.mark.parametrize("backend", ["python", pytest.param("hybrid", marks=needs_native)])
def test_a_compute_returning_strings_is_what_it_returned(backend: str) -> None:
    with pytest.raises(ControllerFailedError) as info:
        _run(Strings(3), backend)
    text = str(info.value)
    assert "Strings.compute returned ['up', 'down', 'stop'], expected 3 numbers" in text
    assert "raised" not in text
    assert info.value.step == 1000  # when it first returned them


def test_a_compute_returning_booleans_is_refused() -> None:
    with pytest.raises(ControllerFailedError, match=r"Booleans.compute returned array\(\[ True"):
        _run(Booleans(3))


def test_an_empty_joint_names_in_a_side_file_is_named(
    small_log: SimulationLog, tmp_path: Path
) -> None:
    """The side file's joint_names emptied (and its nv kept): the message says the list is
    empty and names the joints the CSV's columns have, not invented columns q_0, q_1..."""
    path = small_log.save(tmp_path / "run.csv")
    side = csv_metadata_path(path)
    meta = json.loads(side.read_text())
    meta["joint_names"] = []
    side.write_text(json.dumps(meta))
    with pytest.raises(LogFormatError) as info:
        SimulationLog.load(path)
    text = str(info.value)
    assert "run.meta.json" in text and "empty 'joint_names'" in text
    assert "joint1, joint2, joint3" in text and "q_0" not in text
