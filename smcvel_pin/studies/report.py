"""Reading a study: :func:`report_study` summarizes its rows and draws its figures.

Per controller: runs, the mean, median, 95th percentile and worst L2_T (eq. 58) of the runs
that finished, and the fraction that diverged. Per plant, the ratio L2_T(baseline) /
L2_T(controller) (by default id / smc: above 1 the compensation helps); the compensation
*fails* on a plant where the ratio is below 1, or where the controller diverged or could
not run and the baseline did not. Figures (into ``DIR/report/``): ``ecdf_L2.png``, and over
two grid axes ``heatmap_L2_<controller>.png`` and ``heatmap_ratio.png``; each controller's
worst run (the earliest divergence, else the largest L2_T) is simulated again with its log
(``worst_<label>/``: the log, its figures) and checked to reproduce its row.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from .._io import write_json
from .._validation import known_keywords
from ..exceptions import StudyError
from .controllers import factories_unchecked
from .parameters import PARAMETERS
from .runner import prepare, simulate_point
from .spec import Study
from .store import read_metadata, read_rows

REPORT_DIR = "report"


@known_keywords
@dataclass
class StudyReport:
    """The figures of a study.

    Attributes:
        name: the study's name; out: its folder; n_runs: runs in the study; found: rows.
        stats: per controller label: runs, ok, diverged, errors, fraction_diverged, and
            L2 mean, median, p95, worst [rad/s] over the runs that finished.
        ratio: L2_T(baseline)/L2_T(controller) per plant: min, median, max, and ``failed``,
            the plants where the compensation fails (their parameters and why).
        worst: per label, the re-simulated worst run (run, L2, reproduced, files).
        files: name -> path of what was written.
        notes: what was not drawn, and why (a heatmap needs two grid axes).
    """

    name: str
    out: Path
    n_runs: int
    found: int
    controller: str
    baseline: str | None
    stats: dict[str, dict[str, Any]] = field(default_factory=dict)
    ratio: dict[str, Any] = field(default_factory=dict)
    worst: dict[str, dict[str, Any]] = field(default_factory=dict)
    files: dict[str, Path] = field(default_factory=dict)
    notes: list[str] = field(default_factory=list)

    def as_dict(self) -> dict[str, Any]:
        return {
            "name": self.name,
            "out": str(self.out),
            "n_runs": self.n_runs,
            "found": self.found,
            "controller": self.controller,
            "baseline": self.baseline,
            "stats": self.stats,
            "ratio": self.ratio,
            "worst": self.worst,
            "files": {k: str(v) for k, v in self.files.items()},
            "notes": list(self.notes),
        }

    def text(self) -> str:
        """A plain-text table of the headline figures."""
        head = (
            f"{'controller':<12} {'runs':>6} {'mean L2_T':>11} {'median':>11} {'p95':>11} "
            f"{'worst':>11} {'diverged':>9} {'errors':>7}"
        )
        lines = [
            f"study {self.name}: {self.found} of {self.n_runs} runs in {self.out}",
            head,
            "-" * len(head),
        ]
        for label, s in self.stats.items():
            if not s["runs"]:
                lines.append(f"{label:<12} {0:>6}   no finished run yet")
                continue
            cells = " ".join(
                f"{'-' if math.isnan(s[k]) else format(s[k], '.4g'):>11}"
                for k in ("mean", "median", "p95", "worst")
            )
            lines.append(
                f"{label:<12} {s['runs']:>6} {cells} {100 * s['fraction_diverged']:>8.1f}% "
                f"{s['errors']:>7}"
            )
        if any(s["runs"] for s in self.stats.values()):
            lines.append("(L2_T [rad/s] over the runs that finished; diverged: of all the runs)")
        r = self.ratio
        if r.get("plants") or r.get("failed"):
            against = f"L2_T({self.baseline}) / L2_T({self.controller})"
            if r.get("plants"):
                against += (
                    f" over {r['plants']} plants: min {r['min']:.4g}, median "
                    f"{r['median']:.4g}, max {r['max']:.4g}"
                )
            else:
                against += ": no plant where both finished"
            lines.append(f"{against}; the compensation fails on {len(r['failed'])} plant(s)")
            for f in r["failed"][:10]:
                lines.append(f"  plant {f['plant']}: {f['why']}; {f['parameters']}")
            if len(r["failed"]) > 10:
                lines.append(f"  ... and {len(r['failed']) - 10} more (report/summary.json)")
        for label, w in self.worst.items():
            lines.append(
                f"worst {label}: run {w['run']} (L2_T {w['L2']:.4g} rad/s, {w['status']}), "
                f"re-simulated: {'reproduced' if w['reproduced'] else 'NOT reproduced'}"
            )
        lines.extend(self.notes)
        return "\n".join(lines)


def _of(f: Any, x: np.ndarray) -> float:
    return float(f(x)) if len(x) else math.nan


def _stats(df: Any, labels: Sequence[str]) -> dict[str, dict[str, Any]]:
    out = {}
    for label in labels:
        rows = df[df["controller"] == label]
        ok = rows[rows["status"] == "ok"]["L2"].to_numpy(dtype=float)
        n = len(rows)
        nd = int((rows["status"] == "diverged").sum())
        out[label] = {
            "runs": n,
            "ok": len(ok),
            "diverged": nd,
            "errors": int((rows["status"] == "error").sum()),
            "fraction_diverged": nd / n if n else math.nan,
            "mean": _of(np.mean, ok),
            "median": _of(np.median, ok),
            "p95": _of(lambda x: np.percentile(x, 95), ok),
            "worst": _of(np.max, ok),
            "peak_current_p95": float(np.percentile(rows["peak_current"], 95)) if n else math.nan,
            "peak_voltage_p95": float(np.percentile(rows["peak_voltage"], 95)) if n else math.nan,
        }
    return out


def _pairs(df: Any, controller: str, baseline: str) -> Any:
    """One row per plant with both controllers' L2 and status, and the ratio."""
    a = df[df["controller"] == controller].set_index("plant")
    b = df[df["controller"] == baseline].set_index("plant")
    common = a.index.intersection(b.index)
    a, b = a.loc[common], b.loc[common]
    out = a.drop(columns=[c for c in a.columns if c in ("controller",)]).copy()
    out["L2_base"], out["status_base"] = b["L2"], b["status"]
    ok = (a["status"] == "ok") & (b["status"] == "ok")
    out["ratio"] = np.where(ok, b["L2"] / a["L2"], np.nan)
    return out


def _parameters(row: Any, names: Sequence[str]) -> str:
    return ", ".join(f"{n} = {row[n]:.4g}" for n in names)


def _ratio(pairs: Any, param_names: Sequence[str]) -> dict[str, Any]:
    r = pairs["ratio"].dropna().to_numpy()
    failed = []
    for plant, row in pairs.iterrows():
        why = None
        if row["status"] != "ok" and row["status_base"] == "ok":
            why = f"the controller {row['status']}" + (
                f" at t = {row['diverged_at']:.3g} s" if row["status"] == "diverged" else ""
            )
        elif np.isfinite(row["ratio"]) and row["ratio"] < 1.0:
            why = f"ratio {row['ratio']:.4g} < 1"
        if why:
            failed.append(
                {"plant": int(plant), "why": why, "parameters": _parameters(row, param_names)}
            )
    return {
        "plants": len(r),
        "min": float(r.min()) if len(r) else math.nan,
        "median": float(np.median(r)) if len(r) else math.nan,
        "max": float(r.max()) if len(r) else math.nan,
        "failed": failed,
    }


def _cells(
    rows: Any, ax: tuple[str, str], grid: dict[str, tuple[float, ...]], column: str
) -> tuple[np.ndarray, np.ndarray]:
    """The median of ``column`` per (y, x) grid cell, and which cells had a failed run."""
    xs, ys = grid[ax[0]], grid[ax[1]]
    values = np.full((len(ys), len(xs)), np.nan)
    failed = np.zeros((len(ys), len(xs)), dtype=bool)
    for (yv, xv), cell in rows.groupby([ax[1], ax[0]]):
        i, j = ys.index(yv), xs.index(xv)
        good = cell[column].to_numpy(dtype=float)
        good = good[np.isfinite(good)]
        values[i, j] = float(np.median(good)) if len(good) else np.nan
        failed[i, j] = bool((cell["status"] != "ok").any())
    return values, failed


@known_keywords
def report_study(
    out: str | Path,
    *,
    controller: str | None = None,
    baseline: str | None = None,
    axes: Sequence[str] | None = None,
    figures: bool = True,
    worst: bool = True,
) -> StudyReport:
    """Summarize the rows in ``out``, write ``report/summary.json`` and the figures.

    Args:
        controller: the compensated controller (default "smc", else the last one).
        baseline: what it is compared with (default "id" when present).
        axes: two grid axes for the heatmaps (x, y); default: the first two.
        figures: draw the figures; worst: re-simulate each controller's worst run.
    """
    out = Path(out)
    meta = read_metadata(out)
    if worst:
        try:
            study = Study.from_dict(meta["study"])
        except StudyError as exc:
            raise StudyError(
                f"{exc} (the worst runs are simulated again; without them, worst=False or "
                "study report --no-worst, the rows are read without the factory)"
            ) from exc
    else:
        with factories_unchecked():
            study = Study.from_dict(meta["study"])
    df = read_rows(out)
    labels = study.labels
    controller = controller or ("smc" if "smc" in labels else labels[-1])
    if baseline is None and "id" in labels and controller != "id":
        baseline = "id"
    for name, what in ((controller, "controller"), (baseline, "baseline")):
        if name is not None and name not in labels:
            raise StudyError(
                f"{what} {name!r} is not in the study; its controllers: {', '.join(labels)}"
            )
    rep = StudyReport(study.name, out, study.n_runs, len(df), controller, baseline)
    if df.empty:
        return rep
    rep.stats = _stats(df, labels)
    params = [
        c
        for c in df.columns
        if c in study.grid or any(c == n or c.startswith(f"{n}_") for n in study.random)
    ]
    pairs = _pairs(df, controller, baseline) if baseline else None
    if pairs is not None:
        rep.ratio = _ratio(pairs, params)
    folder = out / REPORT_DIR
    if figures:
        rep.files.update(_figures(rep, df, study, pairs, axes, folder))
    if worst:
        rep.worst = _resimulate_worst(study, df, labels, folder, figures)
        for label, w in rep.worst.items():
            rep.files.update({f"worst_{label}/{k}": Path(v) for k, v in w["files"].items()})
    rep.files["summary.json"] = write_json(folder / "summary.json", rep.as_dict(), strict=True)
    return rep


def _figures(
    rep: StudyReport, df: Any, study: Study, pairs: Any, axes: Sequence[str] | None, folder: Path
) -> dict[str, Path]:
    from ..viz.plots import save_figure
    from .figures import ecdf_figure, heatmap_figure

    files = {}
    samples = {
        lbl: df[(df["controller"] == lbl) & (df["status"] == "ok")]["L2"].to_numpy()
        for lbl in study.labels
    }
    div = {
        lbl: int(((df["controller"] == lbl) & (df["status"] != "ok")).sum()) for lbl in study.labels
    }
    fig = ecdf_figure(samples, div, f"{study.name}: L2_T per controller")
    files["ecdf_L2.png"] = save_figure(fig, folder / "ecdf_L2.png")
    grid = dict(study.grid)
    if axes is None and len(grid) < 2:
        rep.notes.append(
            f"no heatmaps: they need two grid axes, the study has {len(grid)} "
            f"({', '.join(grid) or 'random draws only'})"
        )
        return files
    ax = tuple(axes) if axes is not None else tuple(list(grid)[:2])
    if len(ax) != 2 or any(a not in grid for a in ax) or ax[0] == ax[1]:
        raise StudyError(f"heatmap axes {list(ax)} must be two of the grid axes: {list(grid)}")
    labels = [f"{a} [{PARAMETERS[a].unit}]" if PARAMETERS[a].unit else a for a in ax]
    rows = df[df["controller"] == rep.controller]
    values, failed = _cells(rows, ax, grid, "L2")
    fig = heatmap_figure(
        values,
        grid[ax[0]],
        grid[ax[1]],
        xlabel=labels[0],
        ylabel=labels[1],
        title=f"L2_T({rep.controller}) [rad/s], median per cell (*: a run diverged)",
        failed=failed,
        unit="rad/s",
    )
    name = f"heatmap_L2_{rep.controller}.png"
    files[name] = save_figure(fig, folder / name)
    if pairs is not None:
        values, failed = _cells(
            pairs.assign(
                status=np.where(
                    (pairs["status"] == "ok") & (pairs["status_base"] == "ok"), "ok", "failed"
                )
            ),
            ax,
            grid,
            "ratio",
        )
        fig = heatmap_figure(
            values,
            grid[ax[0]],
            grid[ax[1]],
            xlabel=labels[0],
            ylabel=labels[1],
            title=f"L2_T({rep.baseline}) / L2_T({rep.controller}), median per "
            "cell (> 1: the compensation helps)",
            ratio=True,
            failed=failed,
        )
        files["heatmap_ratio.png"] = save_figure(fig, folder / "heatmap_ratio.png")
    return files


def _resimulate_worst(
    study: Study, df: Any, labels: Sequence[str], folder: Path, figures: bool
) -> dict[str, dict[str, Any]]:
    from ..viz.plots import command_figure, error_figure, save_figure, velocity_figure

    prepared = prepare(study, check=False)
    out = {}
    for label in labels:
        rows = df[df["controller"] == label]
        div = rows[rows["status"] == "diverged"]
        ok = rows[rows["status"] == "ok"]
        if len(div):
            row = div.sort_values("diverged_at").iloc[0]
        elif len(ok):
            row = ok.loc[ok["L2"].idxmax()]
        else:
            continue
        index = int(row["run"])
        result, _ = simulate_point(prepared, prepared.plan.point(index), log=True)
        L2 = result.metrics.L2
        where = folder / f"worst_{label}"
        files = {"log.npz": result.log.save_npz(where / "log.npz")}
        if figures and len(result.log) > 1:
            logs = {label: result.log}
            files["velocity.png"] = save_figure(velocity_figure(logs), where / "velocity.png")
            files["error.png"] = save_figure(
                error_figure(result.log, f"{label}, run {index}: velocity error"),
                where / "error.png",
            )
            files["command.png"] = save_figure(command_figure(logs), where / "command.png")
        out[label] = {
            "run": index,
            "plant": int(row["plant"]),
            "status": str(row["status"]),
            "L2": float(row["L2"]),
            "L2_resimulated": float(L2),
            "reproduced": bool(math.isclose(L2, float(row["L2"]), rel_tol=1e-9, abs_tol=0)),
            "files": {k: str(v) for k, v in files.items()},
        }
    return out


__all__ = ["REPORT_DIR", "StudyReport", "report_study"]
