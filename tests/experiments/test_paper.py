"""The paper experiment and the command line, on short trips."""

from __future__ import annotations

import json

import numpy as np
import pytest

from smcvel_pin.control import SlidingModeCompensatedController
from smcvel_pin.exceptions import InvalidInputError, UnknownNameError
from smcvel_pin.experiments import (
    PaperExperiment,
    format_table,
    run_paper_experiment,
    summarize,
    write_outputs,
)
from smcvel_pin.sim import SimulationLog


def test_defaults_are_the_papers_set_up() -> None:
    cfg = PaperExperiment()
    assert (cfg.payload, cfg.inertia_scale, cfg.smc.delta, cfg.smc.law) == (3.0, 1.5, 1e-3, "paper")
    s = cfg.settings
    assert (s.step, s.duration, cfg.drive.kind, cfg.smc.switching) == (1e-5, 4.0, "torque", "eq56")
    d = cfg.as_dict()
    assert d["gains"] == {"kv": 60.0, "ki": 900.0}
    assert d["smc"] == {
        "c": 60.0,
        "alpha": 750.0,
        "beta": 1650.0,
        "gamma": 7.5,
        "delta": 1e-3,
        "switching": "eq56",
        "law": "paper",
        "beta_on": "error",
    }
    nominal = cfg.nominal()
    plant = cfg.plant(nominal)
    np.testing.assert_allclose(plant.robot.link_masses, [150.0, 150.0, 153.0])
    np.testing.assert_allclose(plant.robot.armature, [2e-4] * 3)
    np.testing.assert_allclose(nominal.link_masses, [100.0] * 3)
    assert isinstance(cfg.controller("smc", nominal), SlidingModeCompensatedController)
    with pytest.raises(UnknownNameError, match="unknown controller 'pid'"):
        cfg.controller("pid", nominal)


def test_bad_experiment_settings() -> None:
    with pytest.raises(InvalidInputError, match="payload = -3.0 kg"):
        PaperExperiment(payload=-3.0)
    with pytest.raises(UnknownNameError, match="unknown law"):
        PaperExperiment().replace(**{"smc.law": "book"})
    with pytest.raises(InvalidInputError, match="controller_period = 2.5e-05 s"):
        PaperExperiment().replace(**{"settings.controller_period": 2.5e-5})
    with pytest.raises(UnknownNameError, match="unknown setting smc.delt; known: smc.c"):
        PaperExperiment().replace(**{"smc.delt": 0.1})
    with pytest.raises(UnknownNameError, match="unknown experiment setting 'delta'"):
        PaperExperiment().replace(delta=0.1)
    with pytest.raises(InvalidInputError, match="settings must be a SimulationSettings"):
        PaperExperiment(settings={"step": 1e-5})  # type: ignore[arg-type]


def short(duration: float, **changes: object) -> PaperExperiment:
    return PaperExperiment().replace(**{"settings.duration": duration, **changes})


def test_short_trip_compensation_wins_and_outputs_are_written(tmp_path) -> None:  # type: ignore[no-untyped-def]
    cfg = short(0.1)
    runs = run_paper_experiment(cfg)
    assert all(r.diverged is None for r in runs.values())
    ratio = runs["id"].result.metrics.L2 / runs["smc"].result.metrics.L2
    assert ratio > 10  # the 4 s trip gives ~1e2 (README); here a short-trip sanity check
    written = write_outputs(cfg, runs, tmp_path, html=False, csv=True)
    summary = json.loads((tmp_path / "summary.json").read_text())
    for name in ("id", "smc"):
        for key in ("L2", "max_error", "chattering", "peak_voltage", "energy"):
            assert key in summary[name]
        assert summary[name]["L2"] == pytest.approx(runs[name].result.metrics.L2)
        back = SimulationLog.load(tmp_path / f"{name}.npz")
        np.testing.assert_array_equal(back.q, runs[name].result.log.q)
        assert (tmp_path / f"{name}.csv").stat().st_size > 0
    assert summary["settings"]["payload"] == 3.0
    assert summary["settings"]["settings"]["step"] == 1e-5
    assert summary["machine"]["pinocchio"] and summary["machine"]["numpy"]
    assert summary["L2_ratio_id_over_smc"] == pytest.approx(ratio)
    for fig in ("fig3_velocity.png", "fig4_error_id.png", "fig5_error_smc.png", "fig_command.png"):
        data = (tmp_path / fig).read_bytes()
        assert data[:8] == b"\x89PNG\r\n\x1a\n" and len(data) > 10_000 and fig in written
    table = format_table(summary)
    assert "L2_T(id) / L2_T(smc)" in table and "smc" in table


def test_a_diverging_run_is_recorded_not_raised() -> None:
    """A speed limit below the reference's peak makes the run stop early: the experiment
    keeps the partial result and says when and where."""
    cfg = short(0.8, **{"settings.step": 1e-4, "settings.max_speed": 1.0})
    runs = run_paper_experiment(cfg)
    for run in runs.values():
        assert run.diverged is not None and not run.result.completed
        assert 0.2 < run.diverged.time < 0.8 and run.diverged.quantity == "velocity"
        assert run.result.log.t[-1] < run.diverged.time
    summary = summarize(cfg, runs)
    assert summary["smc"]["diverged"]["joint_name"] == runs["smc"].diverged.joint_name
    assert "div@" in format_table(summary)
