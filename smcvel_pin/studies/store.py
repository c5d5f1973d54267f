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

Each part carries the study's fingerprint in its Parquet schema metadata
(``smcvel_pin.fingerprint``); a folder whose ``study.json`` says ``"parts_fingerprinted":
true`` (every folder this version creates) accepts only parts with its own fingerprint: a
part of another study dropped into ``rows/`` is refused with its name and both fingerprints.
A part that cannot be read (truncated, not Parquet) is moved to ``rows/damaged/`` with a
:class:`DamagedFileWarning` naming it and what is wrong; its runs are run again.
"""

from __future__ import annotations

import datetime
import fcntl
import hashlib
import json
import os
import tempfile
import warnings
from collections.abc import Sequence
from pathlib import Path
from typing import Any

import pyarrow as pa
import pyarrow.parquet as pq

from .. import _validation as val
from .._io import atomic_open, write_json
from ..exceptions import (
    DamagedFileWarning,
    DamagedStudyFileError,
    ForeignPartError,
    StudyError,
)

ROWS_DIR = "rows"
#: Where a resume moves the parts it cannot read (below ``rows/``).
DAMAGED_DIR = "damaged"
#: The key of a part's fingerprint in its Parquet schema metadata.
PART_KEY = b"smcvel_pin.fingerprint"
META_FILE = "study.json"
CSV_FILE = "runs.csv"
LOGS_DIR = "logs"


def fingerprint(study_json: str) -> str:
    """A short hash identifying a study's definition: what its rows depend on, so not the
    simulation loop (``[settings] loop``, ``backend`` in older results: every loop gives
    the same rows, bit for bit), which a session may change."""
    data = json.loads(study_json)
    for key in ("loop", "backend"):
        data.get("settings", {}).pop(key, None)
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
            #: every part must carry this fingerprint (folders made before parts had one
            #: accept unmarked parts)
            self._strict = True
            if meta.is_file():
                try:
                    old = json.loads(meta.read_text(encoding="utf-8"))
                except (OSError, UnicodeDecodeError, json.JSONDecodeError) as exc:
                    raise DamagedStudyFileError(
                        f"{meta} is damaged ({exc}): the folder's study cannot be told; "
                        "restore the file, or give another --out"
                    ) from exc
                if not isinstance(old, dict):
                    raise DamagedStudyFileError(
                        f"{meta} does not hold a JSON object: it is damaged"
                    )
                # a folder written before the loop left the fingerprint has the old hash
                if old.get("fingerprint") not in (self.fingerprint, _hash(study_json)):
                    changed = _differences(old.get("study", {}), json.loads(study_json))
                    raise StudyError(
                        f"--out {str(self.out)!r} holds the results of another study "
                        f"({old.get('study', {}).get('study', {}).get('name', '?')!r}, fingerprint "
                        f"{old.get('fingerprint')}; it differs in {changed}): its rows would "
                        "not be this study's; give another --out or remove it"
                    )
                self._strict = bool(old.get("parts_fingerprinted", False))
            numbers = [_part_number(p) for p in self.parts()]
            self._check_parts()
            if not self.parts():  # nothing unmarked to accept: from now on, marked parts only
                self._strict = True
            self._next_part = max(numbers, default=-1) + 1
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

    def _check_parts(self) -> None:
        """Every part is this study's (fingerprint, columns); a part that cannot be read is
        set aside (:meth:`set_aside`). Temporary files of saves killed midway are removed
        (the folder's lock is held: no other session is writing)."""
        for leftover in self.rows_dir.glob(".part-*.tmp"):
            leftover.unlink(missing_ok=True)
        for part in self.parts():
            try:
                schema = pq.read_schema(part)
            except (pa.ArrowException, OSError) as exc:
                self.set_aside(part, exc)
                continue
            mark = (schema.metadata or {}).get(PART_KEY)
            if (mark is None and self._strict) or mark not in (None, self.fingerprint.encode()):
                whose = "no fingerprint" if mark is None else f"fingerprint {mark.decode()!r}"
                raise ForeignPartError(
                    f"{part} is not a part of this study: it has {whose}, this study's is "
                    f"{self.fingerprint!r} (a file of another study or folder?); move it out "
                    f"of {self.rows_dir}/ and run again"
                )
            plain = schema.remove_metadata()
            if not plain.equals(self.schema):
                raise ForeignPartError(
                    f"{part} has columns {plain.names}, expected {self.columns}; move it out "
                    f"of {self.rows_dir}/ and run again"
                )

    def set_aside(self, part: Path, error: BaseException) -> Path:
        """Move a part that cannot be read to ``rows/damaged/`` with a warning naming it
        and what is wrong; its runs count as not run."""
        folder = self.rows_dir / DAMAGED_DIR
        folder.mkdir(exist_ok=True)
        target = folder / part.name
        k = 1
        while target.exists():
            target, k = folder / f"{part.stem}.{k}{part.suffix}", k + 1
        os.replace(part, target)
        reason = " ".join(str(error).split()) or type(error).__name__
        warnings.warn(
            f"{part} is damaged ({reason}): moved to {target}; its runs will be run again",
            DamagedFileWarning,
            stacklevel=2,
        )
        return target

    def finished(self) -> set[int]:
        """Run indices already saved (a part that cannot be read is set aside)."""
        done: set[int] = set()
        for part in self.parts():
            try:
                runs = pq.read_table(part, columns=["run"]).column("run").to_pylist()
            except (pa.ArrowException, OSError) as exc:
                self.set_aside(part, exc)
                continue
            done.update(runs)
        return done

    def append(self, rows: Sequence[dict[str, Any]]) -> Path | None:
        """Write a batch of rows as one new part file (atomically)."""
        if not rows:
            return None
        data = {c: [r[c] for r in rows] for c in self.columns}
        schema = self.schema.with_metadata({PART_KEY: self.fingerprint.encode()})
        table = pa.table(data, schema=schema)
        path = self.rows_dir / f"part-{self._next_part:06d}.parquet"
        self._next_part += 1
        with atomic_open(path, "wb") as f:
            pq.write_table(table, f)
        return path

    def write_metadata(self, meta: dict[str, Any]) -> Path:
        meta = {**meta, "fingerprint": self.fingerprint, "parts_fingerprinted": self._strict}
        return write_json(self.out / META_FILE, meta, strict=True)  # NaN overhead: null

    def read_metadata(self) -> dict[str, Any]:
        return read_metadata(self.out)

    def save_log(self, index: int, log: Any) -> Path:
        return Path(log.save_npz(self.out / LOGS_DIR / f"run-{index:06d}.npz"))


def _part_number(part: Path) -> int:
    """N of ``part-N.parquet`` (-1 for a name with no number)."""
    try:
        return int(part.stem.split("-", 1)[1])
    except (IndexError, ValueError):
        return -1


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
    parts = sorted(p for p in (out / ROWS_DIR).glob("part-*.parquet") if not p.name.startswith("."))
    if not parts:
        import pandas as pd

        return pd.DataFrame(columns=list(meta.get("columns", [])))
    table = pa.concat_tables(_read_part(p) for p in parts)
    df = table.to_pandas()
    return df.sort_values("run", kind="stable").drop_duplicates("run").reset_index(drop=True)


def _read_part(part: Path) -> pa.Table:
    try:
        table = pq.read_table(part)
    except (pa.ArrowException, OSError) as exc:
        reason = " ".join(str(exc).split())
        raise DamagedStudyFileError(
            f"{part} is damaged ({reason}); run the study again (smcvel-pin study run) to set "
            "it aside and run its runs again"
        ) from exc
    return table.replace_schema_metadata(None)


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
    "DAMAGED_DIR",
    "DamagedStudyFileError",
    "ForeignPartError",
    "ResultStore",
    "check_writable",
    "export_csv",
    "fingerprint",
    "read_metadata",
    "read_rows",
    "row_schema",
]
