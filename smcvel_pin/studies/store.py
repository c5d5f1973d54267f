"""A study's results on disk: a Parquet dataset of rows, its metadata, its CSV export.

Layout of an output folder::

    study.json          the study (normalized tables), its fingerprint, the plan, versions
                        (smcvel-pin, pinocchio, numpy...) and one entry per session
    rows/part-*.parquet one file per batch of finished rows (pyarrow), each written to a
                        temporary file and renamed: a part is whole or absent
    runs.csv            every row, sorted by run index (written at the end of a session)
    logs/run-*.npz      logs of the runs asked for

The schema is fixed (:func:`row_schema`: int64, string or float64 by column) and checked
against the parts already there; resuming reads back the run indices of the parts present
and skips them. Files whose name starts with "." (temporaries) are ignored. One session at
a time writes into a folder (a lock on ``.lock``).
"""

from __future__ import annotations

import datetime
import fcntl
import hashlib
import json
import os
import tempfile
from collections.abc import Sequence
from pathlib import Path
from typing import Any

import pyarrow as pa
import pyarrow.parquet as pq

from .. import _validation as val
from .._io import atomic_open, write_json
from ..exceptions import StudyError

ROWS_DIR = "rows"
META_FILE = "study.json"
CSV_FILE = "runs.csv"
LOGS_DIR = "logs"


def fingerprint(study_json: str) -> str:
    """A short hash identifying a study's definition: what its rows depend on, so not the
    simulation loop (``[settings] backend``: every loop gives the same rows, bit for bit),
    which a session may change (natively here, in Python where nothing is compiled)."""
    data = json.loads(study_json)
    data.get("settings", {}).pop("backend", None)
    return _hash(json.dumps(data, separators=(",", ":")))


def _hash(text: str) -> str:
    return hashlib.sha256(text.encode()).hexdigest()[:16]


def check_writable(out: str | Path) -> Path:
    """Create ``out`` if needed and check that files can be written in it."""
    out = Path(out)
    if out.exists() and not out.is_dir():
        raise StudyError(f"--out {str(out)!r} is a file, not a folder")
    try:
        (out / ROWS_DIR).mkdir(parents=True, exist_ok=True)
        fd, tmp = tempfile.mkstemp(prefix=".write-test.", dir=out / ROWS_DIR)
        os.close(fd)
        os.unlink(tmp)
    except OSError as exc:
        raise StudyError(f"--out {str(out)!r} cannot be written: {exc.strerror or exc}") from exc
    return out


class ResultStore:
    """The rows of one study in one folder; see the module docstring.

    Args:
        out: the output folder (created).
        study_json: the study's canonical JSON (it must match what the folder holds).
        columns: the row columns, in order (the schema's order).
    """

    def __init__(self, out: str | Path, study_json: str, columns: Sequence[str]) -> None:
        self.out = check_writable(out)
        self._lock = (self.out / ".lock").open("w")
        try:
            fcntl.flock(self._lock, fcntl.LOCK_EX | fcntl.LOCK_NB)
        except OSError as exc:
            self._lock.close()
            raise StudyError(
                f"another session is writing into --out {str(self.out)!r}; wait for it or give "
                "another folder"
            ) from exc
        try:
            self.rows_dir = self.out / ROWS_DIR
            self.columns = list(columns)
            self.fingerprint = fingerprint(study_json)
            self.schema = row_schema(self.columns)
            self._next_part = 0
            meta = self.out / META_FILE
            if meta.is_file():
                try:
                    old = json.loads(meta.read_text(encoding="utf-8"))
                except (OSError, json.JSONDecodeError) as exc:
                    raise StudyError(f"{meta} cannot be read: {exc}") from exc
                # a folder written before the loop left the fingerprint has the old hash
                if old.get("fingerprint") not in (self.fingerprint, _hash(study_json)):
                    changed = _differences(old.get("study", {}), json.loads(study_json))
                    raise StudyError(
                        f"--out {str(self.out)!r} holds the results of another study "
                        f"({old.get('study', {}).get('study', {}).get('name', '?')!r}, fingerprint "
                        f"{old.get('fingerprint')}; it differs in {changed}): its rows would "
                        "not be this study's; give another --out or remove it"
                    )
            parts = self.parts()
            if parts:
                schema = pq.read_schema(parts[0]).remove_metadata()
                if not schema.equals(self.schema):
                    raise StudyError(
                        f"{parts[0]} has columns {schema.names}, expected {self.columns}"
                    )
                self._next_part = max(int(p.stem.split("-")[1]) for p in parts) + 1
        except BaseException:
            self.close()
            raise

    def close(self) -> None:
        """Release the folder for other sessions."""
        if not self._lock.closed:
            fcntl.flock(self._lock, fcntl.LOCK_UN)
            self._lock.close()

    def parts(self) -> list[Path]:
        return sorted(p for p in self.rows_dir.glob("part-*.parquet") if not p.name.startswith("."))

    def finished(self) -> set[int]:
        """Run indices already saved."""
        done: set[int] = set()
        for part in self.parts():
            done.update(pq.read_table(part, columns=["run"]).column("run").to_pylist())
        return done

    def append(self, rows: Sequence[dict[str, Any]]) -> Path | None:
        """Write a batch of rows as one new part file (atomically)."""
        if not rows:
            return None
        data = {c: [r[c] for r in rows] for c in self.columns}
        table = pa.table(data, schema=self.schema)
        path = self.rows_dir / f"part-{self._next_part:06d}.parquet"
        self._next_part += 1
        with atomic_open(path, "wb") as f:
            pq.write_table(table, f)
        return path

    def write_metadata(self, meta: dict[str, Any]) -> Path:
        meta = {**meta, "fingerprint": self.fingerprint}
        return write_json(self.out / META_FILE, meta, strict=True)  # NaN overhead: null

    def read_metadata(self) -> dict[str, Any]:
        return read_metadata(self.out)

    def save_log(self, index: int, log: Any) -> Path:
        return Path(log.save_npz(self.out / LOGS_DIR / f"run-{index:06d}.npz"))


def _differences(old: Any, new: Any, where: str = "") -> str:
    """The keys of two studies' tables that differ, as ``[table] key`` (a few at most)."""
    found: list[str] = []

    def walk(a: Any, b: Any, path: list[str]) -> None:
        if isinstance(a, dict) and isinstance(b, dict) and len(path) < 2:
            for k in [*a, *(k for k in b if k not in a)]:
                walk(a.get(k), b.get(k), [*path, str(k)])
        elif a != b:
            found.append(f"[{path[0]}] {path[1]}" if len(path) > 1 else f"[{path[0]}]")

    walk(old, new, [])
    if not found:
        return "the order of its tables"
    return ", ".join(found[:4]) + (f" and {len(found) - 4} more" if len(found) > 4 else "")


def read_metadata(out: str | Path) -> dict[str, Any]:
    path = Path(out) / META_FILE
    if not path.is_file():
        raise StudyError(f"{str(out)!r} holds no study results (no {META_FILE})")
    try:
        data: dict[str, Any] = json.loads(path.read_text(encoding="utf-8"))
    except (OSError, json.JSONDecodeError) as exc:
        raise StudyError(f"{path} cannot be read: {exc}") from exc
    return data


@val.known_keywords
def read_rows(out: str | Path) -> Any:
    """Every row of a study's folder as a pandas DataFrame, sorted by run index (with no
    row yet: no rows, the study's columns)."""
    out = Path(out)
    meta = read_metadata(out)
    parts = sorted(p for p in (out / ROWS_DIR).glob("part-*.parquet"))
    if not parts:
        import pandas as pd

        return pd.DataFrame(columns=list(meta.get("columns", [])))
    table = pa.concat_tables(pq.read_table(p) for p in parts)
    df = table.to_pandas()
    return df.sort_values("run", kind="stable").drop_duplicates("run").reset_index(drop=True)


def export_csv(out: str | Path) -> Path:
    """Write ``runs.csv`` (every row, by run index) atomically; ``pandas.read_csv`` reads it."""
    df = read_rows(out)
    path = Path(out) / CSV_FILE
    with atomic_open(path, "w") as f:
        df.to_csv(f, index=False)
    return path


def session_entry(**fields: Any) -> dict[str, Any]:
    now = datetime.datetime.now(datetime.timezone.utc).isoformat(timespec="seconds")
    return {**fields, "ended": now}  # "finished" is the count of finished runs


#: Integer and text columns of a row; every other column is float64.
INT_COLUMNS = ("run", "plant", "point", "draw", "seed", "diverged_joint")
TEXT_COLUMNS = ("controller", "status", "diverged_quantity", "message", "worker")


def row_schema(columns: Sequence[str]) -> pa.Schema:
    """The Parquet schema of a study's rows (int64, string or float64 by column)."""

    def kind(name: str) -> pa.DataType:
        if name in INT_COLUMNS:
            return pa.int64()
        return pa.string() if name in TEXT_COLUMNS else pa.float64()

    return pa.schema([(c, kind(c)) for c in columns])


__all__ = [
    "CSV_FILE",
    "LOGS_DIR",
    "META_FILE",
    "ROWS_DIR",
    "ResultStore",
    "check_writable",
    "export_csv",
    "fingerprint",
    "read_metadata",
    "read_rows",
    "row_schema",
]
