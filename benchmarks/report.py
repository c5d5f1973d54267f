"""What a run gives: the targets judged on its numbers, pyperf's JSON, the table and the figure.

The JSON is a pyperf benchmark suite (``python -m pyperf stats|compare_to`` read it): one
benchmark ``<robot>/<what>`` per probe, its values the per-round samples [s per call, step
or run-step] in round order, plus the paper trip's walls [s] and peak RSS [byte]. The
harness' own figures (machine, config, targets, once-figures) sit under one extra key,
``"smcvel_bench"``, which pyperf ignores.
"""

from __future__ import annotations

import contextlib
import io
import json
import os
import platform
import statistics
import tempfile
from collections.abc import Mapping, Sequence
from dataclasses import asdict, dataclass
from datetime import datetime, timezone
from pathlib import Path
from typing import Any

import pyperf

EXTRAS_KEY = "smcvel_bench"
FORMAT = "smcvel-pin bench 3"


@dataclass(frozen=True)
class Target:
    """A current target: ratio = median over the rounds of num/den (same round), <= limit.
    ``{largest}`` in a probe name is the largest arm measured."""

    key: str
    text: str
    num: str
    den: str
    limit: float
    issue: int
    scenario: str


TARGETS = (
    Target("native_floor", "native single-run step / C++ floor, paper arm",
           "dd3dof/native", "dd3dof/cxx_floor", 1.2, 23, "loops"),
    Target("batch", "batch of 64 runs on 2 threads / single-run native, per run-step",
           "dd3dof/batch", "dd3dof/native", 0.6, 23, "batch"),
    Target("largest_arm", "native step / C++ floor, largest arm ({largest})",
           "{largest}/native", "{largest}/cxx_floor", 1.5, 25, "largest"),
    Target("user_law", "user's compiled PD+gravity law / built-in ID law, native step",
           "dd3dof/user_law", "dd3dof/native_id", 1.3, 27, "user_law"),
)  # fmt: skip
#: Targets judged on the "ratio" figure of a scenario that measures itself, when it runs.
ONCE_TARGETS = (
    Target("montecarlo", "Monte Carlo run-step per busy worker / single-process C++ floor",
           "", "", 1.15, 23, "montecarlo"),
    Target("user_law_study", "64-plant study, user's compiled law / built-in ID law, wall",
           "", "", 1.3, 27, "user_law_study"),
)  # fmt: skip


def ratio(num: Sequence[float], den: Sequence[float]) -> float:
    """Median over the rounds of num[r] / den[r]: both sides measured in the same round."""
    if not num or len(num) != len(den):
        raise ValueError(f"need as many values on both sides, got {len(num)} and {len(den)}")
    return statistics.median(a / b for a, b in zip(num, den, strict=True))


def evaluate(
    values: Mapping[str, Sequence[float]],
    skipped: Mapping[str, str],
    ran: Sequence[str],
    largest: str | None = None,
    figures: Mapping[str, Any] | None = None,
) -> list[dict[str, Any]]:
    """The targets of the scenarios in ``ran``: value, met (None: not measured, with why)."""
    out = []
    for t in TARGETS:
        if t.scenario not in ran:
            continue
        num, den = (n.format(largest=largest) for n in (t.num, t.den))
        row = {
            **asdict(t),
            "text": t.text.format(largest=largest or "?"),
            "value": None,
            "met": None,
        }
        if t.scenario in skipped:
            row["why"] = skipped[t.scenario]
        elif num in values and den in values:
            value = ratio(values[num], values[den])
            row.update(value=value, met=value <= t.limit)
        else:
            row["why"] = f"not measured ({num if num not in values else den} missing)"
        out.append(row)
    for t in ONCE_TARGETS:
        fig = (figures or {}).get(t.scenario)
        if t.scenario in ran and fig is not None:
            out.append({**asdict(t), "value": fig["ratio"], "met": fig["ratio"] <= t.limit})
    return out


def target_line(t: Mapping[str, Any]) -> str:
    """One line: [met] / [NOT met] / [not measured], the text, the ratio and the limit."""
    limit = f"(target <= {t['limit']:g}x, issue {t['issue']})"
    if t["met"] is None:
        return f"[not measured] {t['text']}: {t['why']} {limit}"
    return f"{'[met]    ' if t['met'] else '[NOT met]'} {t['text']}: {t['value']:.3f}x {limit}"


# ====================================================================== machine, JSON
def machine() -> dict[str, Any]:
    """CPU model (/proc/cpuinfo), cores, load averages, versions."""
    cpu = platform.processor() or "unknown CPU"
    with contextlib.suppress(OSError):
        with open("/proc/cpuinfo", encoding="utf-8") as f:
            cpu = next((x.split(":", 1)[1].strip() for x in f if x.startswith("model name")), cpu)
    import numpy
    import pinocchio

    return {
        "cpu": cpu,
        "cores": os.cpu_count(),
        "load_average": [round(x, 2) for x in os.getloadavg()],
        "python": platform.python_version(),
        "numpy": numpy.__version__,
        "pinocchio": str(pinocchio.__version__),
        "date": datetime.now(timezone.utc).isoformat(timespec="seconds"),
    }


def system_metadata() -> dict[str, Any]:
    """pyperf's system metadata (CPU, platform, Python, timer, load), for every benchmark."""
    run = pyperf.Run([1.0], metadata={"name": "probe", "unit": "second"}, collect_metadata=True)
    return {k: v for k, v in run.get_metadata().items() if k not in ("name", "unit", "mem_max_rss")}


def benchmark(
    name: str, values: Sequence[float], system: Mapping[str, Any], unit: str = "second"
) -> pyperf.Benchmark:
    md = {**system, "name": name, "unit": unit, "loops": 1}
    return pyperf.Benchmark([pyperf.Run(list(values), metadata=md, collect_metadata=False)])


def write_atomic(path: str | Path, data: bytes) -> Path:
    """Write ``data`` to a temporary file beside ``path``, then rename it over ``path``."""
    target = Path(path)
    target.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(prefix=f".{target.name}.", dir=target.parent)
    try:
        with os.fdopen(fd, "wb") as f:
            f.write(data)
        os.chmod(tmp, 0o644)
        os.replace(tmp, target)
    except BaseException:
        with contextlib.suppress(FileNotFoundError):
            os.unlink(tmp)
        raise
    return target


def write_json(
    path: str | Path, benches: Sequence[pyperf.Benchmark], extras: Mapping[str, Any]
) -> Path:
    buf = io.StringIO()
    pyperf.BenchmarkSuite(list(benches)).dump(buf, compact=True)
    data = json.loads(buf.getvalue())
    data[EXTRAS_KEY] = extras
    return write_atomic(path, (json.dumps(data, separators=(",", ":")) + "\n").encode())


def read_json(path: str | Path) -> tuple[pyperf.BenchmarkSuite, dict[str, Any]]:
    """A file of :func:`write_json`: pyperf's suite and the harness' figures."""
    text = Path(path).read_text(encoding="utf-8")
    return pyperf.BenchmarkSuite.loads(text), json.loads(text)[EXTRAS_KEY]


# ====================================================================== table, figure
#: The bars of the figure and the columns of the table: probe -> label.
BARS = {
    "rnea": "pinocchio.rnea (Python call)",
    "aba": "pinocchio.aba (Python call)",
    "cxx_floor": "C++ floor (rnea + aba + Euler)",
    "native": "native loop",
    "batch": "batch of 64, per run-step",
    "hybrid": "hybrid loop",
    "python": "Python loop",
}


LOOPS = ("native", "batch", "hybrid", "python", "user_law", "user_law_hybrid", "native_id")


def over_floor(values: Mapping[str, Sequence[float]], robot: str, what: str) -> float | None:
    """A loop's step over the C++ floor of the same rounds (None: not a loop, no floor)."""
    fl = values.get(f"{robot}/cxx_floor")
    return ratio(values[f"{robot}/{what}"], fl) if fl and what in LOOPS else None


def medians_us(values: Mapping[str, Sequence[float]]) -> dict[str, dict[str, float]]:
    """robot -> probe -> median [us], in the robots' order of appearance."""
    out: dict[str, dict[str, float]] = {}
    for name, v in values.items():
        robot, what = name.split("/", 1)
        out.setdefault(robot, {})[what] = statistics.median(v) * 1e6
    return out


def table(values: Mapping[str, Sequence[float]]) -> str:
    """Median per call or step [us] of each probe and robot, and x the C++ floor."""
    med = medians_us(values)
    cols = [
        c
        for c in (*BARS, "user_law", "user_law_hybrid", "native_id")
        if any(c in m for m in med.values())
    ]
    lines = ["median [us] per call (rnea, aba) or step (loops); x = / C++ floor of the same round",
             "robot   " + "".join(f"{c:>18}" for c in cols)]  # fmt: skip
    for robot, m in med.items():
        cells = []
        for c in cols:
            x = over_floor(values, robot, c) if c in m else None
            cells.append("-" if c not in m else f"{m[c]:.2f}" + (f" ({x:.2f}x)" if x else ""))
        lines.append(f"{robot:<8}" + "".join(f"{c:>18}" for c in cells))
    return "\n".join(lines)


def once_lines(figures: Mapping[str, Any]) -> list[str]:
    """The figures of the scenarios that measure themselves, a line each."""
    out = []
    for loop, f in figures.get("paper_trip", {}).items():
        walls = ", ".join(f"{w:.2f}" for w in f["walls_s"])
        out.append(f"paper trip ({loop} loop): {f['wall_s']:.2f} s wall for "
                   f"{f['duration_s']:g} s ({walls})")  # fmt: skip
    for loop, f in figures.get("memory", {}).items():
        out.append(f"peak RSS of the paper trip ({loop} loop, fresh process): "
                   f"{f['peak_rss_mb']:.0f} MB ({f['before_mb']:.0f} MB before the trip; "
                   f"log {f['log_rows']} rows)")  # fmt: skip
    if "interleave" in figures:
        f = figures["interleave"]
        out.append(f"why interleave: native/floor on dd3dof, {len(f['sequential'])} repeats of "
                   f"{f['trips']} + {f['trips']} trips, spread (max-min)/median "
                   f"{100 * f['spread']['sequential']:.1f} % one after the other (as pyperf), "
                   f"{100 * f['spread']['interleaved']:.1f} % interleaved")  # fmt: skip
    if "profile" in figures:
        out.append(f"profile: pyinstrument's page in {figures['profile']['html']}")
    if "montecarlo" in figures:
        f = figures["montecarlo"]
        out.append(f"Monte Carlo {f['study']}: {f['ran']} runs, {f['run_steps']} run-steps, "
                   f"{f['end_to_end_s']:.1f} s end to end ({f['wall_s']:.1f} s the study) on "
                   f"{f['workers']} workers ({f['executor']}): {f['per_run_step_us']:.3f} us a "
                   f"run-step per busy worker, C++ floor {f['floor_us']:.3f} us; peak RSS of the "
                   f"process tree {f['peak_tree_rss_mb']:.0f} MB")  # fmt: skip
    return out


def figure(
    values: Mapping[str, Sequence[float]], info: Mapping[str, Any], paths: Sequence[str | Path]
) -> None:
    """Bars of the per-step cost [us] of each loop and robot against the C++ floor and the
    pinocchio calls, log scale; the date and the machine in the title; PNG to ``paths``."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    med = medians_us(values)
    bars = [b for b in BARS if any(b in m for m in med.values())]
    fig, ax = plt.subplots(figsize=(10, 5.2), dpi=110)
    width = 0.8 / max(1, len(bars))
    colors = plt.get_cmap("tab10")
    for i, bar in enumerate(bars):
        xs = [k for k, m in enumerate(med.values()) if bar in m]
        ys = [m[bar] for m in med.values() if bar in m]
        pos = [x - 0.4 + width * (i + 0.5) for x in xs]
        ax.bar(pos, ys, width, label=BARS[bar], color=colors(i % 10))
        for p, y, r in zip(pos, ys, [r for r, m in med.items() if bar in m], strict=True):
            x = over_floor(values, r, bar)
            label = f"{y:.3g}" + (f"\n{x:.2f}x" if x else "")
            ax.text(p, y * 1.05, label, ha="center", va="bottom", fontsize=7)
    names = [f"{r}\n(nv = {info.get('nv', {}).get(r, '?')})" for r in med]
    ax.set_xticks(range(len(med)), names)
    ax.set_yscale("log")
    every = [y for m in med.values() for y in m.values()]
    ax.set_ylim(0.5 * min(every), 3 * max(every))
    ax.set_ylabel("time per call or step [µs] (median); x = / C++ floor")
    ax.grid(axis="y", which="both", alpha=0.3)
    ax.legend(fontsize=8, ncol=2, loc="upper left")
    m = info["machine"]
    title = (f"smcvel-pin: cost of a closed-loop step, {m['date'][:10]}, {m['cpu']} "
             f"({m['cores']} cores)\nh = {info['step']:g} s, trips of {info['trip']:g} s, "
             f"{info['rounds']} interleaved rounds, load {m['load_average'][0]:g} at start "
             "(a shared machine)")  # fmt: skip
    ax.set_title(title, fontsize=9)
    fig.tight_layout()
    buf = io.BytesIO()
    fig.savefig(buf, format="png")
    plt.close(fig)
    for path in paths:
        write_atomic(path, buf.getvalue())
