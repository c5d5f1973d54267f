"""Figures of merit of a run, accumulated at every integration step.

The paper's criterion (eq. 58) is the RMS over the trip of the velocity-error norm,

    L2_T[q̃̇] = sqrt( (1/T) Σ_{k=0}^{T/h} ‖q̃̇(t_k)‖² h )      [rad/s],

summed over every step t_k = k h (not over a decimated log). Alongside it:

- per-joint RMS and maximum of |q̃̇_j|;
- chattering: total variation per second of the command, Σ_k |u_k − u_{k−1}| / T, over
  the control instants (per joint and summed), and the same for the armature voltage
  over the integration steps;
- peak and RMS of the voltage and of the current (the mean current of each step), and
  the electrical energy drawn, Σ_k Σ_j V_kj ī_kj h in [J].
"""

from __future__ import annotations

from dataclasses import asdict, dataclass
from typing import Any

import numpy as np

from .. import _validation as val


@val.known_keywords
def l2_norm(error: np.ndarray, step: float, duration: float) -> float:
    """Eq. (58) from velocity errors sampled at every step, shape (K + 1, n), in [rad/s]."""
    e = np.asarray(error, dtype=float)
    return float(np.sqrt(np.sum(e * e) * step / duration))


@val.known_keywords
@dataclass(frozen=True)
class Metrics:
    """Figures of a run (see the module docstring). Per-joint values are tuples.

    Attributes:
        L2: eq. (58) [rad/s].
        rms_error: per joint, normalised as eq. (58), so that L2² = Σ_j rms_error_j² [rad/s].
        max_error: per joint [rad/s]; max_abs_error: over joints [rad/s].
        chattering: command total variation per second, summed over joints
            [N·m/s for torque commands, V/s for voltage commands];
            chattering_per_joint: the same per joint.
        voltage_variation: total variation per second of V, summed over joints [V/s].
        peak_voltage, rms_voltage: over all joints and steps [V].
        peak_current, rms_current: over all joints and steps [A].
        energy: electrical energy drawn by all motors [J].
        duration: simulated time [s]; steps: integration steps taken.
    """

    L2: float
    rms_error: tuple[float, ...]
    max_error: tuple[float, ...]
    max_abs_error: float
    chattering: float
    chattering_per_joint: tuple[float, ...]
    voltage_variation: float
    peak_voltage: float
    rms_voltage: float
    peak_current: float
    rms_current: float
    energy: float
    duration: float
    steps: int

    def as_dict(self) -> dict[str, Any]:
        """JSON-friendly dict (tuples become lists)."""
        return {k: (list(v) if isinstance(v, tuple) else v) for k, v in asdict(self).items()}

    def __repr__(self) -> str:
        return (
            f"Metrics(L2={self.L2:.4g} rad/s, max_abs_error={self.max_abs_error:.4g} rad/s, "
            f"chattering={self.chattering:.4g}, peak_voltage={self.peak_voltage:.4g} V, "
            f"peak_current={self.peak_current:.4g} A, duration={self.duration:.4g} s, "
            f"steps={self.steps})"
        )


def _by_joint(samples: np.ndarray) -> np.ndarray:
    """(m, n) samples as an (n, m) contiguous array: one row per joint. Reducing a row is
    several times faster than reducing an (m, n) array down its columns (numpy's strided
    path), which mattered: the metrics were a tenth of a native trip."""
    return np.ascontiguousarray(np.asarray(samples, dtype=np.float64).T)


def _variation(rows: np.ndarray, last: np.ndarray | None) -> np.ndarray:
    """Σ |x_k − x_{k−1}| along each joint's row, from ``last`` (the previous sample, or
    None at the start)."""
    tv = np.sum(np.abs(np.diff(rows, axis=1)), axis=1)
    return tv if last is None else tv + np.abs(rows[:, 0] - last)


class MetricAccumulator:
    """Running sums for :class:`Metrics`, fed chunk by chunk (O(n) memory)."""

    def __init__(self, n: int, step: float) -> None:
        self.n = n
        self.h = step
        self.steps = 0
        self._e2 = np.zeros(n)  # Σ e² over error samples
        self._emax = np.zeros(n)
        self._tv_u = np.zeros(n)
        self._u_last: np.ndarray | None = None
        self._tv_V = np.zeros(n)
        self._V_last: np.ndarray | None = None
        self._V2 = 0.0
        self._Vmax = 0.0
        self._i2 = 0.0
        self._imax = 0.0
        self._energy = 0.0
        self._power_samples = 0

    def add_errors(self, error: np.ndarray) -> None:
        """Velocity errors at step instants, shape (m, n)."""
        if len(error):
            self.add_errors_by_joint(_by_joint(error))

    def add_errors_by_joint(self, e: np.ndarray) -> None:
        """Velocity errors at step instants as a C-contiguous (n, m) array, one row per
        joint (what :meth:`add_errors` makes of its (m, n) argument: the same sums)."""
        self._e2 += np.sum(e * e, axis=1)
        self._emax = np.maximum(self._emax, np.max(np.abs(e), axis=1))

    def add_commands(self, command: np.ndarray) -> None:
        """Commands at successive control instants, shape (m, n)."""
        if len(command):
            self._tv_u += _variation(_by_joint(command), self._u_last)
            self._u_last = command[-1].copy()

    def add_steps(
        self,
        voltage: np.ndarray,
        current: np.ndarray,
        peaks: tuple[float, float] | None = None,
    ) -> None:
        """Voltage and mean current of successive integration steps, shape (m, n);
        ``peaks``: their largest magnitudes (max |V|, max |ī|) when already known."""
        m = len(voltage)
        if not m:
            return
        self.steps += m
        V, c = _by_joint(voltage), _by_joint(current)
        self._tv_V += _variation(V, self._V_last)
        self._V_last = voltage[-1].copy()
        self._V2 += float(np.sum(V * V))
        if peaks is None:
            peaks = float(np.max(np.abs(V))), float(np.max(np.abs(c)))
        self._Vmax = max(self._Vmax, peaks[0])
        self._i2 += float(np.sum(c * c))
        self._imax = max(self._imax, peaks[1])
        self._energy += float(np.sum(V * c)) * self.h
        self._power_samples += m * self.n

    def result(self) -> Metrics:
        """The figures for the steps accumulated so far."""
        T = self.steps * self.h
        Tsafe = T if T > 0 else float("nan")
        ps = self._power_samples if self._power_samples else 1
        return Metrics(
            L2=float(np.sqrt(np.sum(self._e2) * self.h / Tsafe)),
            rms_error=tuple(np.sqrt(self._e2 * self.h / Tsafe).tolist()),
            max_error=tuple(self._emax.tolist()),
            max_abs_error=float(np.max(self._emax)),
            chattering=float(np.sum(self._tv_u) / Tsafe),
            chattering_per_joint=tuple((self._tv_u / Tsafe).tolist()),
            voltage_variation=float(np.sum(self._tv_V) / Tsafe),
            peak_voltage=self._Vmax,
            rms_voltage=float(np.sqrt(self._V2 / ps)),
            peak_current=self._imax,
            rms_current=float(np.sqrt(self._i2 / ps)),
            energy=self._energy,
            duration=T,
            steps=self.steps,
        )


__all__ = ["MetricAccumulator", "Metrics", "l2_norm"]
