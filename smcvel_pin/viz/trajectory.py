"""A trajectory to draw: its checks, its resampling to frames, and a log's arm and
samples (shared by the offline replay, :mod:`smcvel_pin.viz.html`, and the live viewer).

Units: times in [s], joint angles in [rad] (or [m] for prismatic joints).
"""

from __future__ import annotations

import math
import os
from pathlib import Path
from typing import Any

import numpy as np

from .. import _validation as val
from ..exceptions import DimensionError, ForeignFileError, InvalidInputError, SmcvelError
from ..model.robot import RobotModel
from ..model.robots import load_robot


def _samples(x: Any, name: str, rows: int | None, cols: int | None) -> np.ndarray:
    """x as a finite float64 array: times (rows None) or (rows, cols) joint positions."""
    try:
        arr = np.array(x, dtype=np.float64)
    except (TypeError, ValueError) as exc:
        what = "a vector of times in s" if rows is None else "an array of joint positions"
        raise InvalidInputError(f"{name} must be {what}, got {x!r}") from exc
    if rows is None and arr.ndim != 1:
        raise DimensionError(f"{name} must be a 1-D vector, got an array of shape {arr.shape}")
    if rows is None and arr.size == 0:
        raise DimensionError(f"{name} is empty: a trajectory needs at least one sample")
    if rows is not None:
        arr = arr.reshape(1, -1) if arr.ndim == 1 and rows == 1 else arr
        if arr.ndim != 2:
            raise DimensionError(f"{name} must be a 2-D array (K, nq), got shape {arr.shape}")
        if arr.shape[0] != rows:
            raise DimensionError(f"{name} has {arr.shape[0]} rows but t has {rows} samples")
        if arr.shape[1] != cols:
            raise DimensionError(f"{name} has {arr.shape[1]} columns, the model has nq = {cols}")
    bad = np.argwhere(~np.isfinite(arr))
    if bad.size:
        at = ", ".join(str(i) for i in bad[0])
        raise InvalidInputError(f"{name}[{at}] = {arr[tuple(bad[0])]} is not finite")
    return arr


def check_trajectory(
    robot: RobotModel, t: Any, q: Any, q_ref: Any = None
) -> tuple[np.ndarray, np.ndarray, np.ndarray | None]:
    """Checked float64 copies of t (K,) [s], q and q_ref (K, nq); errors name the bad value."""
    if not isinstance(robot, RobotModel):
        raise InvalidInputError(f"robot must be a RobotModel, got {type(robot).__name__}")
    times = _samples(t, "t", None, None)
    for k in np.flatnonzero(np.diff(times) <= 0.0)[:1] + 1:
        raise InvalidInputError(
            f"t must be strictly increasing: t[{k}] = {times[k]} s is not greater than "
            f"t[{k - 1}] = {times[k - 1]} s"
        )
    qs = _samples(q, "q", times.size, robot.nq)
    return times, qs, None if q_ref is None else _samples(q_ref, "q_ref", times.size, robot.nq)


def _positive(value: Any, name: str, unit: str = "") -> float:
    return val.scalar(value, name, minimum=0.0, strict=True, unit=unit)


def resample(
    t: np.ndarray, q: np.ndarray, fps: float, q_ref: np.ndarray | None = None
) -> tuple[np.ndarray, np.ndarray, np.ndarray | None]:
    """Linear resampling at ``fps`` [frames/s]: frames at t[0] + k / fps, and t[-1] when the
    duration is not a whole number of periods (4 s at 30 fps: 121 frames)."""
    if t.size == 1:
        return t, q, q_ref
    frames = t[0] + np.arange(math.floor((t[-1] - t[0]) * fps + 1e-9) + 1) / fps
    if frames[-1] < t[-1] - 1e-9 * max(1.0, abs(t[-1])):
        frames = np.append(frames, t[-1])
    frames[-1] = min(frames[-1], t[-1])

    def interp(x: np.ndarray | None) -> np.ndarray | None:
        return None if x is None else np.column_stack([np.interp(frames, t, c) for c in x.T])

    return frames, interp(q), interp(q_ref)  # type: ignore[return-value]


def _logged_robot(log: Any, name: str) -> RobotModel:
    """The arm a log was simulated on: from the URDF its metadata names (the file as it is
    now), else by its robot name."""
    source = (getattr(log, "metadata", None) or {}).get("robot")
    if isinstance(source, dict) and Path(str(source.get("urdf", ""))).is_file():
        return RobotModel.from_source(source)
    try:
        return load_robot(name)
    except SmcvelError as exc:
        where = f" (its URDF {source['urdf']!r} is gone)" if isinstance(source, dict) else ""
        raise type(exc)(
            f"{exc}: the log is of robot {name!r}{where}; pass the robot "
            "(robot=... or --robot PATH.urdf)"
        ) from exc


def log_trajectory(
    log: Any, robot: RobotModel | str | Path | None = None
) -> tuple[RobotModel, np.ndarray, np.ndarray, np.ndarray | None]:
    """(robot, t, q, q_ref) of a ``SimulationLog`` (or any object with t, q, and optionally
    q_ref and robot_name). ``robot``: a RobotModel, a name or .urdf path for ``load_robot``,
    or None: the log's robot_name ("dd3dof" when it names none). A path is read with
    ``SimulationLog.load`` (a file that is not a log raises LogFormatError)."""
    if isinstance(log, str | os.PathLike):
        from ..sim.log import SimulationLog

        log = SimulationLog.load(Path(log))
    t, q, q_ref = (getattr(log, name, None) for name in ("t", "q", "q_ref"))
    if t is None or q is None:
        raise InvalidInputError(
            f"log {type(log).__name__} has no {'t' if t is None else 'q'}: a log needs t (K,) "
            "and q (K, n), optionally q_ref (K, n) and robot_name"
        )
    logged = str(getattr(log, "robot_name", "") or "dd3dof")
    if robot is None:
        robot = _logged_robot(log, logged)
    elif not isinstance(robot, RobotModel):
        robot = load_robot(robot)
    if np.ndim(q) == 2 and np.shape(q)[1] != robot.nq:
        raise DimensionError(
            f"the log's q has {np.shape(q)[1]} columns, robot {robot.name!r} has nq = "
            f"{robot.nq} (the log is of {logged!r})"
        )
    names = tuple(getattr(log, "joint_names", ()) or ())
    if names and names != tuple(robot.joint_names):
        raise ForeignFileError(
            f"the log is of robot {logged!r} (joints {', '.join(names)}), not of "
            f"{robot.name!r} (joints {', '.join(robot.joint_names)}): its joints would be "
            "drawn on other joints; replay it on its own robot (no --robot) or on one with "
            "the same joints"
        )
    return (robot, *check_trajectory(robot, t, q, q_ref))


# ---------------------------------------------------------------------------- scene


__all__ = ["check_trajectory", "log_trajectory", "resample"]
