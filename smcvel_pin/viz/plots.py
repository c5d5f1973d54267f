"""Figures in the manner of the paper's Figs. 3-5, from simulation logs (matplotlib).

Figures are made as ``matplotlib.figure.Figure`` objects, without pyplot, so importing this
module picks no backend (notebooks keep theirs).

- ``fig3_velocity.png``: reference q̇_d and response q̇ per joint, for each controller;
- ``fig4_error_id.png``: velocity errors without compensation (inverse dynamics only);
- ``fig5_error_smc.png``: velocity errors with the sliding-mode compensation;
- ``fig_command.png``: joint torque command and armature voltage of each controller.

Files are written whole or not at all.
"""

from __future__ import annotations

from collections.abc import Mapping
from pathlib import Path
from typing import Any

from matplotlib.figure import Figure

from .._io import atomic_open
from ..sim.log import SimulationLog

LABELS = {"id": "inverse dynamics", "smc": "ID + sliding-mode compensation"}
# inverse dynamics drawn over the compensated run: the latter's chattering is a dense band
STYLES = {
    "id": {"color": "tab:red", "lw": 1.0, "zorder": 3},
    "smc": {"color": "tab:blue", "lw": 1.0, "zorder": 2},
}


def save_figure(fig: Figure, path: str | Path, dpi: int = 120) -> Path:
    """Save a figure atomically as PNG and close it."""
    with atomic_open(path, "wb") as f:
        fig.savefig(f, format="png", dpi=dpi)
    return Path(path)


def _joint_axes(n: int, title: str) -> tuple[Figure, list[Any]]:
    fig = Figure(figsize=(8, 2.2 * n + 0.6))
    axes = fig.subplots(n, 1, sharex=True, squeeze=False)
    fig.suptitle(title)
    return fig, [a[0] for a in axes]


def velocity_figure(logs: Mapping[str, SimulationLog]) -> Figure:
    """Fig. 3: reference velocity input and response of each joint."""
    first = next(iter(logs.values()))
    fig, axes = _joint_axes(first.nv, "Reference velocity and response")
    for j, ax in enumerate(axes):
        ax.plot(first.t, first.v_ref[:, j], color="k", lw=2.0, alpha=0.35, label="reference")
        for name, log in logs.items():
            ax.plot(log.t, log.v[:, j], label=LABELS.get(name, name), **STYLES.get(name, {}))
        ax.set_ylabel(f"joint {j + 1} [rad/s]")
        ax.grid(alpha=0.3)
    axes[0].legend(loc="upper right", fontsize=8)
    axes[-1].set_xlabel("t [s]")
    fig.tight_layout()
    return fig


def error_figure(log: SimulationLog, title: str, **style: Any) -> Figure:
    """Figs. 4 and 5: the velocity error q̃̇ = q̇_d − q̇ of each joint."""
    fig, axes = _joint_axes(log.nv, title)
    for j, ax in enumerate(axes):
        ax.plot(log.t, log.error[:, j], **style)
        ax.axhline(0.0, color="k", lw=0.5)
        ax.set_ylabel(f"joint {j + 1} [rad/s]")
        ax.grid(alpha=0.3)
    axes[-1].set_xlabel("t [s]")
    fig.tight_layout()
    return fig


def command_figure(logs: Mapping[str, SimulationLog]) -> Figure:
    """Torque command and armature voltage of each joint, per controller."""
    first = next(iter(logs.values()))
    n = first.nv
    fig = Figure(figsize=(11, 2.2 * n + 0.6))
    axes = fig.subplots(n, 2, sharex=True, squeeze=False)
    fig.suptitle("Command and armature voltage")
    for j in range(n):
        for name, log in logs.items():
            style = STYLES.get(name, {})
            axes[j][0].plot(log.t, log.command[:, j], label=LABELS.get(name, name), **style)
            axes[j][1].plot(log.t, log.voltage[:, j], **style)
        axes[j][0].set_ylabel(f"joint {j + 1}\ncommand [N m]")
        axes[j][1].set_ylabel("V [V]")
        for ax in axes[j]:
            ax.grid(alpha=0.3)
    axes[0][0].legend(loc="upper right", fontsize=8)
    axes[-1][0].set_xlabel("t [s]")
    axes[-1][1].set_xlabel("t [s]")
    fig.tight_layout()
    return fig


def paper_figures(logs: Mapping[str, SimulationLog], out: str | Path) -> dict[str, Path]:
    """Write the figures of the paper experiment into ``out``; returns name -> path."""
    out = Path(out)
    written = {"fig3_velocity.png": save_figure(velocity_figure(logs), out / "fig3_velocity.png")}
    if "id" in logs:
        fig = error_figure(
            logs["id"],
            "Velocity error without compensation (inverse dynamics only)",
            **STYLES["id"],
        )
        written["fig4_error_id.png"] = save_figure(fig, out / "fig4_error_id.png")
    if "smc" in logs:
        fig = error_figure(
            logs["smc"], "Velocity error with sliding-mode compensation", **STYLES["smc"]
        )
        written["fig5_error_smc.png"] = save_figure(fig, out / "fig5_error_smc.png")
    written["fig_command.png"] = save_figure(command_figure(logs), out / "fig_command.png")
    return written
