"""Family 2 of the bad-input battery: files that are not logs give one LogFormatError that
names the file and what is wrong (and never suggests ``allow_pickle``)."""

from __future__ import annotations

import json
import pickle
import shutil
from collections.abc import Callable
from pathlib import Path

import numpy as np
import pytest

from smcvel_pin import SimulationLog
from smcvel_pin.exceptions import LogFormatError
from smcvel_pin.sim.log import csv_metadata_path
from smcvel_pin.viz.trajectory import log_trajectory


def _npz(log: SimulationLog, folder: Path) -> dict[str, np.ndarray]:
    path = log.save(folder / "good.npz")
    with np.load(path) as z:
        return dict(z)


def _edit_npz(edit: Callable[[dict[str, np.ndarray]], None]) -> Callable[..., Path]:
    def make(log: SimulationLog, folder: Path) -> Path:
        arrays = _npz(log, folder)
        edit(arrays)
        path = folder / "bad.npz"
        np.savez(path, **arrays)  # type: ignore[arg-type]
        return path

    return make


def _bytes(make: Callable[[bytes], bytes]) -> Callable[..., Path]:
    def write(log: SimulationLog, folder: Path) -> Path:
        raw = log.save(folder / "good.npz").read_bytes()
        path = folder / "bad.npz"
        path.write_bytes(make(raw))
        return path

    return write


def _corrupt(raw: bytes) -> bytes:
    b = bytearray(raw)
    k = len(b) // 3
    b[k : k + 8] = bytes(x ^ 0xFF for x in b[k : k + 8])
    return bytes(b)


def _other_program(log: SimulationLog, folder: Path) -> Path:
    path = folder / "bad.npz"
    np.savez(path, a=np.zeros(3), b=np.ones(2))
    return path


def _npy(log: SimulationLog, folder: Path) -> Path:
    np.save(folder / "arr.npy", np.zeros(3))
    return (folder / "arr.npy").rename(folder / "bad.npz")


def _set(key: str, value: object) -> Callable[[dict[str, np.ndarray]], None]:
    return lambda a: a.__setitem__(key, value)  # type: ignore[func-returns-value]


NPZ_CASES = {
    "truncated": (_bytes(lambda r: r[: len(r) // 2]), "truncated or corrupt"),
    "cut short at the end": (_bytes(lambda r: r[:-30]), "truncated or corrupt"),
    "corrupt bytes": (_bytes(_corrupt), "corrupt"),
    "empty": (_bytes(lambda r: b""), "it is empty (0 bytes)"),
    "a text file": (_bytes(lambda r: b"q,v\n1,2\n"), "is a text file, not an NPZ archive"),
    "a pickle": (_bytes(lambda r: pickle.dumps({"q": 1})), "a Python pickle, not an NPZ"),
    "a single .npy": (_npy, "a single NumPy array (.npy)"),
    "another program's": (_other_program, "no 'header' entry (its entries: a, b)"),
    "header a JSON list": (
        _edit_npz(_set("header", np.array(json.dumps([1, 2])))),
        "its header is not a JSON object (it is a list)",
    ),
    "header not JSON": (_edit_npz(_set("header", np.array("{not json"))), "header is not JSON"),
    "header an array": (_edit_npz(_set("header", np.zeros(3))), "header is an array of shape"),
    "a row missing": (
        _edit_npz(lambda a: a.__setitem__("q", a["q"][:-1])),
        "shapes disagree: q has shape (10, 3), expected (11, 3)",
    ),
    "a joint missing": (
        _edit_npz(lambda a: a.__setitem__("v", a["v"][:, :2])),
        "v has shape (11, 2), expected (11, 3)",
    ),
    "a field missing": (_edit_npz(lambda a: a.pop("torque")), "it has no 'torque' array"),
    "objects inside": (
        _edit_npz(_set("q", np.array([{"q": 1}], dtype=object))),
        "its entry 'q' holds Python objects",
    ),
    "text values": (_edit_npz(_set("current", np.array(["a"] * 3))), "'current' has dtype <U1"),
    "times not increasing": (
        _edit_npz(lambda a: a.__setitem__("t", a["t"][::-1].copy())),
        "its times are not increasing",
    ),
}


@pytest.mark.parametrize("case", list(NPZ_CASES))
def test_an_npz_that_is_not_a_log(small_log: SimulationLog, tmp_path: Path, case: str) -> None:
    make, what = NPZ_CASES[case]
    path = make(small_log, tmp_path)
    with pytest.raises(LogFormatError) as info:
        SimulationLog.load(path)
    message = str(info.value)
    assert message.startswith(f"log file {str(path)!r} could not be read: "), message
    assert what in message
    assert "allow_pickle" not in message and "\n" not in message


def _csv(log: SimulationLog, folder: Path) -> tuple[Path, list[str]]:
    path = log.save(folder / "good.csv")
    return path, path.read_text().splitlines()


def _write_csv(folder: Path, good: Path, lines: list[str]) -> Path:
    bad = folder / "bad.csv"
    bad.write_text("\n".join(lines) + "\n")
    shutil.copy(csv_metadata_path(good), csv_metadata_path(bad))
    return bad


def _drop_last_column(lines: list[str]) -> list[str]:
    return [",".join(line.split(",")[:-1]) for line in lines]


def _add_column(lines: list[str]) -> list[str]:
    return [lines[0] + ",extra", *(line + ",0" for line in lines[1:])]


def _ragged(lines: list[str]) -> list[str]:
    return [*lines[:3], ",".join(lines[3].split(",")[:-1]), *lines[4:]]


def _not_a_number(lines: list[str]) -> list[str]:
    values = lines[3].split(",")
    values[1] = "abc"
    return [*lines[:3], ",".join(values), *lines[4:]]


CSV_CASES = {
    "a column missing": (_drop_last_column, "its columns are not those of bad.meta.json: it lacks"),
    "an extra column": (_add_column, "it has extra in addition"),
    "a short row": (_ragged, "line 4 has"),
    "a value not a number": (_not_a_number, "line 4, column 'q_joint1': 'abc' is not a number"),
}


@pytest.mark.parametrize("case", list(CSV_CASES))
def test_a_csv_that_does_not_match_its_metadata(
    small_log: SimulationLog, tmp_path: Path, case: str
) -> None:
    good, lines = _csv(small_log, tmp_path)
    edit, what = CSV_CASES[case]
    bad = _write_csv(tmp_path, good, edit(lines))
    with pytest.raises(LogFormatError, match="bad.csv' could not be read") as info:
        SimulationLog.load(bad)
    assert what in str(info.value)


def test_a_csv_without_joints(small_log: SimulationLog, tmp_path: Path) -> None:
    good, _ = _csv(small_log, tmp_path)
    meta = json.loads(csv_metadata_path(good).read_text())
    meta.update(joint_names=[], nv=0)
    bad = tmp_path / "none.csv"
    bad.write_text("t\n0\n")
    csv_metadata_path(bad).write_text(json.dumps(meta))
    with pytest.raises(LogFormatError, match=r"none\.csv' could not be read: it has no joints"):
        SimulationLog.load(bad)


def test_a_csv_without_its_metadata_or_binary(small_log: SimulationLog, tmp_path: Path) -> None:
    good, _ = _csv(small_log, tmp_path)
    alone = tmp_path / "alone.csv"
    shutil.copy(good, alone)
    with pytest.raises(LogFormatError, match=r"its metadata file '.*alone\.meta\.json' is missing"):
        SimulationLog.load(alone)
    binary = tmp_path / "binary.csv"
    binary.write_bytes(b"\xff\xfe\x00garbage")
    shutil.copy(csv_metadata_path(good), csv_metadata_path(binary))
    with pytest.raises(LogFormatError, match=r"binary\.csv' .* not a UTF-8 text file"):
        SimulationLog.load(binary)


def test_a_folder_a_missing_file_and_another_suffix(tmp_path: Path) -> None:
    with pytest.raises(LogFormatError, match="is a folder, not a log file"):
        SimulationLog.load(tmp_path)
    with pytest.raises(LogFormatError, match=r"gone\.npz' does not exist"):
        SimulationLog.load(tmp_path / "gone.npz")
    (tmp_path / "run.txt").write_text("x")
    with pytest.raises(LogFormatError, match="expected a .npz or .csv suffix"):
        SimulationLog.load(tmp_path / "run.txt")


def test_the_viewer_reads_a_path_with_the_same_errors(tmp_path: Path) -> None:
    bad = tmp_path / "text.npz"
    bad.write_text("hello\n")
    with pytest.raises(LogFormatError, match=r"text\.npz' could not be read: it is a text file"):
        log_trajectory(bad)
