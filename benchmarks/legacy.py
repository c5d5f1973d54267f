#!/usr/bin/env python3
"""Reports of the harness before the restructure ("smcvel-pin bench 1", written by the old
``smcvel_pin/benchmarks.py``), read for before/after comparisons.

    python benchmarks/legacy.py OLD.json OUT.json     # convert to this harness' pyperf JSON

``python benchmarks/run.py --compare OLD.json`` reads such a file directly (through
:func:`from_legacy`); the converted file also serves ``python -m pyperf compare_to OUT.json
results/bench.json``. The old file kept per-round medians, not the batch values: the
converted benchmarks have one value per round (one per trip for the closed loop), so
pyperf's spread there is that of the round medians. Scenario names that changed:
``id_kernel`` -> ``id_step``, ``smc_kernel`` -> ``smc_step``; the old ``paper_trip`` section
becomes the ``paper_trip`` row.
"""

from __future__ import annotations

import json
import sys
from pathlib import Path
from typing import Any

if __name__ == "__main__" and not __package__:  # run as a script: import the harness
    sys.path.insert(0, str(Path(__file__).resolve().parent.parent))

#: Format tag of the old harness' JSON report.
LEGACY_FORMAT = "smcvel-pin bench 1"
#: Old scenario name -> new one.
RENAMED = {"id_kernel": "id_step", "smc_kernel": "smc_step"}
#: Old labels that changed.
RELABELED = {"id_kernel": "ID controller step", "smc_kernel": "SMC controller step"}


def from_legacy(old: dict[str, Any]) -> dict[str, Any]:
    """The figures of an old report in this harness' form (``read_report`` data)."""
    from benchmarks.report import REPORT_FORMAT, evaluate_targets

    if old.get("format") != LEGACY_FORMAT:
        raise ValueError(f"not a {LEGACY_FORMAT!r} report (format {old.get('format')!r})")
    results = []
    for r in old.get("results", []):
        row = dict(r)
        row["scenario"] = RENAMED.get(r["scenario"], r["scenario"])
        row["label"] = RELABELED.get(r["scenario"], r["label"])
        if "max_rel_diff_vs_kernel" in row:
            row["max_rel_diff_vs_library"] = row.pop("max_rel_diff_vs_kernel")
        results.append(row)
    paper = old.get("paper_trip")
    if paper:
        runs = [
            {**t, "rnea_ns": t["rnea_us"] * 1e3, "aba_ns": t["aba_us"] * 1e3}
            for t in paper.get("trips", [])
        ]
        results.append(
            {
                "robot": "dd3dof",
                "nv": old.get("robots", {}).get("dd3dof", {}).get("nv", 3),
                "scenario": "paper_trip",
                "label": "paper trip (simulate, whole)",
                "kind": "once",
                "floor": "rnea+aba",
                "calls": sum(t["steps"] for t in runs),
                "median_us": paper["per_step_us"],
                "p95_us": None,
                "p99_us": None,
                "min_us": None,
                "ratio": {"rnea": None, "aba": None, "rnea+aba": paper["ratio_rnea_aba"]},
                "once": {**paper, "runs": runs},
            }
        )
    config = dict(old.get("config", {}))
    config.setdefault("trip_duration", 0.2)
    data = {
        "format": REPORT_FORMAT,
        "converted_from": LEGACY_FORMAT,
        "created": old.get("created"),
        "elapsed_s": old.get("elapsed_s", 0.0),
        "smoke": config.get("calls", 0) < 100_000,
        "machine": old.get("machine", {}),
        "load_average_end": old.get("load_average_end"),
        "config": config,
        "timer_overhead_us": old.get("timer_overhead_us", {"start": 0.0, "end": 0.0}),
        "robots": old.get("robots", {}),
        "results": results,
        "skipped": [],
        "savings": [
            {"robot": s["robot"], "law": s["law"], "naive_over_library": s["naive_over_kernel"]}
            for s in old.get("savings", [])
        ],
    }
    data["targets"] = evaluate_targets(data)
    return data


def legacy_benchmarks(data: dict[str, Any]) -> list[Any]:
    """pyperf benchmarks of converted old figures: per-round medians (trips: per trip)."""
    from benchmarks.report import benchmark_of

    m = data.get("machine", {})
    system = {"cpu_model_name": m.get("cpu") or "unknown", "platform": m.get("platform") or "?"}
    batch = int(data["config"].get("batch", 16))
    out = []
    for r in data["results"]:
        if r["kind"] == "once":
            runs = [[t["per_step_us"] / 1e6] for t in r["once"]["runs"]]
            loops = max(1, r["once"]["runs"][0]["steps"]) if r["once"]["runs"] else 1
        elif r["kind"] == "trip":
            runs = [[x / 1e6] for x in r.get("trip_wall_per_step_us", [])]
            loops = max(1, round(data["config"]["trip_duration"] / data["config"]["step"]))
        else:
            runs = [[x / 1e6] for x in r.get("round_median_us", [])]
            loops = batch
        md = {k: r[k] for k in ("robot", "nv", "scenario", "label", "kind", "floor") if k in r}
        md.update(
            {f"ratio_{k.replace('+', '_')}": v for k, v in r["ratio"].items() if v is not None}
        )
        if runs:
            out.append(benchmark_of(f"{r['robot']}/{r['scenario']}", runs, loops, md, system))
    return out


def main(argv: list[str] | None = None) -> int:
    from benchmarks.report import Report, write_report

    args = sys.argv[1:] if argv is None else argv
    if len(args) != 2:
        print("usage: legacy.py OLD.json OUT.json", file=sys.stderr)
        return 2
    try:
        old = json.loads(Path(args[0]).read_text(encoding="utf-8"))
        data = from_legacy(old)
    except (OSError, ValueError) as exc:
        print(f"legacy.py: {args[0]}: {exc}", file=sys.stderr)
        return 2
    path = write_report(args[1], Report(data, legacy_benchmarks(data)))
    print(f"wrote {path} ({len(data['results'])} rows)")
    return 0


if __name__ == "__main__":
    sys.exit(main())
