"""Figures in the manner of the paper's Figs. 3-5, and of any logged signal (matplotlib).

Figures are made as ``matplotlib.figure.Figure`` objects, without pyplot, so importing this
module picks no backend (notebooks keep theirs; only the CLI renders to files). They are
:class:`PlotFigure` s, which a notebook shows as PNG through ``_repr_png_`` even when
pyplot was never imported.

Every figure has one row per joint, the joint's name on its y axis, units in brackets,
and the legend below the axes (never over the data). The paper experiment writes
(:func:`paper_figures`):

- ``fig3_velocity.png``: reference q̇_d (black, dashed, on top) and response q̇ per joint;
- ``fig4_error_id.png``: velocity error q̃̇ = q̇_d − q̇ without compensation (ID only);
- ``fig5_error_smc.png``: the same with the sliding-mode compensation;
- ``fig_position_error.png``: position error q − q_d, one column per controller;
- ``fig_sliding.png``: the SMC's sliding variable s = q̃̇ + C ξ (eq. 35) with the boundary
  layer ±δ of eq. (56) shaded;
- ``fig_command.png``: the controllers' commands and armature voltages;
- ``fig_motor.png``: armature current and voltage of each joint, per controller.

:func:`signals_figure` (``result.plot(signals=[...])``) draws any logged quantity by name.
Files are written whole or not at all.
"""

from __future__ import annotations

import io
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import TYPE_CHECKING, Any

from matplotlib.figure import Figure

from .. import _validation as val
from .._io import atomic_open
from ..exceptions import InvalidInputError

if TYPE_CHECKING:  # logs are drawn here, never built: sim.log imports this module to plot
    from ..sim.log import SimulationLog

LABELS = {"id": "inverse dynamics", "smc": "ID + sliding-mode compensation"}
# inverse dynamics drawn over the compensated run: the latter's chattering is a dense band
STYLES = {
    "id": {"color": "tab:red", "lw": 1.0, "zorder": 3},
    "smc": {"color": "tab:blue", "lw": 1.0, "zorder": 2},
}
#: The reference: drawn last, dashed, so that a response on top of it leaves it visible.
REFERENCE_STYLE = {"color": "k", "ls": (0, (4, 3)), "lw": 1.2, "zorder": 5}
#: The boundary layer ±δ.
BAND_STYLE = {"color": "tab:gray", "alpha": 0.3, "lw": 0, "zorder": 1}
BAND_EDGE_STYLE = {"color": "k", "ls": (0, (4, 3)), "lw": 1.0, "zorder": 6}


class PlotFigure(Figure):
    """A ``matplotlib.figure.Figure`` that renders itself as PNG in a notebook."""

    def _repr_png_(self) -> bytes:
        buf = io.BytesIO()
        self.savefig(buf, format="png", dpi=100)
        return buf.getvalue()


def save_figure(fig: Figure, path: str | Path, dpi: int = 120) -> Path:
    """Save a figure atomically as PNG; returns the path."""
    with atomic_open(path, "wb") as f:
        fig.savefig(f, format="png", dpi=dpi)
    return Path(path)


def _grid(log: SimulationLog, ncols: int, title: str, width: float = 8.0) -> tuple[Figure, Any]:
    """A figure with one row of ``ncols`` axes per joint, sharing the time axis."""
    n = log.nv
    fig = PlotFigure(figsize=(width, 1.75 * n + 1.2), layout="constrained")
    axes = fig.subplots(n, ncols, sharex=True, squeeze=False)
    fig.suptitle(title)
    for ax in axes.flat:
        ax.grid(alpha=0.3)
    for ax in axes[-1]:
        ax.set_xlabel("t [s]")
    return fig, axes


def _joint(log: SimulationLog, j: int) -> str:
    return log.joint_names[j] if j < len(log.joint_names) else f"joint {j + 1}"


def _ylabel(ax: Any, log: SimulationLog, j: int, unit: str, first: bool = True) -> None:
    unit_text = f"[{unit}]" if unit else "[-]"
    ax.set_ylabel(f"{_joint(log, j)}\n{unit_text}" if first else unit_text)


def _legend(fig: Figure, axes: Any, ncol: int | None = None) -> None:
    """One legend for the figure, below the axes (never over the data)."""
    handles, labels = [], []
    for ax in axes.flat:
        for h, lab in zip(*ax.get_legend_handles_labels(), strict=True):
            if lab not in labels:
                handles.append(h)
                labels.append(lab)
    if handles:
        ncol = ncol or min(len(handles), 3)
        fig.legend(handles, labels, loc="outside lower center", ncol=ncol, fontsize=8)


def _deltas(log: SimulationLog) -> list[float] | None:
    """δ of each joint from the log's controller description, or None."""
    delta = log.metadata.get("controller", {}).get("delta")
    if delta is None:
        return None
    values = list(delta) if isinstance(delta, list | tuple) else [delta] * log.nv
    return [float(d) for d in values] if len(values) == log.nv else None


def _band(ax: Any, delta: float) -> None:
    """±δ shaded under the data, its edges dashed over it (chattering fills the band)."""
    ax.axhspan(-delta, delta, label=r"boundary layer $\pm\delta$ (eq. 56)", **BAND_STYLE)
    for y in (-delta, delta):
        ax.axhline(y, **BAND_EDGE_STYLE)


def velocity_figure(logs: Mapping[str, SimulationLog]) -> Figure:
    """Fig. 3: reference velocity q̇_d and response q̇ of each joint, per controller."""
    first = next(iter(logs.values()))
    fig, axes = _grid(first, 1, "Reference velocity and response")
    for j, ax in enumerate(axes[:, 0]):
        for name, log in logs.items():
            style = {**STYLES.get(name, {}), "lw": 1.6}  # wider than the dashed reference on top
            ax.plot(log.t, log.v[:, j], label=LABELS.get(name, name), **style)
        ax.plot(first.t, first.v_ref[:, j], label=r"reference $\dot q_d$", **REFERENCE_STYLE)
        _ylabel(ax, first, j, "rad/s")
    _legend(fig, axes)
    return fig


def error_figure(log: SimulationLog, title: str, **style: Any) -> Figure:
    """Figs. 4 and 5: the velocity error q̃̇ = q̇_d − q̇ of each joint [rad/s]."""
    fig, axes = _grid(log, 1, title)
    for j, ax in enumerate(axes[:, 0]):
        ax.plot(log.t, log.error[:, j], **style)
        ax.axhline(0.0, color="k", lw=0.5)
        _ylabel(ax, log, j, "rad/s")
    return fig


def position_error_figure(logs: Mapping[str, SimulationLog]) -> Figure:
    """The position error q − q_d of each joint [rad], one column per controller (each on
    its own scale: they differ by orders of magnitude)."""
    first = next(iter(logs.values()))
    fig, axes = _grid(first, len(logs), "Position error $q - q_d$", width=5.0 * len(logs) + 1.0)
    for c, (name, log) in enumerate(logs.items()):
        axes[0, c].set_title(LABELS.get(name, name), fontsize=10)
        err = log.signal("position_error")
        for j in range(log.nv):
            ax = axes[j, c]
            ax.plot(log.t, err[:, j], **STYLES.get(name, {"lw": 1.0}))
            ax.axhline(0.0, color="k", lw=0.5)
            _ylabel(ax, log, j, "rad", first=c == 0)
    return fig


def sliding_figure(log: SimulationLog, title: str | None = None) -> Figure:
    """The sliding variable s = q̃̇ + C ξ (eq. 35) of each joint [rad/s], with the boundary
    layer ±δ of the switching function (eq. 56) shaded when the log's controller has δ."""
    s = log.signal("s")
    deltas = _deltas(log)
    what = "" if deltas is None else rf", boundary layer $\delta$ = {_fmt(deltas)} rad/s"
    default = r"Sliding variable $s = \dot{\tilde q} + C\xi$ (eq. 35)" + what
    fig, axes = _grid(log, 1, title or default)
    for j, ax in enumerate(axes[:, 0]):
        if deltas is not None:
            _band(ax, deltas[j])
        ax.plot(log.t, s[:, j], label="$s$", **STYLES["smc"])
        ax.axhline(0.0, color="k", lw=0.5)
        _ylabel(ax, log, j, "rad/s")
    _legend(fig, axes)
    return fig


def _fmt(values: Sequence[float]) -> str:
    return f"{values[0]:g}" if len(set(values)) == 1 else ", ".join(f"{v:g}" for v in values)


def command_figure(logs: Mapping[str, SimulationLog]) -> Figure:
    """The command u and the armature voltage V of each joint, per controller."""
    return _beside_voltage(logs, "command", "command $u$", "Command and armature voltage")


def motor_figure(logs: Mapping[str, SimulationLog]) -> Figure:
    """Armature current i [A] and voltage V [V] of each joint's motor, per controller."""
    return _beside_voltage(logs, "current", "armature current $i$", "Motor current and voltage")


def _beside_voltage(
    logs: Mapping[str, SimulationLog], field: str, title: str, suptitle: str
) -> Figure:
    """One log field (left column) beside the armature voltage (right), per joint."""
    first = next(iter(logs.values()))
    fig, axes = _grid(first, 2, suptitle, width=11.0)
    for j in range(first.nv):
        for name, log in logs.items():
            style = STYLES.get(name, {})
            axes[j, 0].plot(log.t, getattr(log, field)[:, j], label=LABELS.get(name, name), **style)
            axes[j, 1].plot(log.t, log.voltage[:, j], **style)
        _ylabel(axes[j, 0], first, j, first.unit(field))
        _ylabel(axes[j, 1], first, j, "V", first=False)
    axes[0, 0].set_title(title, fontsize=10)
    axes[0, 1].set_title("armature voltage $V$", fontsize=10)
    _legend(fig, axes)
    return fig


#: Legend texts (matplotlib mathtext) of the log's fields and derived quantities...
FIELD_TEX = {
    "q": "$q$",
    "v": r"$\dot q$",
    "q_ref": "$q_d$",
    "v_ref": r"$\dot q_d$",
    "error": r"$\dot{\tilde q} = \dot q_d - \dot q$",
    "position_error": "$q - q_d$",
    "command": "command $u$",
    "voltage": "armature voltage $V$",
    "current": "armature current $i$",
    "torque": r"joint torque $\tau$",
}
#: ... and of the built-in controllers' signals.
SIGNAL_TEX = {
    "xi": r"$\xi = \psi_d - \psi$",
    "zeta": r"$\zeta = \int\xi$",
    "s": r"$s = \dot{\tilde q} + C\xi$ (eq. 35)",
    "s1": r"$s_1 = \xi + C\zeta$ (eq. 41)",
    "v": "$v$ (eq. 5)",
    "du_sl": r"$\Delta u_{sl}$ (eq. 47)",
    "u_sl": "$u_{sl}$ (eq. 46)",
    "a": "acceleration $a$ to RNEA",
    "tau": r"$\tau$ computed",
    "sat": r"sat$(s/\Phi)$",
    "w": "$w$",
    "u_st": "$u_{st}$",
    "g": r"$\hat g(q)$",
    "a_hat": r"$\hat a$",
    "n_hat": r"$\hat N$",
}


def _describe(name: str, key: str) -> str:
    """The legend text of a quantity: its name and, when known, what it is (``key``: the
    controller signal's name, :meth:`SimulationLog.signal_key`)."""
    tex = FIELD_TEX[name] if name in FIELD_TEX else SIGNAL_TEX.get(key, "")
    return f"{name}: {tex}" if tex else name


@val.known_keywords
def signals_figure(
    log: SimulationLog, signals: str | Sequence[str] = ("error",), *, title: str | None = None
) -> Figure:
    """Any logged quantities by name (:meth:`SimulationLog.signal`: ``error``,
    ``position_error``, ``current``, a controller signal such as ``s``...): one row per
    joint, one line per name, one column per unit. ``s`` is drawn with the boundary layer
    ±δ when the log's controller has δ.

    Raises:
        UnknownNameError: a name the log does not have (the message lists those it has).
        InvalidInputError: no names.
    """
    names = [signals] if isinstance(signals, str) else list(dict.fromkeys(signals))
    if not names:
        raise InvalidInputError("signals is empty: give one or more names, e.g. ['error']")
    data = {name: log.signal(name) for name in names}  # unknown names raise here
    units = list(dict.fromkeys(log.unit(name) for name in names))
    controller = log.metadata.get("controller", {}).get("type", "")
    head = ", ".join(x for x in (log.robot_name, controller) if x)
    fig, axes = _grid(
        log, len(units), title or f"{head}: {', '.join(names)}", width=4.5 * len(units) + 3.5
    )
    colors = [f"C{k % 10}" for k in range(len(names))]
    deltas = _deltas(log)
    for k, name in enumerate(names):
        c = units.index(log.unit(name))
        for j in range(log.nv):
            axes[j, c].plot(
                log.t,
                data[name][:, j],
                color=colors[k],
                lw=1.0,
                label=_describe(name, log.signal_key(name)),
            )
    for name in names:
        if log.signal_key(name) == "s" and deltas is not None:
            for j in range(log.nv):
                _band(axes[j, units.index(log.unit(name))], deltas[j])
    for j in range(log.nv):
        for c, unit in enumerate(units):
            _ylabel(axes[j, c], log, j, unit, first=c == 0)
    _legend(fig, axes)
    return fig


@val.known_keywords
def paper_figures(logs: Mapping[str, SimulationLog], out: str | Path) -> dict[str, Path]:
    """Write the figures of the paper experiment into ``out`` (see the module docstring);
    returns file name -> path."""
    out = Path(out)
    written: dict[str, Path] = {}

    def write(name: str, fig: Figure) -> None:
        written[name] = save_figure(fig, out / name)

    write("fig3_velocity.png", velocity_figure(logs))
    if "id" in logs:
        title = "Velocity error without compensation (inverse dynamics only)"
        write("fig4_error_id.png", error_figure(logs["id"], title, **STYLES["id"]))
    if "smc" in logs:
        title = "Velocity error with sliding-mode compensation"
        write("fig5_error_smc.png", error_figure(logs["smc"], title, **STYLES["smc"]))
    write("fig_position_error.png", position_error_figure(logs))
    if "smc" in logs and "s" in logs["smc"].signals and len(logs["smc"]):
        write("fig_sliding.png", sliding_figure(logs["smc"]))
    write("fig_command.png", command_figure(logs))
    write("fig_motor.png", motor_figure(logs))
    return written


__all__ = [
    "PlotFigure",
    "command_figure",
    "error_figure",
    "motor_figure",
    "paper_figures",
    "position_error_figure",
    "save_figure",
    "signals_figure",
    "sliding_figure",
    "velocity_figure",
]
