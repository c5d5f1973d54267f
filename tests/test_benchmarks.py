"""The benchmark instrument: it runs in a tiny configuration and writes valid JSON.

Only that it works is tested, never how fast anything is (no timing asserts).
"""

from __future__ import annotations

import argparse
import contextlib
import io
import json
import math
import re
import subprocess
import sys
from pathlib import Path

import pytest

from smcvel_pin import benchmarks as bench
from smcvel_pin.controllers import (
    InverseDynamicsVelocityController,
    SlidingModeCompensatedController,
    VelocityGains,
)

ROOT = Path(__file__).resolve().parent.parent
SCRIPT = ROOT / "benchmarks" / "step_time.py"


def parse(argv: list[str]) -> argparse.Namespace:
    parser = argparse.ArgumentParser()
    bench.add_bench_arguments(parser)
    return parser.parse_args(argv)


def run(argv: list[str]) -> tuple[int, str]:
    out = io.StringIO()
    with contextlib.redirect_stdout(out):
        rc = bench.run_bench(parse(argv))
    return rc, out.getvalue()


@pytest.fixture(scope="module")
def quick(tmp_path_factory: pytest.TempPathFactory) -> tuple[Path, str]:
    path = tmp_path_factory.mktemp("bench") / "quick.json"
    rc, text = run(["--quick", "--quiet", "--json", str(path)])
    assert rc == 0
    return path, text


def finite_positive(x: object) -> bool:
    return isinstance(x, float) and math.isfinite(x) and x > 0


def test_quick_run_writes_valid_json(quick: tuple[Path, str]) -> None:
    path, _ = quick
    data = json.loads(path.read_text(encoding="utf-8"))
    assert data["format"] == bench.REPORT_FORMAT
    for key in ("platform", "cpu", "cores", "python", "numpy", "pinocchio", "env"):
        assert key in data["machine"]
    assert list(data["robots"]) == ["dd3dof"]
    assert data["robots"]["dd3dof"]["nv"] == 3
    cfg = data["config"]
    scenarios = {r["scenario"] for r in data["results"]}
    assert set(bench.default_scenarios()) <= scenarios
    for r in data["results"]:
        assert finite_positive(r["median_us"]), r
        assert r["median_us"] <= r["p95_us"] <= r["p99_us"]
        for floor in ("rnea", "aba", "rnea+aba"):
            assert finite_positive(r["ratio"][floor]), (r["scenario"], floor)
        if r["kind"] == "trip":
            assert r["trips"] == cfg["trip_repeats"]
            assert r["calls"] == cfg["trip_repeats"] * round(cfg["trip_duration"] / cfg["step"])
            assert r["all_trips_completed"]
        else:
            assert r["calls"] >= cfg["calls"]
            assert len(r["round_median_us"]) == cfg["rounds"]
    rnea = next(r for r in data["results"] if r["scenario"] == "rnea")
    assert rnea["ratio"]["rnea"] == pytest.approx(1.0)
    naive = next(r for r in data["results"] if r["scenario"] == "smc_naive")
    assert naive["max_rel_diff_vs_kernel"] <= bench.NAIVE_TOLERANCE
    assert {s["law"] for s in data["savings"]} == {"ID", "SMC"}
    targets = {t["target"]: t for t in data["targets"]}
    assert {"smc_step_over_rnea", "closed_loop_over_rnea_aba", "real_time"} <= set(targets)
    for t in targets.values():
        assert isinstance(t["met"], bool)
    assert data["paper_trip"] is None  # off in --quick
    # written atomically: no temporary file left beside it
    assert [p.name for p in path.parent.iterdir()] == [path.name]


def test_quick_run_prints_the_table(quick: tuple[Path, str]) -> None:
    _, text = quick
    assert "machine:" in text and "pinocchio" in text
    for label in ("rnea (floor)", "aba (floor)", "SMC controller step", "closed-loop step"):
        assert label in text
    assert "targets (this run):" in text
    assert "JSON report:" in text
    assert "a smoke test of the instrument, not a measurement" in text  # --quick says so


def test_report_round_trips_through_the_formatters(quick: tuple[Path, str]) -> None:
    data = json.loads(quick[0].read_text(encoding="utf-8"))
    assert "SMC naive" in bench.format_report(data)
    full = {**data, "config": {**data["config"], "calls": bench.MEASUREMENT_CALLS}}
    assert "not a measurement" not in bench.format_report(full)
    cmp = bench.format_comparison(data, data)
    assert "new/old" in cmp and "1.00" in cmp


def test_script_runs_and_compares(quick: tuple[Path, str], tmp_path: Path) -> None:
    out = tmp_path / "script.json"
    proc = subprocess.run(
        [
            sys.executable,
            str(SCRIPT),
            "--quick",
            "--quiet",
            "--scenarios",
            "smc_kernel",
            "plant",
            "--json",
            str(out),
            "--compare",
            str(quick[0]),
        ],
        capture_output=True,
        text=True,
        timeout=300,
        check=False,
    )
    assert proc.returncode == 0, proc.stderr
    assert "SMC controller step" in proc.stdout
    assert "comparison with" in proc.stdout
    data = json.loads(out.read_text(encoding="utf-8"))
    assert {r["scenario"] for r in data["results"]} == {"rnea", "aba", "smc_kernel", "plant"}
    # targets whose scenario was not run are reported as unknown, not as failed
    loop = next(t for t in data["targets"] if t["target"] == "closed_loop_over_rnea_aba")
    assert loop["met"] is None


def test_quick_is_overridden_by_explicit_options() -> None:
    cfg = bench.config_from_args(parse(["--quick", "--calls", "50", "--robots", "paper,ur5"]))
    assert cfg.calls == 50
    assert cfg.robots == ("paper", "ur5")
    assert cfg.batch == bench.QUICK["batch"]
    assert not cfg.paper_trip
    full = bench.config_from_args(parse([]))
    assert full.calls >= 100_000 and full.robots == bench.DEFAULT_ROBOTS and full.paper_trip


@pytest.mark.parametrize(
    "argv",
    [
        ["--quick", "--quiet", "--robots", "no_such_robot"],
        ["--quick", "--quiet", "--scenarios", "no_such_scenario"],
        ["--quick", "--quiet", "--compare", "/nonexistent/old.json"],
        ["--quick", "--quiet", "--calls", "0"],
    ],
)
def test_bad_options_give_status_2(argv: list[str]) -> None:
    with contextlib.redirect_stderr(io.StringIO()) as err:
        rc, _ = run(argv)
    assert rc == 2
    assert "smcvel-pin bench:" in err.getvalue()


def test_list_scenarios() -> None:
    rc, text = run(["--list"])
    assert rc == 0
    for name in bench.SCENARIOS:
        assert name in text


@pytest.mark.parametrize(
    ("kind", "options"),
    [
        ("id", {}),
        ("id", {"gains": VelocityGains(kv=(10.0, 20.0, 30.0), ki=400.0)}),
        ("smc", {}),
        ("smc", {"law": "reduced", "switching": "sat"}),
        ("smc", {"beta_on": "velocity", "switching": "tanh"}),
    ],
)
def test_naive_baseline_is_the_same_law(kind: str, options: dict[str, object]) -> None:
    setup = bench.load_robot("dd3dof")
    cls = InverseDynamicsVelocityController if kind == "id" else SlidingModeCompensatedController
    ctrl = cls(setup.nominal, **options)  # type: ignore[arg-type]
    assert bench.check_naive(ctrl, setup, 1e-5) <= bench.NAIVE_TOLERANCE


def test_paper_trip_is_reported(monkeypatch: pytest.MonkeyPatch, tmp_path: Path) -> None:
    monkeypatch.setattr(bench, "PAPER_TRIP_DURATION", 0.002)  # the 4 s trip, shortened
    path = tmp_path / "paper.json"
    rc, text = run(
        [
            "--quick",
            "--quiet",
            "--scenarios",
            "smc_kernel",
            "--paper-trip",
            "--paper-trip-repeats",
            "2",
            "--json",
            str(path),
        ]
    )
    assert rc == 0
    assert "paper trip (dd3dof" in text
    paper = json.loads(path.read_text(encoding="utf-8"))["paper_trip"]
    assert paper["repeats"] == 2 and paper["completed"]
    assert all(t["steps"] == 200 for t in paper["trips"])
    assert finite_positive(paper["ratio_rnea_aba"])
    assert {"collections", "ms", "total_ms"} <= set(paper["trips"][0]["gc"])
    mem = paper["memory"]  # measured in a fresh process, on the same (shortened) trip
    assert "error" not in mem, mem
    assert mem["steps"] == 200 and mem["log_rows"] == 3  # t = 0, 1, 2 ms
    assert mem["peak_rss_mb"] >= mem["rss_before_mb"] > 10 and mem["log_mb"] > 0
    assert "memory (one more run, fresh process)" in text


def test_profile_script_runs_a_short_trip(tmp_path: Path) -> None:
    pytest.importorskip("pyinstrument")  # the dev extra, which `make test` installs
    html = tmp_path / "profile.html"
    proc = subprocess.run(
        [
            sys.executable,
            str(ROOT / "benchmarks" / "profile_trip.py"),
            "--duration",
            "0.01",
            "--html",
            str(html),
        ],
        capture_output=True,
        text=True,
        timeout=300,
        check=False,
    )
    assert proc.returncode == 0, proc.stderr
    assert "1000 steps" in proc.stdout and "chunk_steps" in proc.stdout
    page = html.read_text(encoding="utf-8")
    assert page.lstrip().lower().startswith("<!doctype html")
    # nothing fetched from the web when the page is opened (SVG namespaces are not fetches)
    urls = set(re.findall(r"https?://[\w./-]+", page)) - {"http://www.w3.org/2000/svg"}
    assert not urls, urls


def test_peak_rss_sees_a_large_allocation() -> None:
    code = (
        "import numpy as np; from smcvel_pin.benchmarks import _peak_rss_bytes as p; "
        "b = p(); x = np.ones(16 * 2**20); a = p(); print(b, a)"  # 128 MiB, pages touched
    )
    proc = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    before, after = map(float, proc.stdout.split())
    assert 100 * 2**20 <= after - before <= 200 * 2**20
    assert before > 10 * 2**20
