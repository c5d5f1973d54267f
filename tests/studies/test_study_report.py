"""study report: per-controller statistics, the per-plant ratio and where compensation
fails, the ECDF and heatmap figures, and the worst runs re-simulated to the same figures."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pandas as pd
import pytest

from smcvel_pin import cli
from smcvel_pin.exceptions import StudyError
from smcvel_pin.studies import Study, StudySettings, read_rows, report_study, run_study
from smcvel_pin.studies.report import _ratio


@pytest.fixture(scope="module")
def grid_out(tmp_path_factory: pytest.TempPathFactory) -> Path:
    out = tmp_path_factory.mktemp("grid")
    study = Study(
        name="grid",
        controllers={"id": {}, "smc": {"law": "reduced"}},
        grid={"payload": [0.0, 10.0], "inertia_scale": [0.5, 1.0, 1.5]},
        random={"coulomb": {"dist": "uniform", "low": 0.0, "high": 1.0}},
        samples=2,
        settings=StudySettings(duration=0.01),
    )
    run_study(study, out, executor="serial")
    return out


def test_report_statistics_and_figures(grid_out: Path) -> None:
    rep = report_study(grid_out)
    df = read_rows(grid_out)
    smc = df[df["controller"] == "smc"]["L2"]
    s = rep.stats["smc"]
    assert s["runs"] == 12 and s["fraction_diverged"] == 0.0
    assert np.isclose(s["mean"], smc.mean()) and np.isclose(s["median"], smc.median())
    assert np.isclose(s["p95"], np.percentile(smc, 95)) and s["worst"] == smc.max()
    ratios = (
        df[df["controller"] == "id"].set_index("plant")["L2"]
        / df[df["controller"] == "smc"].set_index("plant")["L2"]
    )
    assert np.isclose(rep.ratio["min"], ratios.min())
    assert np.isclose(rep.ratio["median"], ratios.median())
    assert rep.ratio["plants"] == 12
    for name in ("ecdf_L2.png", "heatmap_L2_smc.png", "heatmap_ratio.png", "summary.json"):
        assert (grid_out / "report" / name).is_file(), name
    for label in ("id", "smc"):
        w = rep.worst[label]
        assert w["reproduced"] and w["L2_resimulated"] == w["L2"]
        assert (grid_out / "report" / f"worst_{label}" / "error.png").is_file()
    summary = json.loads((grid_out / "report" / "summary.json").read_text())
    assert summary["stats"]["id"]["runs"] == 12
    text = rep.text()
    assert "L2_T(id) / L2_T(smc) over 12 plants" in text and "reproduced" in text


def test_cli_report_and_its_errors(grid_out: Path, capsys) -> None:  # type: ignore[no-untyped-def]
    code = cli.main(
        ["study", "report", str(grid_out), "--axes", "inertia_scale", "payload", "--no-worst"]
    )
    assert code == 0 and "median" in capsys.readouterr().out
    assert cli.main(["study", "report", str(grid_out), "--axes", "payload", "coulomb"]) == 2
    assert "must be two of the grid axes" in capsys.readouterr().err
    assert cli.main(["study", "report", str(grid_out), "--controller", "pid"]) == 2
    assert "not in the study" in capsys.readouterr().err
    with pytest.raises(StudyError, match="holds no study results"):
        report_study(grid_out / "report")


def test_where_the_compensation_fails() -> None:
    pairs = pd.DataFrame(
        {
            "payload": [0.0, 5.0, 10.0],
            "status": ["ok", "ok", "diverged"],
            "diverged_at": [np.nan, np.nan, 1.25],
            "status_base": ["ok", "ok", "ok"],
            "ratio": [3.0, 0.8, np.nan],
        },
        index=pd.Index([0, 1, 2], name="plant"),
    )
    r = _ratio(pairs, ["payload"])
    assert (r["min"], r["median"], r["max"], r["plants"]) == (0.8, 1.9, 3.0, 2)
    assert [(f["plant"], f["why"]) for f in r["failed"]] == [
        (1, "ratio 0.8 < 1"),
        (2, "the controller diverged at t = 1.25 s"),
    ]
    assert r["failed"][1]["parameters"] == "payload = 10"
    # the compensation diverges on every plant of 12: said, not left out; the list capped
    every = pd.DataFrame(
        {
            "payload": np.arange(12.0),
            "status": ["diverged"] * 12,
            "diverged_at": np.full(12, 0.5),
            "status_base": ["ok"] * 12,
            "ratio": np.full(12, np.nan),
        },
        index=pd.Index(range(12), name="plant"),
    )
    from smcvel_pin.studies.report import StudyReport

    rep = StudyReport("s", Path("out"), 24, 24, "smc", "id", ratio=_ratio(every, ["payload"]))
    text = rep.text()
    assert "L2_T(id) / L2_T(smc): no plant where both finished; the compensation fails on 12" in (
        text
    )
    assert "plant 9:" in text and "plant 10:" not in text and "... and 2 more" in text


FACTORY_MODULE = """
from smcvel_pin import InverseDynamicsVelocityController

def pd_law(nominal, **options):
    return InverseDynamicsVelocityController(nominal)
"""


def test_a_report_that_simulates_nothing_needs_no_factory(tmp_path: Path, monkeypatch) -> None:  # type: ignore[no-untyped-def]
    """The rows of a study of one's own controller are read where its module is not
    importable; only the worst-run re-simulation needs it, and says so."""
    import sys

    (tmp_path / "mylaws.py").write_text(FACTORY_MODULE)
    monkeypatch.syspath_prepend(str(tmp_path))
    out = tmp_path / "out"
    study = Study(
        name="own",
        controllers={"mine": {"type": "mylaws:pd_law"}, "id": {}},
        grid={"payload": [0.0, 5.0]},
        settings=StudySettings(duration=0.005),
    )
    run_study(study, out, executor="serial")
    monkeypatch.syspath_prepend(str(tmp_path / "elsewhere"))
    sys.path.remove(str(tmp_path))
    sys.modules.pop("mylaws")
    rep = report_study(out, worst=False, figures=False)
    assert rep.stats["mine"]["runs"] == 2 and rep.stats["id"]["runs"] == 2
    with pytest.raises(StudyError, match=r"cannot be imported.*--no-worst"):
        report_study(out, figures=False)


def test_a_partial_report_says_which_controllers_have_no_row(tmp_path: Path) -> None:
    out = tmp_path / "out"
    study = Study(
        name="partial",
        controllers={"id": {}, "smc": {}},
        grid={"payload": [0.0, 5.0]},
        settings=StudySettings(duration=0.005),
    )
    run_study(study, out, executor="serial", limit=1)
    text = report_study(out, worst=False, figures=False).text()
    assert "nan" not in text
    assert "no finished run yet" in text
    # strict JSON: what has no value yet is null, not a bare NaN other tools refuse
    summary = (out / "report" / "summary.json").read_text()

    def refuse(constant: str) -> None:
        raise AssertionError(f"summary.json holds {constant}")

    assert json.loads(summary, parse_constant=refuse) and "null" in summary


def test_a_study_with_one_grid_axis_says_why_it_has_no_heatmap(tmp_path: Path) -> None:
    out = tmp_path / "one"
    study = Study(
        name="one_axis",
        controllers={"id": {}, "smc": {}},
        grid={"payload": [0.0, 5.0]},
        settings=StudySettings(duration=0.005),
    )
    run_study(study, out, executor="serial")
    rep = report_study(out, worst=False)
    assert "ecdf_L2.png" in rep.files and not any("heatmap" in f for f in rep.files)
    assert "no heatmaps: they need two grid axes, the study has 1 (payload)" in rep.text()
    assert "over the runs that finished" in rep.text()


class _Boom:
    """A controller whose every step raises (its runs end with status "error")."""

    def __new__(cls, nominal, **options):  # type: ignore[no-untyped-def]
        from smcvel_pin import FloatController

        class Boom(FloatController):
            def step(self, t, q, v, qa, va, ref):  # type: ignore[no-untyped-def]
                raise RuntimeError("boom")

        return Boom(nominal.nv)


def test_the_report_counts_runs_that_ended_in_an_error(tmp_path: Path) -> None:
    from smcvel_pin.studies import register_controller

    register_controller("test-boom", _Boom, replace=True)
    out = tmp_path / "out"
    study = Study(
        name="boom",
        controllers={"boom": {"type": "test-boom"}, "id": {}},
        grid={"payload": [0.0, 5.0]},
        settings=StudySettings(duration=0.002),
    )
    run_study(study, out, executor="serial")
    rep = report_study(out, worst=False, figures=False)
    assert rep.stats["boom"]["errors"] == 2
    line = next(x for x in rep.text().splitlines() if x.startswith("boom "))
    assert line.split()[-1] == "2" and "errors" in rep.text().splitlines()[1]


def test_each_controller_has_its_own_colour() -> None:
    from smcvel_pin.studies.figures import colors

    labels = ["id", "smc", "pi", "bl-smc", "st-smc", "tde", "oracle", *(f"c{k}" for k in range(9))]
    given = colors(labels)
    assert given["id"] == "tab:red" and given["smc"] == "tab:blue"
    assert len(set(given[x] for x in labels[:11])) == 11  # distinct up to eleven controllers
