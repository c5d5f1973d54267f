"""The comparison: its tuning rule, a short trip of every controller, its files, the CLI."""

from __future__ import annotations

import json
import math
import pickle

import numpy as np
import pytest

from smcvel_pin import cli
from smcvel_pin.control import (
    BoundaryLayerSlidingModeController,
    InverseDynamicsVelocityController,
    PIGravityController,
    SlidingModeCompensatedController,
    SuperTwistingController,
    TimeDelayEstimationController,
)
from smcvel_pin.exceptions import InvalidInputError, UnknownNameError
from smcvel_pin.experiments import (
    COMPARE_CONTROLLERS,
    PaperExperiment,
    Tuning,
    controller_factories,
    format_comparison,
    run_comparison,
    write_comparison,
)
from smcvel_pin.experiments.compare import (
    layer_bandwidth,
    summarize_comparison,
    tuned_gains,
)
from smcvel_pin.model.motor import Drive
from smcvel_pin.sim import SimulationSettings

SHORT = PaperExperiment(settings=SimulationSettings(duration=0.05))


def test_the_tuning_rule_on_the_papers_set_up() -> None:
    cfg = PaperExperiment()
    g = tuned_gains(cfg, cfg.nominal())
    assert g.bound == 750.0 and g.layer_bandwidth == pytest.approx(1.26 / 3e-3)
    np.testing.assert_allclose(g.inertia, [9.0, 8.0 / 3.0, 1.0 / 3.0])
    np.testing.assert_allclose(g.pi.kp, [540.0, 160.0, 20.0])
    np.testing.assert_allclose(g.pi.ki, [8100.0, 2400.0, 300.0])
    assert (g.bl_smc.lam, g.bl_smc.kd, g.bl_smc.k) == pytest.approx((30.0, 30.0, 750.0))
    assert g.bl_smc.phi == pytest.approx(750.0 / (420.0 - 30.0))
    assert (g.st_smc.k1, g.st_smc.k2) == pytest.approx((1.5 * math.sqrt(750.0), 825.0))
    assert g.st_smc.c == 60.0
    assert g.tde.mbar == pytest.approx(0.037768, rel=1e-4)
    d = g.as_dict()
    assert d["rule"] and json.dumps(d)  # stated, and JSON-friendly
    # the free choices
    g2 = tuned_gains(cfg, cfg.nominal(), Tuning(bound=1e4, layer_bandwidth=1030.0))
    assert g2.st_smc.k2 == pytest.approx(1.1e4) and g2.bl_smc.phi == pytest.approx(10.0)
    ideal = PaperExperiment(drive=Drive("ideal"))
    assert layer_bandwidth(ideal) == pytest.approx(1.0 / (5 * 1e-5))  # the sampling limit only


def test_factories_make_fresh_controllers_of_each_kind_and_pickle() -> None:
    nominal = SHORT.nominal()
    plant = SHORT.plant(nominal)
    f = controller_factories(SHORT, nominal, plant)
    assert tuple(f) == COMPARE_CONTROLLERS
    kinds = {
        "oracle": InverseDynamicsVelocityController,
        "id": InverseDynamicsVelocityController,
        "smc": SlidingModeCompensatedController,
        "pi": PIGravityController,
        "bl-smc": BoundaryLayerSlidingModeController,
        "st-smc": SuperTwistingController,
        "tde": TimeDelayEstimationController,
    }
    for name, make in f.items():
        a, b = make(), make()
        assert type(a) is kinds[name] and a is not b
    assert f["oracle"]().robot is plant.robot and f["id"]().robot is nominal
    back = pickle.loads(pickle.dumps(f))
    assert back["tde"]().describe() == f["tde"]().describe()
    with pytest.raises(UnknownNameError, match="unknown controller 'lqr'; known: bl-smc"):
        controller_factories(SHORT, nominal, plant, names=["lqr"])
    with pytest.raises(InvalidInputError, match="bound = -1.0 is not allowed"):
        Tuning(bound=-1.0)
    with pytest.raises(InvalidInputError, match="plant must be a Plant"):
        controller_factories(SHORT, nominal, nominal)  # type: ignore[arg-type]


def test_a_short_comparison_writes_its_table_and_figure(tmp_path) -> None:  # type: ignore[no-untyped-def]
    runs = run_comparison(SHORT)
    assert tuple(runs) == COMPARE_CONTROLLERS
    assert all(r.diverged is None for r in runs.values())
    written = write_comparison(SHORT, runs, tmp_path)
    assert {"summary.json", "table.txt", "compare_errors.png"} <= set(written)
    assert (tmp_path / "compare_errors.png").read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    table = (tmp_path / "table.txt").read_text()
    for name in COMPARE_CONTROLLERS:
        assert any(line.startswith(f"{name} ") for line in table.splitlines()), name
        assert (tmp_path / f"{name}.npz").is_file()
    for column in ("L2_T", "max|e|", "chattering", "peak V", "peak i", "energy", "status"):
        assert column in table
    assert "upper bound" in table and "lambda_A" in table  # the oracle and the rule, stated
    summary = json.loads((tmp_path / "summary.json").read_text())
    assert list(summary["controllers"]) == list(COMPARE_CONTROLLERS)
    row = summary["controllers"]["tde"]
    assert row["controller"]["type"] == "TimeDelayEstimationController"
    assert row["L2"] == runs["tde"].result.metrics.L2 and row["energy"] > 0
    assert summary["tuning"]["bl-smc"]["phi"] == pytest.approx(750.0 / 390.0)
    # the compensated laws beat plain inverse dynamics on the perturbed arm
    l2 = {n: r.result.metrics.L2 for n, r in runs.items()}
    assert l2["smc"] < l2["id"] and l2["bl-smc"] < l2["id"] and l2["tde"] < l2["id"]
    assert l2["oracle"] < l2["id"]


def test_a_divergence_is_a_row_with_its_time() -> None:
    summary = {
        "controllers": {
            "tde": {
                "description": "time-delay estimation",
                "L2": 1.0,
                "max_abs_error": 2.0,
                "chattering": 3.0,
                "peak_voltage": 4.0,
                "peak_current": 5.0,
                "energy": 6.0,
                "diverged": {"time": 0.00123},
            }
        }
    }
    assert "div@0.00123s" in format_comparison(summary)


def test_cli_compare_runs_a_subset_and_prints_the_table(tmp_path, capsys) -> None:  # type: ignore[no-untyped-def]
    out = tmp_path / "cmp"
    argv = ["compare", "--duration", "0.02", "--out", str(out), "--quiet"]
    code = cli.main([*argv, "--controllers", "id", "tde", "--no-figures"])
    assert code == 0
    printed = capsys.readouterr().out
    rows = [line.split()[0] for line in printed.splitlines()[2:4]]
    assert "L2_T [rad/s]" in printed and rows == ["id", "tde"]
    assert (out / "table.txt").is_file() and not (out / "compare_errors.png").exists()
    summary = json.loads((out / "summary.json").read_text())
    assert list(summary["controllers"]) == ["id", "tde"]
    assert summary["settings"]["settings"]["duration"] == 0.02
    code = cli.main([*argv, "--controllers", "st-smc", "--bound", "1e4"])
    assert code == 0
    assert json.loads((out / "summary.json").read_text())["tuning"]["bound"] == 1e4


def test_cli_compare_refuses_unknown_controllers(capsys) -> None:  # type: ignore[no-untyped-def]
    with pytest.raises(SystemExit) as exc:
        cli.main(["compare", "--controllers", "lqr"])
    assert exc.value.code == 2
    assert "invalid choice: 'lqr'" in capsys.readouterr().err


def test_summary_states_the_oracle_as_an_upper_bound() -> None:
    runs = run_comparison(SHORT.replace(**{"settings.duration": 0.01}), controllers=["oracle"])
    s = summarize_comparison(SHORT, runs)
    assert "upper bound" in s["controllers"]["oracle"]["description"]


def test_compare_runs_its_controllers_over_a_study(tmp_path, capsys) -> None:  # type: ignore[no-untyped-def]
    from smcvel_pin import cli

    study = tmp_path / "s.toml"
    study.write_text(
        '[study]\nname = "c"\nsamples = 2\nseed = 1\n[settings]\nstep = 1e-4\nduration = 0.02\n'
        "[controllers.id]\n[uncertainty.random]\n"
        'payload = { dist = "uniform", low = 0, high = 5 }\n'
    )
    out = tmp_path / "out"
    argv = ["compare", "--study", str(study), "--controllers", "id", "smc", "tde"]
    assert cli.main([*argv, "--out", str(out), "--quiet", "--workers", "1", "--no-figures"]) == 0
    text = capsys.readouterr().out
    for name in ("id", "smc", "tde"):
        assert f"\n{name} " in text
    assert "L2_T(id) / L2_T(smc) over 2 plants" in text


def test_compare_over_a_study_keeps_its_sliding_mode_settings(tmp_path, capsys) -> None:  # type: ignore[no-untyped-def]
    """The study's [controllers.smc] options are the experiment's gains: compare's smc
    rows are the study's own smc rows, and id runs with the same kv, ki."""
    from smcvel_pin import cli
    from smcvel_pin.studies import read_rows, run_study

    study = tmp_path / "s.toml"
    study.write_text(
        '[study]\nname = "c"\nsamples = 2\nseed = 1\n[settings]\nstep = 1e-4\nduration = 0.02\n'
        '[controllers.smc]\nlaw = "reduced"\ndelta = 0.01\nkv = 40.0\nki = 400.0\n'
        "[controllers.id]\nkv = 40.0\nki = 400.0\n[uncertainty.random]\n"
        'payload = { dist = "uniform", low = 0, high = 5 }\n'
    )
    own = tmp_path / "own"
    run_study(study, own, executor="serial")
    out = tmp_path / "out"
    argv = ["compare", "--study", str(study), "--controllers", "id", "smc"]
    assert cli.main([*argv, "--out", str(out), "--quiet", "--workers", "1", "--no-figures"]) == 0
    assert "from the study's smc: law = reduced, delta = 0.01, kv = 40.0" in capsys.readouterr().out
    mine, theirs = read_rows(own), read_rows(out)
    for name in ("id", "smc"):
        a = mine[mine.controller == name].sort_values("plant").L2.to_numpy()
        b = theirs[theirs.controller == name].sort_values("plant").L2.to_numpy()
        assert a.tolist() == b.tolist() and len(a) == 2


def test_a_baselines_gains_do_not_depend_on_another_baselines_rule() -> None:
    """kv = 500 leaves bl-smc's λ_A = 420 rad/s below its κ: only bl-smc is refused."""
    from smcvel_pin.exceptions import StudyError
    from smcvel_pin.studies import Study, StudySettings, prepare

    settings = StudySettings(duration=0.002)
    for name in ("oracle", "pi", "st-smc", "tde"):
        assert prepare(Study(controllers={name: {"kv": 500.0}}, settings=settings))
    with pytest.raises(StudyError, match=r"controller 'bl-smc': layer_bandwidth = 420"):
        prepare(Study(controllers={"bl-smc": {"kv": 500.0}}, settings=settings))
