"""What the experiments print and write: tables, ``summary.json``, logs, figures and the
HTML replays."""

from __future__ import annotations

import importlib.metadata
import platform
from collections.abc import Sequence
from pathlib import Path
from typing import Any

from .._io import check_output_dir, write_json
from .._validation import known_keywords
from ..sim.log import csv_metadata_path
from .paper import CONTROLLERS, PaperExperiment, Run
from .sweep import SweepRow


def machine_info() -> dict[str, Any]:
    """Versions and machine, for summaries: smcvel-pin (the running code's
    ``smcvel_pin.__version__``), pinocchio, numpy, Python, the platform and processor."""
    from .._version import __version__

    def version(dist: str) -> str | None:
        try:
            return importlib.metadata.version(dist)
        except importlib.metadata.PackageNotFoundError:
            return None

    return {
        "smcvel_pin": __version__,
        "pinocchio": version("pin"),
        "numpy": version("numpy"),
        "python": platform.python_version(),
        "platform": platform.platform(),
        "processor": platform.processor() or platform.machine(),
    }


@known_keywords
def summarize(config: PaperExperiment, runs: dict[str, Run]) -> dict[str, Any]:
    """The content of ``summary.json``."""
    out: dict[str, Any] = {name: run.summary() for name, run in runs.items()}
    if "id" in runs and "smc" in runs:
        l2_smc = runs["smc"].result.metrics.L2
        out["L2_ratio_id_over_smc"] = runs["id"].result.metrics.L2 / l2_smc if l2_smc else None
    out["settings"] = config.as_dict()
    out["machine"] = machine_info()
    return out


def _command_unit(drive: str) -> str:
    return "V/s" if drive == "voltage" else "N m/s"


@known_keywords
def format_table(summary: dict[str, Any], names: Sequence[str] = CONTROLLERS) -> str:
    """A plain-text table of the headline figures."""
    unit = _command_unit(summary.get("settings", {}).get("drive", {}).get("kind", "torque"))
    chat = f"chattering [{unit}]"
    head = (
        f"{'controller':<10} {'L2_T [rad/s]':>13} {'max|e| [rad/s]':>15} "
        f"{chat:>19} {'peak V [V]':>11} {'peak i [A]':>11} {'status':>10}"
    )
    lines = [head, "-" * len(head)]
    for name in names:
        if name not in summary:
            continue
        s = summary[name]
        status = "ok" if s["diverged"] is None else f"div@{s['diverged']['time']:.3g}s"
        lines.append(
            f"{name:<10} {s['L2']:>13.5g} {s['max_abs_error']:>15.4g} {s['chattering']:>19.4g} "
            f"{s['peak_voltage']:>11.4g} {s['peak_current']:>11.4g} {status:>10}"
        )
    ratio = summary.get("L2_ratio_id_over_smc")
    if ratio is not None:
        lines.append(f"L2_T(id) / L2_T(smc) = {ratio:.4g}")
    return "\n".join(lines)


@known_keywords
def write_outputs(
    config: PaperExperiment,
    runs: dict[str, Run],
    out: str | Path,
    *,
    figures: bool = True,
    html: bool = True,
    csv: bool = False,
) -> dict[str, Path]:
    """Write ``summary.json``, ``<name>.npz`` logs (and ``<name>.csv`` with its side file
    ``<name>.meta.json``), the figures of :func:`~smcvel_pin.viz.plots.paper_figures` and
    the HTML replays into ``out``."""
    out = check_output_dir(out)
    out.mkdir(parents=True, exist_ok=True)
    written: dict[str, Path] = {}
    for name, run in runs.items():
        written[f"{name}.npz"] = run.result.log.save_npz(out / f"{name}.npz")
        if csv:
            written[f"{name}.csv"] = run.result.log.save_csv(out / f"{name}.csv")
            written[f"{name}.meta.json"] = csv_metadata_path(out / f"{name}.csv")
    if figures:
        from ..viz.plots import paper_figures

        written.update(paper_figures({n: r.result.log for n, r in runs.items()}, out))
    if html:
        from ..viz.html import export_html

        robot = config.nominal()
        for name, run in runs.items():
            log = run.result.log
            written[f"{name}.html"] = export_html(
                robot, log.t, log.q, log.q_ref, out / f"{name}.html"
            )
    written["summary.json"] = write_json(out / "summary.json", summarize(config, runs))
    return written


@known_keywords
def format_sweep(rows: Sequence[SweepRow]) -> str:
    """A plain-text table of a sweep."""
    if not rows:
        return "(no rows)"
    p = rows[0].parameter
    head = (
        f"{'controller':<10} {'law':<8} {p:>17} {'L2_T [rad/s]':>13} {'max|e| [rad/s]':>15} "
        f"{'chattering':>11} {'peak V [V]':>11} {'diverged at [s]':>16}"
    )
    lines = [head, "-" * len(head)]
    for r in rows:
        div = "-" if r.diverged_at is None else f"{r.diverged_at:.4g}"
        lines.append(
            f"{r.controller:<10} {r.law:<8} {r.value:>17.4g} {r.L2:>13.5g} "
            f"{r.max_abs_error:>15.4g} {r.chattering:>11.4g} {r.peak_voltage:>11.4g} {div:>16}"
        )
    return "\n".join(lines)


__all__ = ["format_sweep", "format_table", "machine_info", "summarize", "write_outputs"]
