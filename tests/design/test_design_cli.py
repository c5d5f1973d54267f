"""``smcvel-pin design`` and ``paper --gains``: files, one-line typed errors."""

from __future__ import annotations

import json

import pytest

from smcvel_pin.cli import build_parser, experiment, main
from smcvel_pin.design import load_design

SMALL = ["--samples", "4", "--duration", "1", "--no-figure"]


@pytest.fixture(scope="module")
def design_file(tmp_path_factory):
    out = tmp_path_factory.mktemp("design")
    args = ["design", "--payload", "0:10", "--inertia-scale", "0.5:1.5", *SMALL]
    code = main([*args, "--controller-period", "1e-4", "--surface", "60", "--out", str(out)])
    assert code == 0
    return out / "design.json"


def test_design_prints_and_writes(design_file, capsys):
    data = json.loads(design_file.read_text())
    (entry,) = data["designs"]
    assert entry["controller_period"] == 1e-4 and entry["smc"]["law"] == "reduced"
    assert entry["assessment"]["meets"] is True
    assert entry["bounds"]["alpha1"] > 0


def test_design_for_the_theorem_law_on_the_command_line(tmp_path):
    args = ["design", "--payload", "0:10", "--law", "theorem", *SMALL]
    code = main([*args, "--controller-period", "1e-4", "--surface", "60", "--out", str(tmp_path)])
    assert code == 0
    (entry,) = json.loads((tmp_path / "design.json").read_text())["designs"]
    assert entry["smc"]["law"] == "theorem" and entry["assessment"]["meets"] is True


def test_paper_takes_the_design(design_file):
    args = build_parser().parse_args(
        ["paper", "--gains", str(design_file), "--controller-period", "1e-4"]
    )
    config = experiment(args)
    got = load_design(design_file)
    assert config.smc == got.smc and config.gains == got.velocity_gains
    args = build_parser().parse_args(["paper", "--gains", str(design_file)])
    with pytest.raises(Exception, match="no design for a controller period of 1e-05"):
        experiment(args)


@pytest.mark.parametrize(
    ("argv", "match"),
    [
        (["design", *SMALL], "single plant"),
        (["design", "--payload", "10:0", *SMALL], "empty range"),
        (["design", "--payload", "0:10", "--controller-period", "0.05", *SMALL], "Tc <="),
        (["design", "--study", "paper_robustness", "--payload", "0:1", *SMALL], "drop --payload"),
    ],
)
def test_bad_design_input_is_one_line(argv, match, capsys, tmp_path):
    assert main([*argv, "--out", str(tmp_path)]) == 2
    err = capsys.readouterr().err.strip()
    assert err.startswith("smcvel-pin: error:") and match in err and "\n" not in err


def test_a_gains_file_that_is_not_a_design(tmp_path, capsys):
    bad = tmp_path / "summary.json"
    bad.write_text('{"controllers": {}}')
    argv = ["paper", "--gains", str(bad), "--duration", "0.01", "--no-figures", "--no-html"]
    assert main([*argv, "--out", str(tmp_path), "--quiet"]) == 2
    err = capsys.readouterr().err.strip()
    assert "is not a design file" in err and "\n" not in err


def test_zero_tube_is_refused_by_the_parser(capsys):
    with pytest.raises(SystemExit):
        main(["design", "--payload", "0:10", "--tube-velocity", "0"])
    assert "must be > 0" in capsys.readouterr().err


def test_a_study_takes_the_design(design_file, tmp_path):
    study = tmp_path / "s.toml"
    study.write_text(
        '[study]\nname = "g"\nsamples = 1\n[settings]\nstep = 1e-4\nduration = 0.02\n'
        "controller_period = 1e-4\n[controllers.smc]\n[controllers.id]\n"
    )
    out = tmp_path / "out"
    argv = ["study", "run", str(study), "--gains", str(design_file), "--executor", "serial"]
    assert main([*argv, "--out", str(out), "--quiet"]) == 0
    meta = json.loads((out / "study.json").read_text())
    smc = meta["study"]["controllers"]["smc"]
    assert smc["delta"] == load_design(design_file, 1e-4).smc.delta
    assert meta["study"]["controllers"]["id"] == {"type": "id"}


def test_several_smc_controllers_take_the_design_once(design_file, tmp_path, capsys):
    study = tmp_path / "s.toml"
    study.write_text(
        '[study]\nname = "g2"\nsamples = 1\n[settings]\nstep = 1e-4\nduration = 0.02\n'
        'controller_period = 1e-4\n[controllers.id]\n[controllers.smc]\nlaw = "paper"\n'
        '[controllers.smc-reduced]\ntype = "smc"\nlaw = "reduced"\n'
    )
    out = tmp_path / "out"
    argv = ["study", "run", str(study), "--gains", str(design_file), "--executor", "serial"]
    assert main([*argv, "--out", str(out), "--quiet"]) == 0
    assert "smc does, smc-reduced dropped" in capsys.readouterr().err
    meta = json.loads((out / "study.json").read_text())
    assert list(meta["study"]["controllers"]) == ["id", "smc"]
    assert meta["study"]["controllers"]["smc"]["delta"] == load_design(design_file, 1e-4).smc.delta
