"""Family 6 of the bad-input battery: the real ``smcvel-pin`` command answers a user's error
with one line, ``smcvel-pin: error: ...``, exit status 2 and no traceback, for every
subcommand, before any simulation (nothing on stdout: no table was printed)."""

from __future__ import annotations

import argparse
from pathlib import Path

import pytest
from badutil import assert_one_line_error, run_cli, sub, urdf_variant

from smcvel_pin import cli

QUICK = ("--duration", "0.01", "--quiet", "--no-html", "--no-figures")


@pytest.fixture
def a_file(tmp_path: Path) -> Path:
    path = tmp_path / "taken"
    path.write_text("x\n")
    return path


def test_paper_out_is_a_file(tmp_path: Path, a_file: Path) -> None:
    proc = run_cli("paper", "--out", str(a_file), *QUICK, cwd=tmp_path)
    assert_one_line_error(proc, "--out", "is a file, not a folder")


def test_paper_out_below_a_file(tmp_path: Path, a_file: Path) -> None:
    proc = run_cli("paper", "--out", str(a_file / "results"), *QUICK, cwd=tmp_path)
    assert_one_line_error(proc, "--out", "is a file, not a folder")


def test_paper_out_in_a_read_only_folder(tmp_path: Path) -> None:
    ro = tmp_path / "ro"
    ro.mkdir()
    ro.chmod(0o555)
    try:
        proc = run_cli("paper", "--out", str(ro / "paper"), *QUICK, cwd=tmp_path)
    finally:
        ro.chmod(0o755)
    assert_one_line_error(proc, "--out", "is read-only")
    assert list(ro.iterdir()) == []


def test_compare_and_design_out_is_a_file(tmp_path: Path, a_file: Path) -> None:
    proc = run_cli("compare", "--out", str(a_file), "--duration", "0.01", cwd=tmp_path)
    assert_one_line_error(proc, "--out", "is a file")
    proc = run_cli("design", "--out", str(a_file), cwd=tmp_path)
    assert_one_line_error(proc, "--out", "is a file")


def test_sweep_json_is_a_folder(tmp_path: Path) -> None:
    proc = run_cli("sweep", "delta", "--json", str(tmp_path), "--duration", "0.01", cwd=tmp_path)
    assert_one_line_error(proc, "--json", "is a folder, not a file name")


def test_viz_html_is_a_folder(tmp_path: Path) -> None:
    log = tmp_path / "run.npz"
    log.write_text("never read: the --html check comes first\n")
    proc = run_cli("viz", str(log), "--html", str(tmp_path), cwd=tmp_path)
    assert_one_line_error(proc, "--html", "is a folder, not a file name")


@pytest.mark.parametrize(
    ("content", "what"),
    [
        (b"PK\x03\x04 cut short", "truncated or corrupt"),
        (b"t,q\n0,1\n", "it is a text file, not an NPZ archive"),
        (b"", "it is empty (0 bytes)"),
    ],
)
def test_viz_of_a_file_that_is_not_a_log(tmp_path: Path, content: bytes, what: str) -> None:
    log = tmp_path / "run.npz"
    log.write_bytes(content)
    proc = run_cli("viz", str(log), "--html", str(tmp_path / "r.html"), cwd=tmp_path)
    assert_one_line_error(proc, "run.npz", what)
    assert "allow_pickle" not in proc.stderr


def test_info_of_a_floating_base(tmp_path: Path) -> None:
    floating = '<joint name="joint1" type="floating">'
    path = urdf_variant(
        tmp_path,
        "float",
        lambda s: s.replace('<joint name="joint1" type="revolute">', floating),
        whole=True,
    )
    proc = run_cli("info", "--robot", str(path), cwd=tmp_path)
    assert_one_line_error(proc, "joint 'joint1'", "floating base")


def test_paper_with_a_negative_mass(tmp_path: Path) -> None:
    path = urdf_variant(tmp_path, "neg", sub(r'mass value="[^"]*"', 'mass value="-5"'))
    proc = run_cli(
        "paper", "--robot", str(path), "--out", str(tmp_path / "o"), *QUICK, cwd=tmp_path
    )
    assert_one_line_error(proc, "link 'link3' has mass -5 kg")
    assert not (tmp_path / "o").exists()


@pytest.mark.parametrize(
    ("argv", "what"),
    [
        (["paper", "--step", "0"], "argument --step: '0' is not allowed: it must be > 0"),
        (["paper", "--seed", "1.5"], "argument --seed: '1.5' is not an integer"),
        (["sweep", "delta", "--jobs", "-5"], "argument --jobs: '-5' is not allowed: it must be"),
        (["study", "run", "x", "--workers", "0"], "argument --workers: '0' is not allowed"),
        (["design", "--payload", "a:b"], "argument --payload: 'a:b' is not a range"),
        (["paper", "--law", "book"], "argument --law: invalid choice: 'book'"),
        (["bogus"], "invalid choice: 'bogus'"),
        (
            ["paper", "--controller-period", "2.5e-5", "--duration", "0.01", "--quiet"],
            "controller_period = 2.5e-05 s is not allowed",
        ),
    ],
)
def test_options_out_of_range_name_the_option(tmp_path: Path, argv: list[str], what: str) -> None:
    proc = run_cli(*argv, cwd=tmp_path)
    line = assert_one_line_error(proc, what)
    assert not line.startswith("smcvel-pin paper: ") and "usage:" not in proc.stderr


def test_study_run_of_a_mistyped_shipped_study_names_the_shipped_ones(tmp_path: Path) -> None:
    folder = Path(__file__).parents[2] / "smcvel_pin" / "data" / "studies"
    shipped = sorted(p.stem for p in folder.glob("*.toml"))
    assert "paper_robustness" in shipped
    proc = run_cli("study", "run", "paper_robustnes", cwd=tmp_path)
    assert_one_line_error(
        proc,
        "study file 'paper_robustnes' does not exist; did you mean paper_robustness?",
        f"the shipped studies, by name: {', '.join(shipped)}; files in ",
    )
    assert list(tmp_path.iterdir()) == []


def test_an_os_error_is_one_line(monkeypatch, capsys) -> None:  # type: ignore[no-untyped-def]
    def refused(args: argparse.Namespace) -> int:
        raise PermissionError(13, "Permission denied", "/results/summary.json")

    monkeypatch.setattr(cli.tools, "cmd_info", refused)
    assert cli.main(["info"]) == 2
    err = capsys.readouterr().err
    assert err == "smcvel-pin: error: '/results/summary.json': Permission denied\n"


def test_ctrl_c_is_one_line(monkeypatch, capsys) -> None:  # type: ignore[no-untyped-def]
    def interrupted(args: argparse.Namespace) -> int:
        raise KeyboardInterrupt

    monkeypatch.setattr(cli.tools, "cmd_info", interrupted)
    assert cli.main(["info"]) == 130
    assert capsys.readouterr().err == "smcvel-pin: interrupted\n"


def test_a_reader_that_leaves_is_not_an_error(tmp_path: Path) -> None:
    """`smcvel-pin ... | head -1`: a pipe whose reader has gone is no error of the user's."""
    import os
    import subprocess

    from badutil import _command

    read, write = os.pipe()
    os.close(read)  # every write now fails with EPIPE, at once
    try:
        proc = subprocess.run(
            [*_command(), "info"], cwd=tmp_path, stdout=write, stderr=subprocess.PIPE, text=True
        )
    finally:
        os.close(write)
    assert proc.returncode == 0, proc.stderr
    assert proc.stderr == ""
