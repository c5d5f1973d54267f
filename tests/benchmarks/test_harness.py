"""The benchmark harness (``benchmarks/``): it runs in a tiny configuration, writes pyperf
JSON that reads back and compares, its naive baseline is the library's law, and a bad
option is one line and exit status 2.

Only that the instrument works is tested, never how fast anything is (no timing asserts).
"""

from __future__ import annotations

import contextlib
import io
import json
import math
import re
import subprocess
import sys
from pathlib import Path
from typing import Any

import pyperf
import pytest

sys.path.insert(0, str(Path(__file__).resolve().parents[2]))  # the harness is beside the package

from benchmarks import legacy, run
from benchmarks.config import QUICK, BenchConfig, BenchError
from benchmarks.measure import run_benchmark
from benchmarks.naive import (
    NAIVE_TOLERANCE,
    NaiveSlidingModeController,
    check_naive,
    naive_twin,
)
from benchmarks.report import (
    REPORT_FORMAT,
    evaluate_targets,
    find,
    format_comparison,
    format_report,
    read_report,
)
from benchmarks.scenarios import (
    SCENARIOS,
    Unavailable,
    closed_loop_trip,
    default_scenarios,
    load_setup,
    scenario,
)
from smcvel_pin import (
    InverseDynamicsVelocityController,
    RobotModel,
    SlidingModeCompensatedController,
    VelocityGains,
)

ROOT = Path(__file__).resolve().parents[2]
RUN = ROOT / "benchmarks" / "run.py"


def main(argv: list[str]) -> tuple[int, str, str]:
    """run.py's main in this process: (status, stdout, stderr)."""
    out, err = io.StringIO(), io.StringIO()
    with contextlib.redirect_stdout(out), contextlib.redirect_stderr(err):
        rc = run.main(argv)
    return rc, out.getvalue(), err.getvalue()


@pytest.fixture(scope="module")
def quick(tmp_path_factory: pytest.TempPathFactory) -> tuple[Path, str]:
    path = tmp_path_factory.mktemp("bench") / "quick.json"
    rc, text, err = main(["--quick", "--quiet", "--json", str(path)])
    assert rc == 0, err
    return path, text


def finite_positive(x: object) -> bool:
    return isinstance(x, float) and math.isfinite(x) and x > 0


def test_quick_run_writes_pyperf_json(quick: tuple[Path, str]) -> None:
    path, _ = quick
    suite = pyperf.BenchmarkSuite.load(str(path))  # pyperf's own format
    names = set(suite.get_benchmark_names())
    paper = ("paper_trip", "paper_trip_native")
    # skipped when the extension is off
    native = ("cxx_floor", "closed_loop_native", "closed_loop_hybrid")
    expected = {f"dd3dof/{s}" for s in default_scenarios() if s not in paper}
    assert names - {f"dd3dof/{s}" for s in native} == expected - {f"dd3dof/{s}" for s in native}
    smc = suite.get_benchmark("dd3dof/smc_step")
    assert smc.get_unit() == "second" and smc.get_nrun() == BenchConfig.quick_config().rounds
    assert finite_positive(smc.get_metadata()["ratio_rnea"])
    assert "cpu_model_name" in suite.get_metadata()  # pyperf's system metadata
    data = read_report(path).data
    assert data["format"] == REPORT_FORMAT and data["smoke"]
    assert list(data["robots"]) == ["dd3dof"] and data["robots"]["dd3dof"]["nv"] == 3
    cfg = data["config"]
    for r in data["results"]:
        assert finite_positive(r["median_us"]), r
        assert r["min_us"] <= r["median_us"] <= r["p95_us"] <= r["p99_us"]
        for floor in ("rnea", "aba", "rnea+aba"):
            assert finite_positive(r["ratio"][floor]), (r["scenario"], floor)
        if r["kind"] == "trip":
            assert r["trips"] == cfg["trip_repeats"] and r["all_trips_completed"]
            assert r["calls"] == cfg["trip_repeats"] * round(cfg["trip_duration"] / cfg["step"])
        else:
            assert r["calls"] >= cfg["calls"]
            assert len(r["round_median_us"]) == cfg["rounds"]
    assert find(data, "dd3dof", "rnea")["ratio"]["rnea"] == pytest.approx(1.0)  # type: ignore[index]
    naive = find(data, "dd3dof", "smc_naive")
    assert naive is not None and naive["max_rel_diff_vs_library"] <= NAIVE_TOLERANCE
    assert {s["law"] for s in data["savings"]} == {"ID", "SMC"}
    assert [p.name for p in path.parent.iterdir()] == [path.name]  # atomic: no temporary left


def test_a_smoke_run_judges_no_target(quick: tuple[Path, str]) -> None:
    _, text = quick
    for label in ("rnea (floor)", "aba (floor)", "SMC controller step", "closed-loop step"):
        assert label in text
    assert "SMOKE RUN" in text and "targets: not judged (smoke run)" in text
    assert "[met" not in text and "NOT met" not in text
    data = read_report(quick[0]).data
    assert data["targets"] and all(t["met"] is None for t in data["targets"])
    # the same figures as a measurement are judged (a fact either way, never asserted)
    measured = {**data, "smoke": False}
    assert all(isinstance(t["met"], bool) for t in evaluate_targets(measured))
    assert "targets (this run; measured, not asserted):" in format_report(measured)


def test_comparison_with_itself_and_with_pyperf(quick: tuple[Path, str]) -> None:
    data = read_report(quick[0]).data
    cmp = format_comparison(data, data)
    assert "new/old" in cmp and "1.00" in cmp and "not judged" in cmp
    proc = subprocess.run(
        [sys.executable, "-m", "pyperf", "compare_to", str(quick[0]), str(quick[0])],
        capture_output=True,
        text=True,
        check=False,
    )
    assert proc.returncode == 0, proc.stderr
    rc, text, err = main(["--load", str(quick[0]), "--compare", str(quick[0])])  # no measuring
    assert rc == 0, err
    assert "SMC controller step" in text and "comparison with" in text


def legacy_report() -> dict[str, Any]:
    """A small report of the harness before the restructure ("smcvel-pin bench 1")."""

    def row(scenario: str, label: str, floor: str, us: float, ratio: float) -> dict[str, Any]:
        return {
            "robot": "dd3dof",
            "nv": 3,
            "scenario": scenario,
            "label": label,
            "kind": "call",
            "floor": floor,
            "median_us": us,
            "p95_us": us,
            "p99_us": us,
            "ratio": {"rnea": ratio, "aba": ratio / 2, "rnea+aba": ratio / 3},
            "round_median_us": [us, us],
        }

    loop = row("closed_loop", "closed-loop step (simulate)", "rnea+aba", 5.19, 9.45)
    loop.update(kind="trip", trip_wall_per_step_us=[5.19, 5.2])
    trip = {"steps": 400000, "wall_s": 2.06, "per_step_us": 5.14, "rnea_us": 0.6, "aba_us": 1.05}
    return {
        "format": legacy.LEGACY_FORMAT,
        "created": "2026-12-13T22:53:12+00:00",
        "machine": {"cpu": "old cpu"},
        "config": {"calls": 100000, "batch": 16, "step": 1e-5, "trip_duration": 0.2},
        "robots": {"dd3dof": {"nv": 3}},
        "results": [
            row("rnea", "rnea (floor)", "rnea", 0.59, 1.0),
            row("aba", "aba (floor)", "aba", 1.05, 1.78),
            row("smc_kernel", "SMC controller step", "rnea", 1.7, 2.86),
            loop,
        ],
        "paper_trip": {
            "duration_s": 4.0,
            "step_s": 1e-5,
            "repeats": 1,
            "trips": [trip],
            "wall_s": 2.06,
            "per_step_us": 5.14,
            "ratio_rnea_aba": 3.11,
            "faster_than_real_time": True,
        },
    }


def test_compare_reads_the_old_format(quick: tuple[Path, str], tmp_path: Path) -> None:
    old = tmp_path / "old.json"
    old.write_text(json.dumps(legacy_report()), encoding="utf-8")
    data = read_report(old).data
    assert data["converted_from"] == legacy.LEGACY_FORMAT
    assert find(data, "dd3dof", "smc_step") is not None  # renamed from smc_kernel
    paper = find(data, "dd3dof", "paper_trip")
    assert paper is not None and paper["ratio"]["rnea+aba"] == 3.11
    cmp = format_comparison(read_report(quick[0]).data, data, "old.json")
    assert "closed-loop step (simulate)" in cmp and "SMC controller step" in cmp
    assert "2.86" in cmp and "3.15" in cmp  # the old ratios, to the floor of each row
    # the converter: pyperf JSON that this harness and pyperf both read
    conv = tmp_path / "old_pyperf.json"
    assert legacy.main([str(old), str(conv)]) == 0
    assert read_report(conv).data["results"] == data["results"]
    names = pyperf.BenchmarkSuite.load(str(conv)).get_benchmark_names()
    assert "dd3dof/closed_loop" in names and "dd3dof/paper_trip" in names


def test_compare_option_of_the_script(tmp_path: Path) -> None:
    old = tmp_path / "old.json"
    old.write_text(json.dumps(legacy_report()), encoding="utf-8")
    argv = ["--quick", "--quiet", "--scenarios", "closed_loop", "--compare", str(old)]
    rc, text, err = main(argv)
    assert rc == 0, err
    assert "comparison with" in text and "smcvel-pin bench 1" in text
    assert "regression target: not judged" in text  # a smoke run is compared


@pytest.mark.parametrize(
    ("argv", "named"),
    [
        (["--step", "0"], ["--step", "'0'"]),
        (["--calls", "-5"], ["--calls", "'-5'"]),
        (["--batch", "two"], ["--batch", "'two'"]),
        (["--trip-duration", "1.5e-5"], ["trip_duration", "1.5e-05"]),
        (["--robots", "no_such_robot"], ["no_such_robot"]),
        (["--scenarios", "no_such_scenario"], ["no_such_scenario"]),
        (["--exclude", "no_such_scenario"], ["no_such_scenario"]),
        (["--compare", "/nonexistent/old.json"], ["/nonexistent/old.json"]),
        (["--frobnicate"], ["--frobnicate"]),
    ],
)
def test_bad_options_are_one_line_and_status_2(argv: list[str], named: list[str]) -> None:
    rc, out, err = main(["--quick", "--quiet", *argv])
    assert rc == 2 and not out
    assert len(err.strip().splitlines()) == 1, err
    assert err.startswith("run.py: error:")
    for word in named:
        assert word in err


def test_bad_option_from_the_shell_has_no_traceback() -> None:
    proc = subprocess.run(
        [sys.executable, str(RUN), "--calls", "-5"], capture_output=True, text=True, check=False
    )
    assert proc.returncode == 2 and not proc.stdout
    assert proc.stderr.strip().splitlines() == [
        "run.py: error: argument --calls: '-5' is not allowed: it must be an integer >= 1"
    ]


def test_config_checks_name_the_value() -> None:
    with pytest.raises(BenchError, match=r"calls = 0 is not allowed"):
        BenchConfig(calls=0)
    with pytest.raises(BenchError, match=r"step = -1 is not allowed"):
        BenchConfig(step=-1)
    cfg = run.config_from_args(run.build_parser().parse_args(["--quick", "--calls", "50"]))
    assert cfg.calls == 50 and cfg.batch == QUICK["batch"] and cfg.smoke
    assert "paper_trip" in cfg.exclude
    full = run.config_from_args(run.build_parser().parse_args([]))
    assert full.calls >= 100_000 and not full.smoke and "paper_trip" not in full.exclude


def test_list_scenarios() -> None:
    rc, text, _ = main(["--list"])
    assert rc == 0
    for name in SCENARIOS:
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
def test_naive_baseline_is_the_library_law(
    arm: RobotModel, kind: str, options: dict[str, Any]
) -> None:
    rs = load_setup("dd3dof")
    if kind == "id":
        ctrl: Any = InverseDynamicsVelocityController(arm, **options)
    else:
        ctrl = SlidingModeCompensatedController.paper(arm, **options)
    assert check_naive(ctrl, rs.q0, rs.q, rs.v, rs.ref, 1e-5) <= NAIVE_TOLERANCE
    twin = naive_twin(ctrl)
    assert twin.describe() == ctrl.describe()
    assert type(twin).__mro__[2] is type(ctrl)  # the library's class, not a re-implementation


def test_naive_baseline_overrides_only_the_dynamics() -> None:
    abc = {"__abstractmethods__", "_abc_impl"}
    own = set(vars(NaiveSlidingModeController)) - {"__doc__", "__module__", "__qualname__", *abc}
    mixin = set(vars(NaiveSlidingModeController.__mro__[1])) - {
        "__doc__",
        "__module__",
        "__qualname__",
        "__dict__",
        "__weakref__",
        "__annotations__",
    }
    assert not own and mixin == {"__init__", "torque_for"}
    assert NaiveSlidingModeController.step is SlidingModeCompensatedController.step


def test_a_new_scenario_is_one_function() -> None:
    @scenario("test_id_loop", "closed-loop step (ID, simulate)", kind="trip", floor="rnea+aba")
    def id_loop(rs: Any, cfg: BenchConfig) -> Any:
        return closed_loop_trip(rs, cfg, InverseDynamicsVelocityController(rs.nominal))

    @scenario("test_missing", "a backend not built here", default=False)
    def missing(rs: Any, cfg: BenchConfig) -> Any:
        raise Unavailable("not built")

    try:
        cfg = BenchConfig.quick_config(scenarios=("test_id_loop", "test_missing"))
        data = run_benchmark(cfg).data
    finally:
        SCENARIOS.pop("test_id_loop")
        SCENARIOS.pop("test_missing")
    row = find(data, "dd3dof", "test_id_loop")
    assert row is not None and row["trips"] == QUICK["trip_repeats"]
    skipped = {"robot": "dd3dof", "scenario": "test_missing", "reason": "not built"}
    assert data["skipped"] == [skipped]


def test_paper_trip_and_its_memory(tmp_path: Path) -> None:
    path = tmp_path / "paper.json"
    argv = ["--quick", "--quiet", "--scenarios", "paper_trip", "--paper-trip-duration", "0.002"]
    rc, text, err = main([*argv, "--paper-trip-repeats", "2", "--json", str(path)])
    assert rc == 0, err
    assert "paper trip (dd3dof" in text and "memory (one more run, fresh process)" in text
    report = read_report(path)
    paper = find(report.data, "dd3dof", "paper_trip")
    assert paper is not None
    once = paper["once"]
    assert once["repeats"] == 2 and once["completed"]
    assert all(r["steps"] == 200 for r in once["runs"])
    assert finite_positive(once["ratio_rnea_aba"])
    assert {"collections", "total_ms"} <= set(once["runs"][0]["gc"])
    mem = once["memory"]  # measured in a fresh process, on the same (shortened) trip
    assert "error" not in mem, mem
    assert mem["steps"] == 200 and mem["log_rows"] == 3  # t = 0, 1, 2 ms
    assert mem["peak_rss_mb"] >= mem["rss_before_mb"] > 10 and mem["log_mb"] > 0
    rss = next(b for b in report.benchmarks if b.get_name() == "dd3dof/paper_trip_peak_rss")
    assert rss.get_unit() == "byte"


def test_peak_rss_sees_a_large_allocation() -> None:
    code = (
        f"import sys; sys.path.insert(0, {str(ROOT)!r}); import numpy as np; "
        "from benchmarks.memory import peak_rss_bytes as p; "
        "b = p(); x = np.ones(16 * 2**20); a = p(); print(b, a)"  # 128 MiB, pages touched
    )
    proc = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    before, after = map(float, proc.stdout.split())
    assert 100 * 2**20 <= after - before <= 200 * 2**20
    assert before > 10 * 2**20


def test_profile_script_runs_a_short_trip(tmp_path: Path) -> None:
    pytest.importorskip("pyinstrument")  # the dev extra, which `make test` installs
    from benchmarks import profile_trip

    html = tmp_path / "profile.html"
    out = io.StringIO()
    with contextlib.redirect_stdout(out):
        rc = profile_trip.main(["--duration", "0.01", "--html", str(html)])
    assert rc == 0
    assert "1000 steps" in out.getvalue() and "chunk_steps" in out.getvalue()
    page = html.read_text(encoding="utf-8")
    assert page.lstrip().lower().startswith("<!doctype html")
    # nothing fetched from the web when the page is opened (SVG namespaces are not fetches)
    urls = set(re.findall(r"https?://[\w./-]+", page)) - {"http://www.w3.org/2000/svg"}
    assert not urls, urls
