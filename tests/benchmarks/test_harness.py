"""The benchmark harness (``benchmarks/``): every scenario of the registry runs on tiny trips
and gives positive finite figures, the JSON is pyperf's with the harness' fields, the target
lines are the ratios of the values measured in the same rounds, the figure is a PNG, a bad
command line is one line and exit status 2, and the harness has no import circle.

Only that the instrument works is tested, never how fast anything is (no timing asserts).
"""

from __future__ import annotations

import ast
import contextlib
import io
import math
import statistics
import sys
from pathlib import Path
from typing import Any

import matplotlib.image
import pyperf
import pytest

ROOT = Path(__file__).resolve().parents[2]
sys.path.insert(0, str(ROOT))  # the harness is beside the package

import smcvel_pin  # noqa: E402
from benchmarks import report, run  # noqa: E402
from benchmarks.scenarios import SCENARIOS, Config, largest_arm  # noqa: E402
from smcvel_pin.studies import Study, StudySettings  # noqa: E402

TINY = Config(
    robots=("dd3dof",),
    rounds=3,
    trip=0.002,
    calls=20,
    paper_duration=0.01,
    paper_repeats=2,
    check_repeats=2,
)


def finite_positive(x: Any) -> bool:
    return isinstance(x, float) and math.isfinite(x) and x > 0


def main(argv: list[str]) -> tuple[int, str, str]:
    out, err = io.StringIO(), io.StringIO()
    with contextlib.redirect_stdout(out), contextlib.redirect_stderr(err):
        rc = run.main(argv)
    return rc, out.getvalue(), err.getvalue()


@pytest.fixture(scope="module")
def tiny() -> dict[str, Any]:
    """Every scenario of ``make bench`` on tiny trips."""
    return run.measure(TINY, run.chosen([], quick=False), log=lambda _m: None)


def test_the_registry_runs_every_scenario_on_a_tiny_trip(tiny: dict[str, Any]) -> None:
    arm = largest_arm()
    expected = {f"dd3dof/{w}" for w in ("rnea", "aba", "cxx_floor", "python", "native", "hybrid")}
    expected |= {f"{arm}/cxx_floor", f"{arm}/native"}
    if hasattr(smcvel_pin, "simulate_batch"):
        expected.add("dd3dof/batch")
    else:
        assert tiny["skipped"]["batch"] == "batch: not in this build"
    assert "user_law" in tiny["skipped"] or "dd3dof/user_law" in tiny["values"]
    assert set(tiny["values"]) >= expected and tiny["largest"] == arm
    for name, values in tiny["values"].items():
        assert len(values) == TINY.rounds and all(map(finite_positive, values)), name
    f = tiny["figures"]
    for loop in TINY.paper_loops:
        assert len(f["paper_trip"][loop]["walls_s"]) == TINY.paper_repeats
        assert all(map(finite_positive, f["paper_trip"][loop]["walls_s"]))
        mem = f["memory"][loop]
        assert mem["peak_rss_mb"] >= mem["before_mb"] > 10 and mem["log_rows"] >= 2
    check = f["interleave"]
    assert len(check["sequential"]) == len(check["interleaved"]) == TINY.check_repeats
    assert all(x >= 0 for x in check["spread"].values())
    assert tiny["nv"]["dd3dof"] == 3


def test_the_largest_arm_has_the_most_joints() -> None:
    nv = {n: smcvel_pin.load_robot(n).nv for n in smcvel_pin.model.example_robot_names()}
    assert nv[largest_arm()] == max(nv.values())


def test_targets_are_ratios_of_the_same_rounds() -> None:
    values = {"dd3dof/native": [2.0, 9.0, 3.0], "dd3dof/cxx_floor": [1.0, 6.0, 2.0]}
    values |= {"ur9/native": [1.0, 2.0, 3.0], "ur9/cxx_floor": [1.0, 1.0, 1.0]}
    ran = ["loops", "largest", "batch"]
    rows = {t["key"]: t for t in report.evaluate(values, {"batch": "batch: gone"}, ran, "ur9")}
    assert set(rows) == {"native_floor", "largest_arm", "batch"}  # user_law was not run
    # per round 2, 1.5, 1.5: median 1.5 (the ratio of the medians would be 1.5 too; the mean 1.67)
    assert rows["native_floor"]["value"] == 1.5 and rows["native_floor"]["met"] is False
    assert rows["largest_arm"]["value"] == 2.0 and "ur9" in rows["largest_arm"]["text"]
    assert rows["batch"]["met"] is None and rows["batch"]["why"] == "batch: gone"
    lines = [report.target_line(rows[k]) for k in ("native_floor", "batch")]
    assert lines[0].startswith("[NOT met]") and "1.500x (target <= 1.2x, issue 23)" in lines[0]
    assert lines[1].startswith("[not measured]") and "batch: gone" in lines[1]
    values["dd3dof/native"] = [1.1, 1.1, 1.1]
    (row,) = report.evaluate(values, {}, ["loops"])
    assert row["met"] is True and report.target_line(row).startswith("[met]")
    with pytest.raises(ValueError, match="as many values"):
        report.ratio([1.0, 2.0], [1.0])


def test_make_bench_writes_pyperf_json_a_figure_and_the_target_lines(tmp_path: Path) -> None:
    js, png = tmp_path / "b.json", tmp_path / "b.png"
    argv = ["floor", "loops", "batch", "--rounds", "3", "--trip", "0.002"]
    rc, text, _ = main([*argv, "--json", str(js), "--figure", str(png)])
    assert rc == 0
    suite, extras = report.read_json(js)
    names = set(suite.get_benchmark_names())
    assert {
        f"{r}/{w}" for r in ("dd3dof", "ur5", "panda") for w in ("cxx_floor", "native")
    } <= names
    native = suite.get_benchmark("dd3dof/native")
    assert native.get_unit() == "second" and len(native.get_values()) == 3
    assert "cpu_model_name" in suite.get_metadata()  # pyperf's system metadata
    for key in ("format", "machine", "config", "targets", "skipped", "medians_us", "nv"):
        assert key in extras, key
    assert extras["machine"]["cores"] >= 1 and extras["config"]["rounds"] == 3
    # the printed ratio is the median of the per-round quotients of the stored values
    floor = suite.get_benchmark("dd3dof/cxx_floor").get_values()
    expected = statistics.median(a / b for a, b in zip(native.get_values(), floor, strict=True))
    (row,) = (t for t in extras["targets"] if t["key"] == "native_floor")
    assert row["value"] == pytest.approx(expected, rel=1e-12)
    lines = [x for x in text.splitlines() if x.startswith("[")]
    assert len(lines) == 2  # native_floor and batch: one line per target of what ran
    assert f"{expected:.3f}x" in lines[0]
    head = png.read_bytes()[:8]
    assert head == b"\x89PNG\r\n\x1a\n"
    image = matplotlib.image.imread(png)
    assert image.shape[0] > 100 and image.shape[1] > 100
    assert sorted(p.name for p in tmp_path.iterdir()) == ["b.json", "b.png"]  # no temporaries


def test_the_monte_carlo_measures_the_whole_process_tree(tmp_path: Path) -> None:
    study = Study(
        name="tiny_mc",
        controllers={"smc": {"law": "reduced"}},
        random={"payload": {"dist": "uniform", "low": 0.0, "high": 1.0}},
        samples=2,
        settings=StudySettings(duration=1e-3),
    )
    cfg = Config(robots=("dd3dof",), trip=0.002, study=study, executor="serial")
    out = run.measure(cfg, ["montecarlo"], log=lambda _m: None)
    mc = out["figures"]["montecarlo"]
    assert mc["ran"] == 2 and mc["run_steps"] == 200
    for key in ("wall_s", "end_to_end_s", "per_run_step_us", "floor_us", "ratio"):
        assert finite_positive(float(mc[key])), key
    assert mc["ratio"] == pytest.approx(mc["per_run_step_us"] / mc["floor_us"])
    assert mc["peak_tree_rss_mb"] > 10
    (row,) = out["targets"]
    assert row["key"] == "montecarlo" and row["value"] == mc["ratio"]


def test_a_bad_command_line_is_one_line_and_status_2(capsys: pytest.CaptureFixture[str]) -> None:
    rc, _, err = main(["nonsense"])
    assert rc == 2 and err.count("\n") == 1 and "unknown scenario 'nonsense'" in err
    for bad in (["--rounds", "0"], ["--trip", "x"]):
        with pytest.raises(SystemExit) as exc:
            run.main(bad)
        assert exc.value.code == 2 and "is not allowed" in capsys.readouterr().err
    rc, _, err = main(["montecarlo", "--study", "no_such_study"])
    assert rc == 2 and err.count("\n") == 1 and "no_such_study" in err
    rc, text, _ = main(["--list"])
    assert rc == 0 and all(name in text for name in SCENARIOS)
    assert "montecarlo" not in run.chosen([], quick=False)
    assert set(run.chosen([], quick=True)) < set(run.chosen([], quick=False))


def test_the_harness_has_no_import_circle() -> None:
    here = ROOT / "benchmarks"
    graph: dict[str, set[str]] = {}
    for path in here.glob("*.py"):
        deps = set()
        for node in ast.walk(ast.parse(path.read_text())):
            if isinstance(node, ast.ImportFrom) and node.module:
                mod = node.module.removeprefix("benchmarks").lstrip(".")
                deps |= {mod} if mod else {a.name for a in node.names}
            elif isinstance(node, ast.Import):
                deps |= {a.name.removeprefix("benchmarks.") for a in node.names}
        graph[path.stem] = {d for d in deps if (here / f"{d}.py").exists()} - {path.stem}

    def visit(node: str, seen: tuple[str, ...]) -> None:
        assert node not in seen, f"import circle: {' -> '.join((*seen, node))}"
        for dep in graph[node]:
            visit(dep, (*seen, node))

    for node in graph:
        visit(node, ())
    assert not (here / "legacy.py").exists()


def test_pyperf_reads_every_benchmark_it_wrote(tmp_path: Path) -> None:
    system = report.system_metadata()
    benches = [report.benchmark("x/y", [1e-6, 2e-6], system), report.benchmark("x/z", [3.0], {})]
    path = report.write_json(tmp_path / "s.json", benches, {"format": report.FORMAT})
    suite = pyperf.BenchmarkSuite.load(str(path))
    assert suite.get_benchmark("x/y").median() == pytest.approx(1.5e-6)
    assert report.read_json(path)[1] == {"format": report.FORMAT}
