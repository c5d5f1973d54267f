"""Files made for something else: a design.json for another robot or uncertainty set given
to ``paper --gains`` / ``study run --gains``, a log of another robot given to ``viz``.
Each is refused with the file, what it belongs to and the way out."""

from __future__ import annotations

import json
from pathlib import Path

import pytest
from badutil import PAPER_URDF, assert_one_line_error, run_cli

from smcvel_pin import SimulationLog
from smcvel_pin.cli import build_parser, experiment, main
from smcvel_pin.design import load_design
from smcvel_pin.design.files import ForeignDesignError, check_design
from smcvel_pin.exceptions import ForeignFileError
from smcvel_pin.studies import load_study

SMALL = ["--samples", "4", "--duration", "1", "--no-figure", "--surface", "60"]


@pytest.fixture(scope="module")
def design_file(tmp_path_factory: pytest.TempPathFactory) -> Path:
    """A design for the paper arm with payloads 0..1 kg and inertia 0.5..1.5 (the paper's
    3 kg payload is outside it)."""
    out = tmp_path_factory.mktemp("design")
    argv = ["design", "--payload", "0:1", "--inertia-scale", "0.5:1.5", *SMALL]
    assert main([*argv, "--controller-period", "1e-4", "--out", str(out)]) == 0
    return out / "design.json"


def test_a_design_records_what_it_was_made_for(design_file: Path) -> None:
    made = json.loads(design_file.read_text())["designed_for"]
    assert made["robot"] == "dd3dof" and made["study"] == "design"
    random = made["uncertainty"]["uncertainty"]["random"]
    assert random["payload"]["low"] == 0.0 and random["payload"]["high"] == 1.0
    assert len(made["uncertainty_hash"]) == 16
    assert load_design(design_file).designed_for == made


def test_paper_with_a_plant_outside_the_design_is_refused(
    design_file: Path, tmp_path: Path
) -> None:
    proc = run_cli(
        "paper",
        "--gains",
        str(design_file),
        "--controller-period",
        "1e-4",
        "--quiet",
        "--out",
        str(tmp_path / "out"),
        cwd=tmp_path,
    )
    assert_one_line_error(proc, "design.json", "payload in 0..1", "payload = 3", "--force-gains")
    assert not (tmp_path / "out").exists()


def test_force_gains_takes_it_anyway(design_file: Path) -> None:
    argv = ["paper", "--gains", str(design_file), "--controller-period", "1e-4"]
    with pytest.raises(ForeignDesignError):
        experiment(build_parser().parse_args(argv))
    config = experiment(build_parser().parse_args([*argv, "--force-gains"]))
    assert config.smc == load_design(design_file).smc
    inside = experiment(build_parser().parse_args([*argv, "--payload", "0.5"]))
    assert inside.gains == load_design(design_file).velocity_gains


def test_a_design_for_another_robot_is_refused(design_file: Path, tmp_path: Path) -> None:
    data = json.loads(design_file.read_text())
    data["designed_for"]["robot"] = "ur5"
    other = tmp_path / "ur5_design.json"
    other.write_text(json.dumps(data))
    proc = run_cli(
        "paper",
        "--gains",
        str(other),
        "--controller-period",
        "1e-4",
        "--payload",
        "0.5",
        "--quiet",
        "--out",
        str(tmp_path / "out"),
        cwd=tmp_path,
    )
    assert_one_line_error(proc, "ur5_design.json", "robot 'ur5'", "not 'dd3dof'", "--force-gains")


def test_study_run_with_a_design_for_other_plants_is_refused(
    design_file: Path, tmp_path: Path
) -> None:
    study = tmp_path / "heavy.toml"
    study.write_text(
        '[study]\nname = "heavy"\n[settings]\nstep = 1e-4\nduration = 0.02\n'
        "controller_period = 1e-4\n[controllers.smc]\n[uncertainty.grid]\n"
        "payload = [0.0, 20.0]\n"
    )
    proc = run_cli(
        "study",
        "run",
        str(study),
        "--gains",
        str(design_file),
        "--executor",
        "serial",
        "--quiet",
        "--out",
        str(tmp_path / "out"),
        cwd=tmp_path,
    )
    assert_one_line_error(
        proc, "design.json", "payload in 0..1", "'heavy' has payload in 0..20", "--force-gains"
    )


def test_study_run_with_another_nominal_motor_is_refused(design_file: Path, tmp_path: Path) -> None:
    study = tmp_path / "motor.toml"
    study.write_text(
        '[study]\nname = "motor"\n[settings]\nstep = 1e-4\nduration = 0.02\n'
        "controller_period = 1e-4\n[motor]\nresistance = 2.5\n[controllers.smc]\n"
    )
    with pytest.raises(ForeignDesignError, match="another nominal motor"):
        check_design(load_design(design_file), design_file, robot="dd3dof", study=load_study(study))


def test_a_design_file_of_an_earlier_version_is_taken(design_file: Path, tmp_path: Path) -> None:
    data = json.loads(design_file.read_text())
    del data["designed_for"]
    old = tmp_path / "old.json"
    old.write_text(json.dumps(data))
    design = load_design(old)
    assert design.designed_for == {}
    check_design(design, old, robot="ur5", plant={"payload": 99.0})  # nothing to check


def test_a_log_of_another_robot_is_refused_by_viz(small_log: SimulationLog, tmp_path: Path) -> None:
    """The same number of joints but other names: the arm would be drawn wrong."""
    from smcvel_pin.viz.trajectory import log_trajectory

    text = PAPER_URDF.read_text()
    for k in (1, 2, 3):
        text = text.replace(f'"joint{k}"', f'"axis_{k}"')
    other = tmp_path / "other.urdf"
    other.write_text(text)
    with pytest.raises(ForeignFileError) as info:
        log_trajectory(small_log, robot=str(other))
    assert "joints joint1, joint2, joint3" in str(info.value) and "axis_1" in str(info.value)
    log = small_log.save(tmp_path / "run.npz")
    proc = run_cli(
        "viz", str(log), "--robot", str(other), "--html", str(tmp_path / "r.html"), cwd=tmp_path
    )
    assert_one_line_error(proc, "the log is of robot", "axis_1", "no --robot")
    assert not (tmp_path / "r.html").exists()
