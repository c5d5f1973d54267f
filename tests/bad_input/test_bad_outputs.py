"""Family 1 of the bad-input battery: output places are checked before any work, and saving
keeps an existing file's mode, honours the umask and makes the rename durable."""

from __future__ import annotations

import os
import stat
from pathlib import Path

import numpy as np
import pytest

from smcvel_pin import PaperExperiment, RobotModel, SimulationLog, load_robot
from smcvel_pin._io import atomic_open, check_output_dir, check_output_file, write_json
from smcvel_pin.exceptions import OutputPathError
from smcvel_pin.experiments import write_outputs
from smcvel_pin.experiments.compare import write_comparison
from smcvel_pin.viz.html import export_html


@pytest.fixture
def read_only(tmp_path: Path):  # type: ignore[no-untyped-def]
    folder = tmp_path / "ro"
    folder.mkdir()
    folder.chmod(0o555)
    yield folder
    folder.chmod(0o755)


@pytest.fixture
def a_file(tmp_path: Path) -> Path:
    path = tmp_path / "taken.txt"
    path.write_text("not a folder\n")
    return path


def test_saving_a_log_onto_a_folder_is_refused(small_log: SimulationLog, tmp_path: Path) -> None:
    folder = tmp_path / "run.npz"
    folder.mkdir()
    with pytest.raises(OutputPathError, match=r"run\.npz' is a folder, not a file name"):
        small_log.save(folder)


def test_saving_below_a_file_is_refused(small_log: SimulationLog, a_file: Path) -> None:
    with pytest.raises(OutputPathError, match=r"taken\.txt' is a file, not a folder"):
        small_log.save(a_file / "run.csv")


def test_saving_into_a_read_only_folder_is_refused(
    small_log: SimulationLog, read_only: Path
) -> None:
    with pytest.raises(OutputPathError, match=r"ro' is read-only \(mode 0555\)"):
        small_log.save(read_only / "run.npz")
    assert list(read_only.iterdir()) == []


def test_write_outputs_checks_its_folder_first(a_file: Path) -> None:
    # no run is needed to be refused: the check comes before anything is written
    with pytest.raises(OutputPathError, match=r"output folder '.*taken\.txt' is a file"):
        write_outputs(PaperExperiment(), {}, a_file)


def test_write_comparison_checks_its_folder_first(read_only: Path) -> None:
    with pytest.raises(OutputPathError, match="is read-only"):
        write_comparison(PaperExperiment(), {}, read_only / "compare")


def test_an_html_replay_onto_a_folder_is_refused(arm: RobotModel, tmp_path: Path) -> None:
    t = np.array([0.0, 0.1])
    with pytest.raises(OutputPathError, match=r"HTML file '.*' is a folder, not a file name"):
        export_html(arm, t, np.zeros((2, 3)), path=tmp_path)


def test_a_name_too_long_is_refused_before_work(tmp_path: Path) -> None:
    long = tmp_path / ("x" * 300) / "out"
    with pytest.raises(OutputPathError, match="300 bytes long, the file system allows"):
        check_output_dir(long, "--out")
    with pytest.raises(OutputPathError, match="305 bytes long"):
        check_output_file(tmp_path / ("y" * 300 + ".json"), "--json")


def test_a_device_is_not_an_output_file() -> None:
    with pytest.raises(OutputPathError, match="'/dev/null' exists and is not a regular file"):
        check_output_file("/dev/null", "--json")


def test_the_checks_create_nothing(tmp_path: Path) -> None:
    check_output_dir(tmp_path / "a" / "b", "--out")
    check_output_file(tmp_path / "c" / "d.json", "--json")
    assert list(tmp_path.iterdir()) == []


def test_a_replaced_file_keeps_its_mode(tmp_path: Path) -> None:
    path = tmp_path / "summary.json"
    path.write_text("{}")
    path.chmod(0o600)
    write_json(path, {"a": 1})
    assert stat.S_IMODE(path.stat().st_mode) == 0o600
    path.chmod(0o664)
    write_json(path, {"a": 2})
    assert stat.S_IMODE(path.stat().st_mode) == 0o664


@pytest.mark.parametrize(("mask", "mode"), [(0o022, 0o644), (0o077, 0o600), (0o002, 0o664)])
def test_a_new_file_honours_the_umask(tmp_path: Path, mask: int, mode: int) -> None:
    old = os.umask(mask)
    try:
        path = write_json(tmp_path / f"new-{mask:o}.json", [])
    finally:
        os.umask(old)
    assert stat.S_IMODE(path.stat().st_mode) == mode


def test_the_folder_is_fsynced_after_the_rename(tmp_path: Path, monkeypatch) -> None:  # type: ignore[no-untyped-def]
    synced: list[bool] = []
    real = os.fsync

    def spy(fd: int) -> None:
        synced.append(stat.S_ISDIR(os.fstat(fd).st_mode))
        real(fd)

    monkeypatch.setattr(os, "fsync", spy)
    write_json(tmp_path / "x.json", 1)
    assert synced == [False, True]  # the file's data, then its folder's entry


def test_an_os_error_while_writing_names_the_file_and_leaves_nothing(tmp_path: Path) -> None:
    target = tmp_path / "run.bin"
    target.write_bytes(b"old")
    with pytest.raises(OutputPathError, match=r"run\.bin' could not be written: disk full"):
        with atomic_open(target, "wb", what="log file") as f:
            f.write(b"new")
            raise OSError("disk full")
    assert target.read_bytes() == b"old"
    assert [p.name for p in tmp_path.iterdir()] == ["run.bin"]
    assert issubclass(OutputPathError, OSError)


def test_a_csv_log_into_a_folder_leaves_no_side_file(tmp_path) -> None:  # type: ignore[no-untyped-def]
    from smcvel_pin import PaperReference, Plant, SimulationSettings
    from smcvel_pin import simulate as run
    from smcvel_pin.control import ConstantCommand
    from smcvel_pin.exceptions import OutputPathError

    arm = load_robot("paper")
    log = run(
        Plant(arm), ConstantCommand(3), PaperReference(), SimulationSettings(duration=1e-3)
    ).log
    (tmp_path / "run.csv").mkdir()
    with pytest.raises(OutputPathError, match="run.csv"):
        log.save(tmp_path / "run.csv")
    assert not (tmp_path / "run.meta.json").exists()
