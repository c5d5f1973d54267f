"""
A small robustness study
========================

The paper shows one true plant; a study runs controllers over many. Here a 3 × 3 grid of
payload and link-inertia scale on the paper's arm, inverse dynamics against the paper's
compensation, run serially into a folder (Parquet rows, resumable), then read back: the
ECDF of L2_T per controller and the per-plant ratio L2_T(id)/L2_T(smc) as a heatmap.
``smcvel-pin study run paper_robustness`` (a shipped study, by name) is the full-size
version.

    python examples/plot_small_study.py [--duration 0.1] [--out results/small_study]
"""

from __future__ import annotations

import argparse
import tempfile
from pathlib import Path

import numpy as np

from smcvel_pin.studies import Study, StudySettings, read_rows, report_study, run_study
from smcvel_pin.studies.figures import ecdf_figure, heatmap_figure

parser = argparse.ArgumentParser(
    description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter
)
parser.add_argument("--duration", type=float, default=0.1, help="trip time T [s] (0.1)")
parser.add_argument("--out", type=Path, default=None, help="folder (a temporary one)")
args = parser.parse_args()
out = args.out if args.out is not None else Path(tempfile.mkdtemp(prefix="smcvel-study-"))

# %%
# The study in Python; the same tables in a TOML file are what ``smcvel-pin study run``
# takes (see the page on studies for every key).
study = Study(
    name="small",
    robot="dd3dof",
    controllers=("id", "smc"),
    grid={
        "payload": {"start": 0.0, "stop": 10.0, "num": 3},
        "inertia_scale": [0.5, 1.0, 1.5],
    },
    settings=StudySettings(duration=args.duration),
)
done = run_study(study, out, executor="serial")
print(f"{done.finished} runs of {done.n_runs} in {done.wall_time:.1f} s ({done.executor})")

# %%
# The report's statistics (``smcvel-pin study report`` prints and draws the same).
report = report_study(out, figures=False, worst=False)
for label, stats in report.stats.items():
    print(
        f"{label:<4} median L2_T = {stats['median']:.3g} rad/s, worst {stats['worst']:.3g}, "
        f"diverged {stats['diverged']} of {stats['runs']}"
    )

# %%
# The rows are a pandas table: one row per run, every varied parameter and metric.
rows = read_rows(out)
print(rows[["controller", "payload", "inertia_scale", "L2", "status"]].to_string(index=False))

# %%
# ECDF of L2_T per controller.
samples = {c: g["L2"].to_numpy() for c, g in rows.groupby("controller")}
fig_ecdf = ecdf_figure(samples, {c: 0 for c in samples}, "L2_T over the grid")

# %%
# The per-plant ratio over the grid.
table = rows.pivot_table(index=["inertia_scale", "payload"], columns="controller", values="L2")
payloads = sorted(rows["payload"].unique())
scales = sorted(rows["inertia_scale"].unique())
ratio = np.array(
    [[table.loc[(s, p), "id"] / table.loc[(s, p), "smc"] for p in payloads] for s in scales]
)
fig_ratio = heatmap_figure(
    ratio,
    payloads,
    scales,
    xlabel="payload [kg]",
    ylabel="inertia scale",
    title="L2_T(id) / L2_T(smc)",
    ratio=True,
)
