"""The log's files (CSV through plain pandas and numpy, its side file, NPZ), to_dataframe,
signals by name and what they are, and the short reprs of what a user prints."""

from __future__ import annotations

import json
from typing import Any

import numpy as np
import pandas as pd
import pytest

from smcvel_pin import RobotModel
from smcvel_pin.control import InverseDynamicsVelocityController, SlidingModeCompensatedController
from smcvel_pin.exceptions import InvalidInputError, LogFormatError, UnknownNameError
from smcvel_pin.experiments import PaperExperiment
from smcvel_pin.experiments.compare import COMPARE_CONTROLLERS, controller_factories, run_comparison
from smcvel_pin.experiments.paper import Run
from smcvel_pin.sim import (
    LOG_FIELDS,
    PaperReference,
    Plant,
    SimulationLog,
    SinusoidReference,
    simulate,
)
from smcvel_pin.sim.log import (
    DERIVED,
    FIELDS,
    SIGNALS,
    SimulationResult,
    csv_metadata_path,
)
from smcvel_pin.sim.settings import SimulationSettings

SHORT = PaperExperiment().replace(**{"settings.duration": 0.002})


@pytest.fixture(scope="module")
def runs() -> dict[str, Run]:
    """Every controller of the comparison on a 2 ms trip."""
    return run_comparison(SHORT)


@pytest.fixture(scope="module")
def result(arm: RobotModel) -> SimulationResult:
    s = SimulationSettings(step=1e-5, duration=0.02)
    plant = Plant(arm.perturbed(1.5, payload=3.0))
    return simulate(plant, SlidingModeCompensatedController.paper(arm), PaperReference(), s)


def test_plain_pandas_reads_the_csv_right(result: SimulationResult, tmp_path) -> None:  # type: ignore[no-untyped-def]
    log = result.log
    path = log.save(tmp_path / "run.csv")
    df = pd.read_csv(path)  # no options
    assert list(df.columns) == log.columns() and df.columns[0] == "t"
    assert df.shape == (len(log), 1 + log.nv * (len(LOG_FIELDS) + len(log.signals)))
    assert all(dtype == np.float64 for dtype in df.dtypes)
    np.testing.assert_array_equal(df["t"], log.t)
    for j, name in enumerate(log.joint_names):
        np.testing.assert_array_equal(df[f"q_{name}"], log.q[:, j])
        np.testing.assert_array_equal(df[f"v_ref_{name}"], log.v_ref[:, j])
        np.testing.assert_array_equal(df[f"signal_s_{name}"], log.signals["s"][:, j])
    pd.testing.assert_frame_equal(df, log.to_dataframe())


def test_numpy_genfromtxt_reads_the_csv_with_its_names(result: SimulationResult, tmp_path) -> None:  # type: ignore[no-untyped-def]
    path = result.log.save(tmp_path / "run.csv")
    table = np.genfromtxt(path, delimiter=",", names=True)
    assert list(table.dtype.names) == result.log.columns()
    np.testing.assert_array_equal(table["error_joint2"], result.log.error[:, 1])


def test_the_side_file_says_what_each_column_is(result: SimulationResult, tmp_path) -> None:  # type: ignore[no-untyped-def]
    path = result.log.save(tmp_path / "run.csv")
    side = csv_metadata_path(path)
    assert side == tmp_path / "run.meta.json"
    meta = json.loads(side.read_text())
    assert meta["table"] == "run.csv" and meta["joint_names"] == ["joint1", "joint2", "joint3"]
    assert meta["metadata"]["controller"]["delta"] == 0.001
    assert meta["descriptions"]["error"] == "velocity error q̃̇ = q̇_d − q̇ [rad/s]"
    assert meta["descriptions"]["command"].endswith("[N·m]")  # the torque drive's unit
    signals = {f"signal_{k}" for k in result.log.signals}
    assert set(meta["descriptions"]) == {"t", *LOG_FIELDS, *signals}


def test_csv_and_npz_round_trip_without_the_old_prefix(result: SimulationResult, tmp_path) -> None:  # type: ignore[no-untyped-def]
    log = result.log
    for suffix in (".csv", ".npz"):
        back = SimulationLog.load(log.save(tmp_path / f"run{suffix}"))
        for name in ("t", *LOG_FIELDS):
            np.testing.assert_array_equal(getattr(back, name), getattr(log, name))
        assert list(back.signals) == list(log.signals)
        for k, v in log.signals.items():
            np.testing.assert_array_equal(back.signals[k], v)
        assert back.metadata == log.metadata and back.joint_names == log.joint_names
    with np.load(tmp_path / "run.npz") as z:
        assert "signal_s" in z.files and not any("__" in k for k in z.files)


def test_a_csv_without_its_side_file_or_with_other_columns_is_refused(
    result: SimulationResult, tmp_path
) -> None:  # type: ignore[no-untyped-def]
    path = result.log.save(tmp_path / "run.csv")
    side = csv_metadata_path(path)
    text = side.read_text()
    side.unlink()
    with pytest.raises(LogFormatError, match=r"could not be read: its metadata file .*run\.meta"):
        SimulationLog.load(path)
    meta = json.loads(text)
    meta["signals"] = meta["signals"][:-1]
    side.write_text(json.dumps(meta))
    with pytest.raises(LogFormatError, match="are not those of run.meta.json"):
        SimulationLog.load(path)


def test_an_empty_log_and_one_without_joint_names_round_trip(tmp_path) -> None:  # type: ignore[no-untyped-def]
    z = np.zeros((0, 2))
    empty = SimulationLog(np.zeros(0), *[z] * 9, joint_names=("a", "b"))
    back = SimulationLog.load(empty.save(tmp_path / "empty.csv"))
    assert len(back) == 0 and back.q.shape == (0, 2)
    ones = np.ones((3, 2))
    anonymous = SimulationLog(np.arange(3.0), *[ones] * 9, signals={"s": 2 * ones})
    assert anonymous.columns()[1:3] == ["q_0", "q_1"]
    back = SimulationLog.load(anonymous.save(tmp_path / "anonymous.csv"))
    np.testing.assert_array_equal(back.signals["s"], 2 * ones)


def test_npz_logs_of_the_previous_format_still_load(result: SimulationResult, tmp_path) -> None:  # type: ignore[no-untyped-def]
    log = result.log
    arrays: dict[str, Any] = {"t": log.t, **{f: getattr(log, f) for f in LOG_FIELDS}}
    arrays.update({f"signal__{k}": v for k, v in log.signals.items()})
    header = {"format": "smcvel-pin log 1", "joint_names": list(log.joint_names)}
    header.update({"robot_name": log.robot_name, "metadata": log.metadata})
    np.savez(tmp_path / "old.npz", header=np.array(json.dumps(header)), **arrays)
    back = SimulationLog.load(tmp_path / "old.npz")
    np.testing.assert_array_equal(back.signals["u_sl"], log.signals["u_sl"])
    header["format"] = "smcvel-pin log 0"
    np.savez(tmp_path / "older.npz", header=np.array(json.dumps(header)), **arrays)
    with pytest.raises(LogFormatError, match="this version reads 'smcvel-pin log 2'"):
        SimulationLog.load(tmp_path / "older.npz")


def test_signals_by_name_and_their_units(result: SimulationResult) -> None:
    log = result.log
    np.testing.assert_array_equal(log.signal("error"), log.error)
    np.testing.assert_array_equal(log.signal("position_error"), log.q - log.q_ref)
    np.testing.assert_array_equal(log.signal("position_error"), -log.signals["xi"])  # ξ = q_d − q
    np.testing.assert_array_equal(log.signal("s"), log.signal("signal_s"))
    np.testing.assert_array_equal(log.signal("v"), log.v)  # the field wins the bare name
    np.testing.assert_array_equal(log.signal("signal_v"), log.signals["v"])
    names = log.signal_names()
    assert names[: len(LOG_FIELDS)] == list(LOG_FIELDS) and "signal_v" in names
    assert "s" in names and "v" not in names[len(LOG_FIELDS) :]
    assert [log.unit(k) for k in ("q", "error", "current", "command", "s", "signal_v")] == [
        "rad",
        "rad/s",
        "A",
        "N·m",
        "rad/s",
        "rad/s²",
    ]
    assert log.unit("mystery") == ""
    with pytest.raises(UnknownNameError, match="unknown signal 'sigma'; this log has: q, v, "):
        log.signal("sigma")
    with pytest.raises(InvalidInputError, match="a signal name must be a string"):
        log.signal(3)  # type: ignore[arg-type]


def test_every_built_in_controller_signal_is_documented(runs: dict[str, Run]) -> None:
    """Each controller of the comparison logs only signals that SIGNALS describes (with a
    unit), and the log's fields and derived quantities are described too."""
    assert set(runs) == set(COMPARE_CONTROLLERS)
    for name, run in runs.items():
        logged = set(run.result.log.signals)
        assert logged and logged <= set(SIGNALS), (name, logged - set(SIGNALS))
    assert set(runs["smc"].result.log.signals) == {
        "xi", "zeta", "s", "s1", "v", "du_sl", "u_sl", "a", "tau",
    }  # fmt: skip
    assert set(runs["id"].result.log.signals) == {"xi", "v", "tau"}
    assert "error" not in set().union(*(r.result.log.signals for r in runs.values()))
    assert set(FIELDS) == {"t", *LOG_FIELDS} and set(DERIVED) == {"position_error"}
    assert all(description for description, _ in (*FIELDS.values(), *SIGNALS.values()))


def test_reprs_are_short(
    arm: RobotModel, ur5: RobotModel, result: SimulationResult, runs: dict[str, Run]
) -> None:
    """What a user prints: a line, not the arrays (the issue saw 58 kB)."""
    reference, q0 = SinusoidReference.for_robot(ur5)
    controller = InverseDynamicsVelocityController.paper(ur5)
    long_run = simulate(Plant(ur5), controller, reference, SimulationSettings(duration=0.01), q0=q0)
    objects: list[Any] = [
        result,
        result.log,
        result.metrics,
        long_run,
        long_run.log,
        arm,
        ur5,
        arm.perturbed(1.5, payload=3.0),
        Plant(arm),
        Plant(ur5),
        PaperReference(),
        SimulationSettings(),
        SlidingModeCompensatedController.paper(ur5).smc,
        *(r.result for r in runs.values()),
    ]
    for run in runs.values():
        objects.append(_controller_of(SHORT, run.name))
    for obj in objects:
        text = repr(obj)
        assert len(text) < 300, text
        assert str(obj) == text and "array(" not in text and "\n" not in text
    text = repr(result)
    assert text.startswith("SimulationResult(robot='dd3dof', controller='SlidingModeCompensated")
    assert "L2=" in text and "rows)" in text
    assert repr(result.log).startswith("SimulationLog(robot='dd3dof', nv=3, rows=21, t=0..0.02 s")


def _controller_of(cfg: PaperExperiment, name: str) -> Any:
    nominal = cfg.nominal()
    return controller_factories(cfg, nominal, cfg.plant(nominal), names=[name])[name]()
