"""The command line: the real subcommands on short trips, and its errors."""

from __future__ import annotations

import json

import pytest

from smcvel_pin import cli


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
            "--law",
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
    assert cli.main(["info", "--robot", "ur5"]) == 0
    assert "ur5: nq = 6" in capsys.readouterr().out
    assert cli.main(["info", "--robot", "xarm7"]) == 0  # what the true plant will get from its URDF
    out = capsys.readouterr().out
    assert "joint1 (RZ)" in out
    assert "URDF joint friction: viscous [N m s/rad] 10, 10, 5, 5, 5, 2, 2; Coulomb" in out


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


@pytest.mark.parametrize(
    ("argv", "text"),
    [
        (["paper", "--step", "-1e-5"], "argument --step: '-1e-5' is not allowed: it must be > 0"),
        (["paper", "--delta", "-2.5E+3"], "argument --delta: '-2.5E+3' is not allowed"),
        (["paper", "--payload", "-.5e-2"], "'-.5e-2' is not allowed: it must be >= 0"),
        (["design", "--controller-period", "-1e-4"], "'-1e-4' is not allowed: it must be > 0"),
        (["sweep", "step", "--values", "1e-5", "-1e-5"], "'-1e-5' is not allowed: it must be >="),
        (["study", "run", "x", "--timeout", "-1e3"], "'-1e3' is not allowed: it must be > 0"),
    ],
)
def test_cli_takes_negative_numbers_in_scientific_notation_as_values(argv, text, capsys) -> None:  # type: ignore[no-untyped-def]
    """argparse (< 3.14) takes -1e-5 for an option: the value's own message is wanted."""
    with pytest.raises(SystemExit) as info:
        cli.main(argv)
    assert info.value.code == 2
    err = capsys.readouterr().err
    assert text in err and "expected" not in err and len(err.strip().splitlines()) == 1


def test_a_mistyped_study_name_lists_the_shipped_studies(tmp_path, capsys) -> None:  # type: ignore[no-untyped-def]
    out = str(tmp_path / "c")
    assert cli.main(["compare", "--study", "studies/paper_robustnes.toml", "--out", out]) == 2
    err = capsys.readouterr().err.strip()
    assert "'studies/paper_robustnes.toml' does not exist" in err and "\n" not in err
    assert "did you mean paper_robustness?" in err and "shipped studies, by name: " in err
    assert cli.main(["design", "--study", "ur55", "--out", out, "--no-figure"]) == 2
    err = capsys.readouterr().err.strip()
    assert "'ur55' does not exist; did you mean ur5?" in err and "paper_robustness" in err
    assert not (tmp_path / "c").exists()


def test_cli_reports_library_errors(capsys) -> None:  # type: ignore[no-untyped-def]
    code = cli.main(["paper", "--controller-period", "2.5e-5", "--duration", "0.01", "--quiet"])
    assert code == 2
    assert "controller_period = 2.5e-05 s is not allowed" in capsys.readouterr().err
    assert cli.main(["info", "--robot", "talos"]) == 2


@pytest.mark.parametrize(
    "argv",
    [
        ["paper", "--backend", "native"],
        ["compare", "--backend", "python"],
        ["sweep", "delta", "--backend"],
        ["study", "run", "x", "--backend", "serial"],
        ["design", "--backend", "processes"],
    ],
)
def test_backend_is_refused_with_a_pointer(argv, capsys) -> None:  # type: ignore[no-untyped-def]
    """One word per idea: --loop steps a run, --executor places a study's runs."""
    with pytest.raises(SystemExit) as info:
        cli.main(argv)
    assert info.value.code == 2
    err = capsys.readouterr().err.strip()
    assert "\n" not in err and "Traceback" not in err
    assert "--backend is gone: the simulation loop is --loop" in err and "--executor" in err


def test_info_takes_the_robot_as_an_option(capsys) -> None:  # type: ignore[no-untyped-def]
    assert cli.main(["info", "ur5"]) == 2
    err = capsys.readouterr().err.strip()
    assert err == (
        "smcvel-pin: error: info takes the robot as --robot, as every command: "
        "smcvel-pin info --robot ur5"
    )
    assert cli.main(["info", "--robot", "dd3dof", "--locked-joints", "joint3"]) == 0
    assert "dd3dof: nq = 2" in capsys.readouterr().out


def test_every_robot_command_takes_locked_joints() -> None:
    parser = cli.build_parser()
    for argv in (["paper"], ["compare"], ["sweep", "delta"], ["design"], ["info"], ["viz", "x"]):
        args = parser.parse_args([*argv, "--robot", "ur5", "--locked-joints", "a, b"])
        assert args.locked_joints == ("a", "b") and args.robot == "ur5", argv


def test_paper_on_an_arm_with_its_gripper_locked(tmp_path, capsys) -> None:  # type: ignore[no-untyped-def]
    """SO-101 (example-robot-data) holds its jaw: the controllers see the 5-joint arm."""
    import json

    from smcvel_pin.model.robots import example_robot_data_dir

    urdf = example_robot_data_dir() / "so_arm_description" / "urdf" / "so101.urdf"
    out = tmp_path / "so101"
    argv = ["paper", "--robot", str(urdf), "--duration", "0.01", "--out", str(out)]
    flags = ["--no-figures", "--no-html", "--quiet", "--loop", "python"]
    assert cli.main([*argv, *flags, "--locked-joints", "gripper"]) == 0
    summary = json.loads((out / "summary.json").read_text())
    assert summary["settings"]["locked_joints"] == ["gripper"]
    assert summary["settings"]["loop"] == summary["smc"]["loop"] == "python"
    assert len(summary["smc"]["chattering_per_joint"]) == 5  # 6 joints, the gripper held
    capsys.readouterr()
    assert cli.main([*argv, *flags, "--locked-joints", "jaw"]) == 2
    assert "locked joints ['jaw'] not in the model" in capsys.readouterr().err
