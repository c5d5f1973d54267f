"""Reading logs back: the NPZ and CSV files that :meth:`SimulationLog.save` writes, checked
so that a file that is not a log (empty, truncated, another program's, a text file named
``.npz``, a CSV with missing or extra columns...) gets one typed error naming the file and
what is wrong."""

from __future__ import annotations

import json
import zipfile
import zlib
from pathlib import Path
from typing import Any

import numpy as np

from ..exceptions import LogFormatError
from .log import FORMAT, LOG_FIELDS, SIGNAL_PREFIX, SimulationLog, csv_metadata_path


def read_log(path: str | Path) -> SimulationLog:
    """Read a log written by :meth:`SimulationLog.save`; see :meth:`SimulationLog.load`."""
    path = Path(path)
    name = str(path)
    if path.is_dir():
        raise LogFormatError(f"log file {name!r} is a folder, not a log file")
    if not path.is_file():
        raise LogFormatError(f"log file {name!r} does not exist")
    if path.suffix not in (".npz", ".csv"):
        raise LogFormatError(f"log file {name!r}: expected a .npz or .csv suffix")
    try:
        if path.stat().st_size == 0:
            raise _NotALog("it is empty (0 bytes)")
        return _load_npz(path) if path.suffix == ".npz" else _load_csv(path)
    except _NotALog as exc:
        raise LogFormatError(f"log file {name!r} could not be read: {exc}") from None
    except LogFormatError:
        raise
    except OSError as exc:
        raise LogFormatError(f"log file {name!r} could not be read: {exc.strerror or exc}") from exc


def _from(header: Any, arrays: dict[str, np.ndarray]) -> SimulationLog:
    """A log from a header (a JSON object) and arrays, both checked: the format tag,
    the keys and their types, every field present and the shapes in agreement."""
    if not isinstance(header, dict):
        raise _NotALog(f"its header is not a JSON object (it is a {type(header).__name__})")
    if header.get("format") != FORMAT:
        raise _NotALog(f"its format is {header.get('format')!r}, this version reads {FORMAT!r}")
    for key, kind, what in (
        ("joint_names", list, "a list of names"),
        ("robot_name", str, "a string"),
        ("signals", list, "a list of names"),
        ("metadata", dict, "a JSON object"),
    ):
        if key not in header:
            raise _NotALog(f"its header has no {key!r}")
        if not isinstance(header[key], kind):
            raise _NotALog(f"its header's {key!r} is not {what}: {header[key]!r}")
    names = header["joint_names"]
    if not all(isinstance(x, str) for x in names + header["signals"]):
        raise _NotALog("its header's 'joint_names' and 'signals' must be strings")
    expected = ["t", *LOG_FIELDS, *(SIGNAL_PREFIX + k for k in header["signals"])]
    missing = [k for k in expected if k not in arrays]
    if missing:
        raise _NotALog(f"it has no {', '.join(map(repr, missing[:4]))} array")
    t = arrays["t"]
    if t.ndim != 1:
        raise _NotALog(f"its times t have shape {t.shape}, expected (rows,)")
    K = t.shape[0]
    n = len(names) if names else int(np.shape(arrays["q"])[-1] if arrays["q"].ndim else 0)
    if n == 0:
        raise _NotALog("it has no joints (no joint names, no columns)")
    for key in expected[1:]:
        shape = arrays[key].shape
        if shape != (K, n):
            joints = f"{n} joints" + (" (the header names them)" if names else "")
            raise _NotALog(
                f"its arrays' shapes disagree: {key} has shape {shape}, expected ({K}, {n}) "
                f"for {K} rows of t and {joints}"
            )
    if K > 1 and not np.all(np.diff(t) > 0):
        k = int(np.flatnonzero(~(np.diff(t) > 0))[0])
        raise _NotALog(
            f"its times are not increasing: t[{k + 1}] = {t[k + 1]:g} after t[{k}] = {t[k]:g}"
        )
    return SimulationLog(
        t=t,
        **{f: arrays[f] for f in LOG_FIELDS},
        signals={k: arrays[SIGNAL_PREFIX + k] for k in header["signals"]},
        joint_names=tuple(names),
        robot_name=header["robot_name"],
        metadata=header["metadata"],
    )


def _load_npz(path: Path) -> SimulationLog:
    with open(path, "rb") as f:
        start = f.read(64)
    if not start.startswith((b"PK\x03\x04", b"PK\x05\x06")):
        raise _NotALog(_not_zip(start))
    try:
        z = np.load(path, allow_pickle=False)
    except (zipfile.BadZipFile, EOFError, ValueError, OSError) as exc:
        raise _NotALog(f"it is truncated or corrupt: not a readable zip archive ({exc})") from None
    with z:
        if "header" not in z.files:
            shown = ", ".join(z.files[:6]) + (", ..." if len(z.files) > 6 else "")
            raise _NotALog(
                "it is an NPZ archive but not a log written by smcvel-pin: it has no "
                f"'header' entry (its entries: {shown or 'none'})"
            )
        arrays = {k: _npz_entry(z, k) for k in z.files}
    raw = arrays.pop("header")
    if raw.ndim != 0 or raw.dtype.kind not in "US":
        raise _NotALog(f"its header is an array of shape {raw.shape}, not a JSON text")
    try:
        header = json.loads(str(raw))
    except json.JSONDecodeError as exc:
        raise _NotALog(f"its header is not JSON ({exc})") from None
    if isinstance(header, dict) and header.get("format") == "smcvel-pin log 1":
        # version 1 named the signals "signal__<name>" and listed them nowhere
        old = {k[len("signal__") :]: v for k, v in arrays.items() if k.startswith("signal__")}
        arrays.update({SIGNAL_PREFIX + k: v for k, v in old.items()})
        header = {**header, "format": FORMAT, "signals": list(old)}
    for key, arr in arrays.items():
        if arr.dtype.kind not in "fiu":
            raise _NotALog(f"its array {key!r} has dtype {arr.dtype}, not numbers")
    return _from(header, {k: np.asarray(v, dtype=np.float64) for k, v in arrays.items()})


def _load_csv(path: Path) -> SimulationLog:
    side = csv_metadata_path(path)
    try:
        with open(path, encoding="utf-8") as f:
            first = f.readline()
            body = f.read()
    except UnicodeDecodeError as exc:
        raise _NotALog(f"it is not a UTF-8 text file ({exc.reason} at byte {exc.start})") from None
    if first.startswith("# {"):
        raise _NotALog(
            "it is a CSV log of the older format (metadata on its first line), which "
            "this version does not read; save the run again"
        )
    if not side.is_file():
        raise _NotALog(f"its metadata file {str(side)!r} is missing (a CSV log is written with it)")
    try:
        header = json.loads(side.read_text(encoding="utf-8"))
    except (json.JSONDecodeError, UnicodeDecodeError) as exc:
        raise _NotALog(f"its metadata file {str(side)!r} is not JSON ({exc})") from None
    if not isinstance(header, dict):
        raise _NotALog(f"its metadata file {str(side)!r} does not hold a JSON object")
    for key in ("joint_names", "signals", "fields"):
        if not isinstance(header.get(key), list):
            raise _NotALog(f"its metadata file {str(side)!r} has no list {key!r}")
    cols = first.strip().split(",")
    named = [c[len("q_") :] for c in cols if c.startswith("q_") and not c.startswith("q_ref_")]
    seen = f" (the CSV's columns name joints {', '.join(named[:6])})" if named else ""
    nv = header.get("nv", 0)
    # a log without joint names (built in code) numbers its columns 0 .. nv-1
    joints = list(header["joint_names"]) or [str(j) for j in range(int(nv or 0))]
    if not joints:
        raise _NotALog(
            f"it has no joints: its metadata file {str(side)!r} names none ('joint_names' "
            f"is empty and no 'nv'){seen}; it is not this log's metadata file, or it was edited"
        )
    if not header["joint_names"] and named and named != joints:
        raise _NotALog(
            f"its metadata file {str(side)!r} has an empty 'joint_names' (so {nv} joints "
            f"numbered 0 .. {int(nv) - 1}){seen}; it is not this log's metadata file, or it "
            "was edited"
        )
    groups = [*header["fields"], *(SIGNAL_PREFIX + k for k in header["signals"])]
    expected = ["t", *(f"{g}_{j}" for g in groups for j in joints)]
    if cols != expected:
        raise _NotALog(_column_mismatch(cols, expected, side.name))
    table = _csv_table(body, cols)
    n = len(joints)
    arrays = {g: table[:, 1 + k * n : 1 + (k + 1) * n] for k, g in enumerate(groups)}
    arrays["t"] = table[:, 0]
    return _from(header, arrays)


class _NotALog(Exception):
    """Why a file is not a readable log (becomes a LogFormatError naming the file)."""


def _not_zip(start: bytes) -> str:
    """What a file that should be an NPZ archive is instead, from its first bytes."""
    if start.startswith(b"\x93NUMPY"):
        return "it is a single NumPy array (.npy), not an NPZ archive of a log"
    if start.startswith(b"\x80"):
        return "it is a Python pickle, not an NPZ archive (a log never holds pickled data)"
    try:
        text = start.decode("utf-8")
    except UnicodeDecodeError:
        return f"it is not an NPZ archive (a zip file): it starts with the bytes {start[:8]!r}"
    shown = text.strip().splitlines()[0][:40] if text.strip() else ""
    return f"it is a text file, not an NPZ archive (it starts with {shown!r})"


def _npz_entry(z: Any, key: str) -> np.ndarray:
    """One entry of an NPZ archive, its failures said plainly."""
    try:
        arr: np.ndarray = z[key]
    except ValueError as exc:
        if "pickle" in str(exc):
            raise _NotALog(
                f"its entry {key!r} holds Python objects, which a log never does"
            ) from None
        raise _NotALog(f"its entry {key!r} is not a NumPy array ({exc})") from None
    except (zipfile.BadZipFile, zlib.error, EOFError, OSError) as exc:
        raise _NotALog(
            f"it is truncated or corrupt: its entry {key!r} cannot be read ({exc})"
        ) from None
    return arr


def _column_mismatch(cols: list[str], expected: list[str], side: str) -> str:
    """How a CSV header line differs from the columns its side file describes."""
    missing = [c for c in expected if c not in cols]
    extra = [c for c in cols if c not in expected]

    def few(names: list[str]) -> str:
        return ", ".join(names[:4]) + (f" and {len(names) - 4} more" if len(names) > 4 else "")

    head = f"its columns are not those of {side}"
    if missing:
        return f"{head}: it lacks {few(missing)}"
    if extra:
        return f"{head}: it has {few(extra)} in addition"
    return f"{head}: they are in another order"


def _csv_table(body: str, cols: list[str]) -> np.ndarray:
    """The rows of a CSV log as a (K, len(cols)) array; a bad row is named by its line."""
    lines = body.splitlines()
    rows = []
    for i, line in enumerate(lines, start=2):
        if not line.strip():
            continue
        values = line.split(",")
        if len(values) != len(cols):
            raise _NotALog(f"line {i} has {len(values)} values, the header names {len(cols)}")
        try:
            rows.append([float(x) for x in values])
        except ValueError:
            k = next(k for k, x in enumerate(values) if not _is_float(x))
            raise _NotALog(
                f"line {i}, column {cols[k]!r}: {values[k].strip()!r} is not a number"
            ) from None
    return np.array(rows, dtype=np.float64).reshape(len(rows), len(cols))


def _is_float(text: str) -> bool:
    try:
        float(text)
    except ValueError:
        return False
    return True


__all__ = ["read_log"]
