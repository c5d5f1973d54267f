"""What a run leaves: its decimated log (NPZ and CSV files) and its result.

A :class:`SimulationLog` holds, at the log rate, the time ``t`` [s], the per-joint
fields of :data:`LOG_FIELDS` (described in :data:`FIELDS`) and the controller's internal
signals (the built-in controllers' are described in :data:`SIGNALS`). Files:

- ``run.npz``: one array per field, ``signal_<name>`` per controller signal, and a JSON
  ``header`` (joint names, robot, metadata).
- ``run.csv``: a plain table that ``pandas.read_csv`` and ``np.genfromtxt(names=True)``
  read as they are: the first line names the columns, ``t``, then ``<field>_<joint>``
  for each field and joint (``q_joint1``, ``v_ref_joint2``...), then
  ``signal_<name>_<joint>`` for the controller's signals (``signal_s_joint1``); one row
  per logged instant. The metadata (settings, controller, motor, what each column is)
  goes to the side file ``run.meta.json`` (:func:`csv_metadata_path`), which
  :meth:`SimulationLog.load` reads back with the table.

:meth:`SimulationLog.to_dataframe` gives the same table as ``pandas.read_csv``;
:meth:`SimulationLog.plot` and :meth:`SimulationResult.plot` draw any of them per joint.
"""

from __future__ import annotations

import json
import math
import zipfile
import zlib
from collections.abc import Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np

from .. import _validation as val
from .._io import atomic_open, check_output_file, write_json
from ..exceptions import LogFormatError, UnknownNameError
from .metrics import Metrics
from .settings import SimulationSettings

if TYPE_CHECKING:
    import pandas
    from matplotlib.figure import Figure

#: Per-joint arrays of a :class:`SimulationLog`, in file order.
LOG_FIELDS = (
    "q",
    "v",
    "q_ref",
    "v_ref",
    "error",
    "command",
    "voltage",
    "current",
    "torque",
)

#: What ``t`` and each field of :data:`LOG_FIELDS` is: (description, unit). ``command``
#: is in [N·m] for the torque and ideal drives, in [V] for the voltage drive.
FIELDS: dict[str, tuple[str, str]] = {
    "t": ("time", "s"),
    "q": ("joint position q", "rad"),
    "v": ("joint velocity q̇", "rad/s"),
    "q_ref": ("reference position q_d = q(0) + ψ_d", "rad"),
    "v_ref": ("reference velocity q̇_d", "rad/s"),
    "error": ("velocity error q̃̇ = q̇_d − q̇", "rad/s"),
    "command": ("the controller's output, held between control steps", "N·m or V"),
    "voltage": ("armature voltage V", "V"),
    "current": ("armature current i", "A"),
    "torque": ("joint torque from the motor (or the ideal drive)", "N·m"),
}

#: Derived per-joint quantities :meth:`SimulationLog.signal` also gives: (description, unit).
DERIVED: dict[str, tuple[str, str]] = {
    "position_error": ("position error q − q_d (the opposite of ξ)", "rad"),
}

#: The built-in controllers' signals (``log.signals``, ``signal_<name>`` in files), with
#: q̃̇ = q̇_d − q̇ and ξ = ψ_d − ψ: (description, unit). Which controller logs which is
#: in its docstring; SMC: xi, zeta, s, s1, v, du_sl, u_sl, a, tau; ID: xi, v, tau.
SIGNALS: dict[str, tuple[str, str]] = {
    "xi": ("ξ = ψ_d − ψ, the integral of the velocity error (= q_d − q)", "rad"),
    "zeta": ("ζ = ∫ξ, by the trapezoid rule at the control period", "rad·s"),
    "s": ("sliding variable s = q̃̇ + C ξ (eq. 35; bl-smc: q̃̇ + λ ξ)", "rad/s"),
    "s1": ("s1 = ξ + C ζ (eq. 41)", "rad"),
    "v": ("v = q̈_d + Kv q̃̇ + Ki ξ, the inverse-dynamics acceleration (eq. 5)", "rad/s²"),
    "du_sl": ("Δu_sl = [α + β|q̃̇| + γ|ξ|] φ(s), the switching term (eq. 47)", "rad/s²"),
    "u_sl": (
        "u_sl = −Ki s1 + Δu_sl (eq. 46; law 'reduced': Δu_sl; law 'theorem': "
        "C q̃̇ + (Kv C − Ki) ξ + Δu_sl)",
        "rad/s²",
    ),
    "a": ("the acceleration given to RNEA on the nominal model (SMC: v + u_sl)", "rad/s²"),
    "tau": ("the torque computed, τ = RNEA(q, q̇, a): the same as `command`", "N·m"),
    "sat": ("sat(s/Φ), the boundary-layer term of bl-smc", ""),
    "w": ("w, the integral term of super-twisting", "rad/s²"),
    "u_st": ("u_st = k1 |s|^½ sign(s) + w, the super-twisting term", "rad/s²"),
    "g": ("ĝ(q), gravity of the nominal model (PI + gravity)", "N·m"),
    "a_hat": ("q̈ by backward difference (TDE)", "rad/s²"),
    "n_hat": ("N̂, the time-delay estimate of the unknown dynamics", "N·m"),
}

#: Prefix of the controller's signals in files and in :meth:`SimulationLog.signal`.
SIGNAL_PREFIX = "signal_"
#: The format tag of the files (NPZ header, CSV side file).
FORMAT = "smcvel-pin log 2"


def csv_metadata_path(path: str | Path) -> Path:
    """The side file of a CSV log: ``run.csv`` → ``run.meta.json``."""
    return Path(path).with_suffix(".meta.json")


@val.known_keywords
@dataclass
class SimulationLog:
    """Decimated record of a run: arrays of shape (K,) for ``t``, (K, n) for the rest.

    Attributes:
        t: time [s].
        q, v: joint positions [rad] and velocities [rad/s].
        q_ref: the reference motion q(0) + ψ_d [rad]; v_ref: q̇_d [rad/s].
        error: q̃̇ = q̇_d − q̇ [rad/s].
        command: the controller's output, held [N·m or V].
        voltage: armature voltage [V]; current: armature current [A];
        torque: joint torque from the motors (or the ideal drive) [N·m].
        signals: the controller's internal signals by name, (K, n) each.
        joint_names, robot_name: what the columns are.
        metadata: settings and descriptions (JSON-friendly).
    """

    t: np.ndarray
    q: np.ndarray
    v: np.ndarray
    q_ref: np.ndarray
    v_ref: np.ndarray
    error: np.ndarray
    command: np.ndarray
    voltage: np.ndarray
    current: np.ndarray
    torque: np.ndarray
    signals: dict[str, np.ndarray] = field(default_factory=dict)
    joint_names: tuple[str, ...] = ()
    robot_name: str = ""
    metadata: dict[str, Any] = field(default_factory=dict)

    def __len__(self) -> int:
        return int(self.t.shape[0])

    def __repr__(self) -> str:
        span = f"{self.t[0]:.4g}..{self.t[-1]:.4g} s" if len(self) else "empty"
        names = ", ".join(self.signals)
        if len(names) > 80:
            names = names[:77] + "..."
        return (
            f"SimulationLog(robot={self.robot_name!r}, nv={self.nv}, rows={len(self)}, "
            f"t={span}, signals=[{names}])"
        )

    @property
    def nv(self) -> int:
        return int(self.q.shape[1])

    # ------------------------------------------------------------ by name
    def signal_names(self) -> list[str]:
        """The names :meth:`signal` knows: the fields, the derived quantities, then the
        controller's signals (``signal_<name>`` always, the bare name unless a field has
        it: the controller's ``v`` is ``signal_v``, ``v`` is q̇)."""
        own = [*LOG_FIELDS, *DERIVED]
        bare = [k for k in self.signals if k not in own]
        return [*own, *bare, *(SIGNAL_PREFIX + k for k in self.signals if k in own)]

    @staticmethod
    @val.known_keywords
    def signal_key(name: str) -> str:
        """The controller signal a name means: "s" for "signal_s" (and for "s")."""
        return name[len(SIGNAL_PREFIX) :] if name.startswith(SIGNAL_PREFIX) else name

    def signal(self, name: str) -> np.ndarray:
        """A per-joint quantity by name, shape (K, nv): a field of :data:`LOG_FIELDS`, a
        derived one of :data:`DERIVED` (``position_error`` = q − q_d) or a controller
        signal (``s``, or ``signal_s``).

        Raises:
            UnknownNameError: the log has no such quantity (the message lists them).
        """
        if not isinstance(name, str):
            raise val.InvalidInputError(f"a signal name must be a string, got {name!r}")
        if name in LOG_FIELDS:
            return np.asarray(getattr(self, name))
        if name == "position_error":
            return np.asarray(self.q) - np.asarray(self.q_ref)
        key = name[len(SIGNAL_PREFIX) :] if name.startswith(SIGNAL_PREFIX) else name
        if key in self.signals:
            return np.asarray(self.signals[key])
        raise UnknownNameError(
            f"unknown signal {name!r}; this log has: {', '.join(self.signal_names())}"
        )

    def unit(self, name: str) -> str:
        """The unit of :meth:`signal` ``(name)`` ("" when unknown, as for a user's signal)."""
        if name == "command":
            return "V" if self.metadata.get("drive") == "voltage" else "N·m"
        if name in FIELDS:
            return FIELDS[name][1]
        if name in DERIVED:
            return DERIVED[name][1]
        key = name[len(SIGNAL_PREFIX) :] if name.startswith(SIGNAL_PREFIX) else name
        return SIGNALS[key][1] if key in SIGNALS else ""

    @val.known_keywords
    def plot(
        self, signals: str | Sequence[str] = ("error",), *, title: str | None = None
    ) -> Figure:
        """A figure of the named quantities (see :meth:`signal`): one row per joint (its
        name on the y axis), one line per name, one column per unit. Returns a
        ``matplotlib.figure.Figure`` (shown by a notebook; ``fig.savefig(path)`` to save)."""
        from ..viz.plots import signals_figure

        return signals_figure(self, signals, title=title)

    # ------------------------------------------------------------------ files
    def _header(self) -> dict[str, Any]:
        return {
            "format": FORMAT,
            "joint_names": list(self.joint_names),
            "robot_name": self.robot_name,
            "nv": self.nv,
            "fields": list(LOG_FIELDS),
            "signals": list(self.signals),
            "metadata": self.metadata,
        }

    def save(self, path: str | Path) -> Path:
        """Write to ``.npz`` or ``.csv`` (by suffix), atomically."""
        path = Path(path)
        if path.suffix == ".npz":
            return self.save_npz(path)
        if path.suffix == ".csv":
            return self.save_csv(path)
        raise val.InvalidInputError(f"log file {str(path)!r}: use a .npz or .csv suffix")

    def save_npz(self, path: str | Path) -> Path:
        """Compressed NumPy archive with every array and the metadata (JSON ``header``)."""
        arrays: dict[str, Any] = {"t": self.t}
        arrays.update({name: getattr(self, name) for name in LOG_FIELDS})
        arrays.update({SIGNAL_PREFIX + k: v for k, v in self.signals.items()})
        arrays["header"] = np.array(json.dumps(self._header()))
        with atomic_open(path, "wb") as f:
            np.savez_compressed(f, **arrays)
        return Path(path)

    def _joint_labels(self) -> list[str]:
        return list(self.joint_names) or [str(j) for j in range(self.nv)]

    def columns(self) -> list[str]:
        """CSV column names: ``t``, ``<field>_<joint>`` per field and joint, then
        ``signal_<name>_<joint>`` per controller signal and joint."""
        groups = [*LOG_FIELDS, *(SIGNAL_PREFIX + k for k in self.signals)]
        return ["t", *(f"{g}_{j}" for g in groups for j in self._joint_labels())]

    def _table(self) -> np.ndarray:
        data = [np.reshape(self.t, (-1, 1))]
        data.extend(np.asarray(getattr(self, f)) for f in LOG_FIELDS)
        data.extend(np.asarray(v) for v in self.signals.values())
        return np.hstack(data)

    def to_dataframe(self) -> pandas.DataFrame:
        """The log as a ``pandas.DataFrame`` with the columns of the CSV file (:meth:`columns`):
        what ``pandas.read_csv`` gives for a file written by :meth:`save_csv`."""
        import pandas as pd

        return pd.DataFrame(self._table(), columns=self.columns())

    def save_csv(self, path: str | Path) -> Path:
        """A plain CSV table (one header line, one row per logged instant) and its side file
        :func:`csv_metadata_path` (metadata and what each column is), each atomically; both
        places are checked before either is written."""
        check_output_file(path, "log file")
        check_output_file(csv_metadata_path(path), "log metadata file")
        header = {
            "format": FORMAT,
            "table": Path(path).name,
            "columns": "t, then <field>_<joint> per field, then signal_<name>_<joint>",
            "descriptions": {
                **{k: f"{d} [{self.unit(k)}]" for k, (d, _) in FIELDS.items()},
                **{
                    SIGNAL_PREFIX + k: f"{SIGNALS[k][0]} [{SIGNALS[k][1] or '-'}]"
                    for k in self.signals
                    if k in SIGNALS
                },
            },
            **self._header(),
        }
        write_json(csv_metadata_path(path), header)
        table = self._table()
        with atomic_open(path, "w") as f:
            f.write(",".join(self.columns()) + "\n")
            np.savetxt(f, table, delimiter=",", fmt="%.17g")
        return Path(path)

    @classmethod
    @val.known_keywords
    def load(cls, path: str | Path) -> SimulationLog:
        """Read a log written by :meth:`save` (``.npz``, or ``.csv`` with its side file).

        Raises:
            LogFormatError: the file is missing, empty, truncated or corrupt, not a log
                (a text file named ``.npz``, another program's archive), or its header
                and arrays disagree; the message names the file and what is wrong.
        """
        return read_log(path)


@val.known_keywords
@dataclass
class SimulationResult:
    """What a run gives back.

    Attributes:
        log: the decimated log.
        metrics: figures accumulated at every step.
        settings: the settings used.
        wall_time: seconds of computer time the loop took.
        completed: False when the run stopped early (divergence).
        loop: the loop that ran, "native" (C++, :mod:`smcvel_pin.sim.native`), "hybrid"
            or "python" (the log's metadata key "loop"; logs saved before it said "backend").
    """

    log: SimulationLog
    metrics: Metrics
    settings: SimulationSettings
    wall_time: float
    completed: bool = True
    loop: str = "python"

    @property
    def real_time_factor(self) -> float:
        """Simulated seconds per second of computer time."""
        return self.metrics.duration / self.wall_time if self.wall_time > 0 else math.inf

    def __repr__(self) -> str:
        m = self.metrics
        controller = self.log.metadata.get("controller", {}).get("type", "?")
        loop = getattr(self, "loop", None)
        return (
            f"SimulationResult(robot={self.log.robot_name!r}, controller={controller!r}, "
            f"duration={m.duration:.4g} s, steps={m.steps}, L2={m.L2:.4g} rad/s, "
            f"max_abs_error={m.max_abs_error:.4g} rad/s, completed={self.completed}, "
            f"wall_time={self.wall_time:.3g} s"
            + ("" if loop is None else f", loop={loop!r}")
            + f", log={len(self.log)} rows)"
        )

    @val.known_keywords
    def plot(
        self, signals: str | Sequence[str] = ("error",), *, title: str | None = None
    ) -> Figure:
        """The log's figure of the named quantities, per joint: see :meth:`SimulationLog.plot`
        (``result.plot(signals=["error", "s"])``, ``result.plot("current")``)."""
        return self.log.plot(signals, title=title)


# ---------------------------------------------------------------------- reading logs back
# The NPZ and CSV files that SimulationLog.save writes, checked so that a file that is not a
# log (empty, truncated, another program's, a text file named .npz, a CSV with missing or
# extra columns...) gets one typed error naming the file and what is wrong.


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


__all__ = [
    "DERIVED",
    "FIELDS",
    "FORMAT",
    "LOG_FIELDS",
    "SIGNALS",
    "SIGNAL_PREFIX",
    "SimulationLog",
    "SimulationResult",
    "csv_metadata_path",
    "read_log",
]
