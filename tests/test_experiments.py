"""The paper experiment and the command line, on short trips."""

from __future__ import annotations

import dataclasses
import json

import numpy as np
import pytest

from smcvel_pin import cli
from smcvel_pin.controllers import SlidingModeCompensatedController
from smcvel_pin.exceptions import InvalidInputError, UnknownNameError
from smcvel_pin.experiments import (
    PaperExperiment,
    format_table,
    run_paper_experiment,
    summarize,
    sweep,
    write_outputs,
)
from smcvel_pin.simulation import SimulationLog


def test_defaults_are_the_papers_set_up() -> None:
    cfg = PaperExperiment()
    assert (cfg.payload, cfg.inertia_scale, cfg.delta, cfg.law) == (3.0, 1.5, 1e-3, "paper")
    assert (cfg.step, cfg.duration, cfg.drive, cfg.switching) == (1e-5, 4.0, "torque", "eq56")
    d = cfg.as_dict()
    assert d["gains"] == {
        "kv": 60.0,
        "ki": 900.0,
        "c": 60.0,
        "alpha": 750.0,
        "beta": 1650.0,
        "gamma": 7.5,
        "delta": 1e-3,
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
        PaperExperiment(law="book")
    with pytest.raises(InvalidInputError, match="controller_period = 2.5e-05 s"):
        PaperExperiment(controller_period=2.5e-5)


def test_short_trip_compensation_wins_and_outputs_are_written(tmp_path) -> None:  # type: ignore[no-untyped-def]
    cfg = PaperExperiment(duration=0.1)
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
    assert summary["settings"]["payload"] == 3.0 and summary["settings"]["step"] == 1e-5
    assert summary["L2_ratio_id_over_smc"] == pytest.approx(ratio)
    for fig in ("fig3_velocity.png", "fig4_error_id.png", "fig5_error_smc.png", "fig_command.png"):
        data = (tmp_path / fig).read_bytes()
        assert data[:8] == b"\x89PNG\r\n\x1a\n" and len(data) > 10_000 and fig in written
    table = format_table(summary)
    assert "L2_T(id) / L2_T(smc)" in table and "smc" in table


def test_a_diverging_run_is_recorded_not_raised() -> None:
    """A speed limit below the reference's peak makes the run stop early: the experiment
    keeps the partial result and says when and where."""
    cfg = PaperExperiment(duration=0.8, step=1e-4, max_speed=1.0)
    runs = run_paper_experiment(cfg)
    for run in runs.values():
        assert run.diverged is not None and not run.result.completed
        assert 0.2 < run.diverged.time < 0.8 and run.diverged.quantity == "velocity"
        assert run.result.log.t[-1] < run.diverged.time
    summary = summarize(cfg, runs)
    assert summary["smc"]["diverged"]["joint_name"] == runs["smc"].diverged.joint_name
    assert "div@" in format_table(summary)


def test_sweep_rows(tmp_path) -> None:  # type: ignore[no-untyped-def]
    rows = sweep(
        "delta",
        [1e-3, 1e-1],
        laws=["reduced"],
        controllers=["id", "smc"],
        config=PaperExperiment(duration=0.02),
    )
    assert [(r.controller, r.law, r.value) for r in rows] == [
        ("id", "-", 1e-3),
        ("id", "-", 1e-1),
        ("smc", "reduced", 1e-3),
        ("smc", "reduced", 1e-1),
    ]
    assert rows[0].L2 == rows[1].L2  # delta does not enter inverse dynamics
    assert all(r.diverged_at is None and r.L2 > 0 for r in rows)
    with pytest.raises(UnknownNameError, match="sweep parameter"):
        sweep("gravity", [1.0])


def test_parallel_sweep_gives_the_same_rows() -> None:
    kw: dict = {
        "laws": ["paper"],
        "controllers": ["id", "smc"],
        "config": PaperExperiment(duration=0.01),
    }
    done: list[str] = []
    serial = sweep("delta", [1e-3, 1.0], **kw)
    parallel = sweep(
        "delta", [1e-3, 1.0], jobs=2, progress=lambda label: lambda f: done.append(label), **kw
    )

    def strip(rows):  # type: ignore[no-untyped-def]
        return [dataclasses.replace(r, wall_time=0.0) for r in rows]

    assert strip(parallel) == strip(serial) and len(serial) == 4
    assert all(r.wall_time > 0 for r in parallel)
    assert sorted(done) == sorted(
        f"{c} {'paper' if c == 'smc' else ''} delta={v:g}"
        for c in ("id", "smc")
        for v in (1e-3, 1.0)
    )
    with pytest.raises(InvalidInputError, match="jobs = 0"):
        sweep("delta", [1e-3], jobs=0)


def test_cli_paper_writes_its_outputs(tmp_path, capsys) -> None:  # type: ignore[no-untyped-def]
    out = tmp_path / "paper"
    code = cli.main(["paper", "--duration", "0.02", "--out", str(out), "--no-html", "--quiet"])
    assert code == 0
    printed = capsys.readouterr().out
    assert "L2_T(id) / L2_T(smc)" in printed
    assert (out / "summary.json").is_file() and (out / "fig5_error_smc.png").is_file()


def test_cli_sweep_and_info(tmp_path, capsys) -> None:  # type: ignore[no-untyped-def]
    js = tmp_path / "s.json"
    code = cli.main(
        [
            "sweep",
            "controller_period",
            "--values",
            "1e-5",
            "1e-4",
            "--laws",
            "reduced",
            "--duration",
            "0.01",
            "--json",
            str(js),
            "--quiet",
        ]
    )
    assert code == 0
    rows = json.loads(js.read_text())["rows"]
    assert [r["value"] for r in rows] == [1e-5, 1e-4]
    assert cli.main(["info", "ur5"]) == 0
    assert "ur5: nq = 6" in capsys.readouterr().out


@pytest.mark.parametrize(
    ("argv", "text"),
    [
        (["paper", "--delta", "0"], "'0' is not allowed: it must be > 0"),
        (["paper", "--payload", "-1"], "'-1' is not allowed: it must be >= 0"),
        (["paper", "--law", "book"], "invalid choice: 'book'"),
        (["paper", "--step", "abc"], "'abc' is not a number"),
    ],
)
def test_cli_rejects_bad_values(argv, text, capsys) -> None:  # type: ignore[no-untyped-def]
    with pytest.raises(SystemExit) as info:
        cli.main(argv)
    assert info.value.code == 2
    assert text in capsys.readouterr().err


def test_cli_reports_library_errors(capsys) -> None:  # type: ignore[no-untyped-def]
    code = cli.main(["paper", "--controller-period", "2.5e-5", "--duration", "0.01", "--quiet"])
    assert code == 2
    assert "controller_period = 2.5e-05 s is not allowed" in capsys.readouterr().err
    assert cli.main(["info", "talos"]) == 2
