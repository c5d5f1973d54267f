"""What a run leaves: its decimated log (NPZ and CSV files) and its result."""

from __future__ import annotations

import json
import math
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from .. import _validation as val
from .._io import atomic_open
from ..exceptions import LogFormatError
from .metrics import Metrics
from .settings import SimulationSettings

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

    @property
    def nv(self) -> int:
        return int(self.q.shape[1])

    # ------------------------------------------------------------------ files
    def save(self, path: str | Path) -> Path:
        """Write to ``.npz`` or ``.csv`` (by suffix), atomically."""
        path = Path(path)
        if path.suffix == ".npz":
            return self.save_npz(path)
        if path.suffix == ".csv":
            return self.save_csv(path)
        raise val.InvalidInputError(f"log file {str(path)!r}: use a .npz or .csv suffix")

    def save_npz(self, path: str | Path) -> Path:
        """Compressed NumPy archive with every array and the metadata (JSON)."""
        arrays: dict[str, Any] = {"t": self.t}
        arrays.update({name: getattr(self, name) for name in LOG_FIELDS})
        arrays.update({f"signal__{k}": v for k, v in self.signals.items()})
        header = {
            "format": "smcvel-pin log 1",
            "joint_names": list(self.joint_names),
            "robot_name": self.robot_name,
            "metadata": self.metadata,
        }
        arrays["header"] = np.array(json.dumps(header))
        with atomic_open(path, "wb") as f:
            np.savez_compressed(f, **arrays)
        return Path(path)

    def columns(self) -> list[str]:
        """CSV column names: ``t``, then ``<field>[<joint>]`` per joint."""
        names = list(self.joint_names) or [str(j) for j in range(self.nv)]
        cols = ["t"]
        for f in (*LOG_FIELDS, *(f"signal__{k}" for k in self.signals)):
            cols.extend(f"{f}[{j}]" for j in names)
        return cols

    def save_csv(self, path: str | Path) -> Path:
        """One row per logged instant; the first line (``# {...}``) holds the metadata."""
        data = [self.t[:, None]]
        data.extend(getattr(self, f) for f in LOG_FIELDS)
        data.extend(self.signals.values())
        table = np.hstack(data)
        header = {
            "format": "smcvel-pin log 1",
            "joint_names": list(self.joint_names),
            "robot_name": self.robot_name,
            "metadata": self.metadata,
        }

        def write(f: Any) -> None:
            f.write("# " + json.dumps(header) + "\n")
            f.write(",".join(self.columns()) + "\n")
            np.savetxt(f, table, delimiter=",", fmt="%.17g")

        with atomic_open(path, "w") as f:
            write(f)
        return Path(path)

    @classmethod
    def load(cls, path: str | Path) -> SimulationLog:
        """Read a log written by :meth:`save` (``.npz`` or ``.csv``)."""
        path = Path(path)
        if not path.is_file():
            raise LogFormatError(f"log file {str(path)!r} does not exist")
        try:
            if path.suffix == ".npz":
                return cls._load_npz(path)
            if path.suffix == ".csv":
                return cls._load_csv(path)
        except (KeyError, ValueError, json.JSONDecodeError, OSError) as exc:
            raise LogFormatError(f"log file {str(path)!r} could not be read: {exc}") from exc
        raise LogFormatError(f"log file {str(path)!r}: expected a .npz or .csv suffix")

    @classmethod
    def _load_npz(cls, path: Path) -> SimulationLog:
        with np.load(path, allow_pickle=False) as z:
            header = json.loads(str(z["header"]))
            signals = {k[len("signal__") :]: z[k] for k in z.files if k.startswith("signal__")}
            return cls(
                t=z["t"],
                **{f: z[f] for f in LOG_FIELDS},
                signals=signals,
                joint_names=tuple(header["joint_names"]),
                robot_name=header["robot_name"],
                metadata=header["metadata"],
            )

    @classmethod
    def _load_csv(cls, path: Path) -> SimulationLog:
        with open(path, encoding="utf-8") as f:
            first = f.readline()
            if not first.startswith("# "):
                raise ValueError("missing the '# {...}' header line")
            header = json.loads(first[2:])
            cols = f.readline().strip().split(",")
            table = np.loadtxt(f, delimiter=",", ndmin=2)
        n = len(header["joint_names"])
        if table.shape[1] != len(cols) or (len(cols) - 1) % n:
            raise ValueError(f"{table.shape[1]} columns for {len(cols)} names")
        groups = [cols[1 + k * n].split("[", 1)[0] for k in range((len(cols) - 1) // n)]
        arrays = {g: table[:, 1 + k * n : 1 + (k + 1) * n] for k, g in enumerate(groups)}
        signals = {g[len("signal__") :]: a for g, a in arrays.items() if g.startswith("signal__")}
        return cls(
            t=table[:, 0],
            **{f: arrays[f] for f in LOG_FIELDS},
            signals=signals,
            joint_names=tuple(header["joint_names"]),
            robot_name=header["robot_name"],
            metadata=header["metadata"],
        )


@dataclass
class SimulationResult:
    """What a run gives back.

    Attributes:
        log: the decimated log.
        metrics: figures accumulated at every step.
        settings: the settings used.
        wall_time: seconds of computer time the loop took.
        completed: False when the run stopped early (divergence).
    """

    log: SimulationLog
    metrics: Metrics
    settings: SimulationSettings
    wall_time: float
    completed: bool = True

    @property
    def real_time_factor(self) -> float:
        """Simulated seconds per second of computer time."""
        return self.metrics.duration / self.wall_time if self.wall_time > 0 else math.inf


__all__ = ["LOG_FIELDS", "SimulationLog", "SimulationResult"]
