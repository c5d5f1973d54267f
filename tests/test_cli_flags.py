"""The command line's flags do what they say: ``sweep --law`` honoured (one spelling, with
``--laws`` as an alias), sweep parameters with dashes or underscores, the swept value in
each row's settings, ``paper --help`` with a description and its defaults, every --help
stating each default once, ``design``'s output folder, and ``paper`` writing the new
figures, CSV logs that plain pandas reads, and the versions it ran with."""

from __future__ import annotations

import argparse
import json
import platform
import subprocess
import sys
from collections.abc import Iterator
from pathlib import Path

import numpy as np
import pandas as pd
import pytest

from smcvel_pin import __version__, cli
from smcvel_pin.sim import SimulationLog

SHORT = ["--duration", "0.005", "--quiet"]


def sweep_rows(tmp_path, *argv: str) -> list[dict]:  # type: ignore[no-untyped-def,type-arg]
    js = tmp_path / "sweep.json"
    assert cli.main(["sweep", *argv, *SHORT, "--json", str(js)]) == 0
    data = json.loads(js.read_text())
    rows: list[dict] = data["rows"]  # type: ignore[type-arg]
    assert all(r["parameter"] == data["parameter"] for r in rows)
    return rows


def test_sweep_law_is_honoured_and_runs_once(tmp_path) -> None:  # type: ignore[no-untyped-def]
    rows = sweep_rows(tmp_path, "delta", "--values", "0.01", "0.1", "--law", "reduced")
    assert [(r["law"], r["value"]) for r in rows] == [("reduced", 0.01), ("reduced", 0.1)]
    assert [r["settings"]["smc"]["law"] for r in rows] == ["reduced", "reduced"]
    rows = sweep_rows(tmp_path, "delta", "--values", "0.01")  # default: the experiment's law
    assert [r["law"] for r in rows] == ["paper"]


def test_sweep_laws_is_an_alias_taking_several(tmp_path) -> None:  # type: ignore[no-untyped-def]
    rows = sweep_rows(tmp_path, "delta", "--values", "0.01", "--laws", "paper", "reduced")
    assert [r["law"] for r in rows] == ["paper", "reduced"]


@pytest.mark.parametrize("spelling", ["inertia_scale", "inertia-scale"])
def test_sweep_parameters_take_dashes_or_underscores_and_rows_carry_the_value(
    tmp_path, spelling: str
) -> None:  # type: ignore[no-untyped-def]
    rows = sweep_rows(tmp_path, spelling, "--values", "1.0", "2.0", "--controllers", "id", "smc")
    assert {r["parameter"] for r in rows} == {"inertia_scale"}
    assert [(r["controller"], r["value"]) for r in rows] == [
        ("id", 1.0),
        ("id", 2.0),
        ("smc", 1.0),
        ("smc", 2.0),
    ]
    # each row's settings are its own run's, not the default 1.5
    assert [r["settings"]["inertia_scale"] for r in rows] == [1.0, 2.0, 1.0, 2.0]


def test_sweep_nested_settings_show_the_swept_value(tmp_path) -> None:  # type: ignore[no-untyped-def]
    rows = sweep_rows(tmp_path, "controller-period", "--values", "1e-5", "5e-5")
    assert [r["settings"]["settings"]["controller_period"] for r in rows] == [1e-5, 5e-5]
    rows = sweep_rows(tmp_path, "voltage_limit", "--values", "100", "200")
    assert [r["settings"]["drive"]["voltage_limit"] for r in rows] == [100.0, 200.0]


def test_an_unknown_sweep_parameter_says_what_is_allowed(capsys) -> None:  # type: ignore[no-untyped-def]
    assert cli.main(["sweep", "gravity", *SHORT]) == 2
    err = capsys.readouterr().err
    assert "gravity" in err and "inertia_scale" in err


def test_paper_help_has_a_description_and_shows_the_out_default() -> None:
    done = subprocess.run(
        [sys.executable, "-m", "smcvel_pin.cli", "paper", "--help"],
        capture_output=True,
        text=True,
        timeout=60,
    )
    assert done.returncode == 0, done.stderr
    text = " ".join(done.stdout.split())  # argparse wraps lines
    assert "Run the paper's experiment (Sec. VIII)" in text
    assert "output folder (default: results/paper)" in text


def _parsers(parser: argparse.ArgumentParser) -> Iterator[argparse.ArgumentParser]:
    """``parser`` and all its subcommands' parsers, nested ones included."""
    yield parser
    for action in parser._actions:
        if isinstance(action, argparse._SubParsersAction):
            for sub in action.choices.values():
                yield from _parsers(sub)


def _help_entries(text: str) -> list[str]:
    """A --help text cut into its entries (an option with its help, a heading, a line of
    the description), each on one line: continuation lines are indented deeper than 2."""
    entries: list[str] = []
    for line in text.splitlines():
        if not line.strip():
            continue
        if entries and len(line) - len(line.lstrip()) > 2:
            entries[-1] += " " + line.strip()
        else:
            entries.append(line.strip())
    return entries


def test_every_help_states_each_default_once() -> None:
    parsers = list(_parsers(cli.build_parser()))
    progs = {p.prog for p in parsers}
    assert {"smcvel-pin design", "smcvel-pin study run", "smcvel-pin viz"} <= progs
    for parser in parsers:
        entries = _help_entries(parser.format_help())
        for entry in entries:
            assert "(default: None)" not in entry and "(default: False)" not in entry, entry
            if entry.startswith("-"):  # an option
                assert entry.count("default") <= 1, (parser.prog, entry)
    paper = " ".join(next(p for p in parsers if p.prog == "smcvel-pin paper").format_help().split())
    assert "payload at the tool [kg] (default: 3.0)" in paper
    assert "control period [s] (default: the step)" in paper
    assert "(default: paper)" in paper  # a list default shows its items, not "['paper']"


def test_design_writes_to_results_design_by_default() -> None:
    """Like the other commands (results/paper, results/compare), not the current folder."""
    assert cli.build_parser().parse_args(["design"]).out == Path("results/design")
    assert cli.studies.DESIGN_OUT == Path("results/design")
    design = next(p for p in _parsers(cli.build_parser()) if p.prog == "smcvel-pin design")
    assert "output folder (default: results/design)" in " ".join(design.format_help().split())


def test_paper_writes_the_new_figures_csv_and_the_machine(tmp_path, capsys) -> None:  # type: ignore[no-untyped-def]
    out = tmp_path / "paper"
    argv = ["paper", "--duration", "0.02", "--out", str(out), "--no-html", "--csv", "--quiet"]
    assert cli.main(argv) == 0
    printed = capsys.readouterr().out
    for fig in (
        "fig3_velocity.png",
        "fig4_error_id.png",
        "fig5_error_smc.png",
        "fig_position_error.png",
        "fig_sliding.png",
        "fig_command.png",
        "fig_motor.png",
    ):
        assert (out / fig).read_bytes()[:4] == b"\x89PNG" and fig in printed
    for name in ("id", "smc"):
        table = pd.read_csv(out / f"{name}.csv")  # plain pandas: the right columns
        log = SimulationLog.load(out / f"{name}.npz")
        assert list(table.columns) == log.columns()
        np.testing.assert_allclose(table["error_joint3"], log.error[:, 2], rtol=1e-15)
        meta = json.loads((out / f"{name}.meta.json").read_text())
        assert meta["metadata"]["controller"] == log.metadata["controller"]
    machine = json.loads((out / "summary.json").read_text())["machine"]
    assert machine["smcvel_pin"] == __version__
    assert machine["python"] == platform.python_version()
    for dist, module in (("pinocchio", "pinocchio"), ("numpy", "numpy")):
        assert machine[dist] == __import__(module).__version__
    assert machine["platform"] and machine["processor"]


def test_friction_and_actuator_flags_reach_the_experiment(tmp_path, capsys) -> None:  # type: ignore[no-untyped-def]
    rows = sweep_rows(
        tmp_path,
        "delta",
        "--values",
        "0.01",
        "--coulomb",
        "2",
        "--static",
        "3",
        "--friction",
        "karnopp",
        "--stick-velocity",
        "1e-3",
    )
    s = rows[0]["settings"]
    assert (s["coulomb"], s["static"], s["friction"], s["stick_velocity"]) == (
        2.0,
        3.0,
        "karnopp",
        1e-3,
    )
    rows = sweep_rows(tmp_path, "delta", "--values", "0.01", "--friction", "coulomb")
    assert rows[0]["settings"]["friction"] == "coulomb"
    assert s["motor"]["gear_ratio"] == 1.0 and s["drive"]["current_limit"] is None  # direct
    rows = sweep_rows(tmp_path, "delta", "--values", "0.01", "--robot", "ur5")
    s = rows[0]["settings"]
    assert all(95 < n < 105 for n in s["motor"]["gear_ratio"])  # geared by default
    assert s["drive"]["voltage_limit"] == 48.0 and len(s["drive"]["current_limit"]) == 6
    rows = sweep_rows(
        tmp_path, "delta", "--values", "0.01", "--robot", "ur5", "--actuators", "direct"
    )
    assert rows[0]["settings"]["motor"]["gear_ratio"] == 1.0
    # static below Coulomb: one line, before any run
    assert (
        cli.main(["paper", "--coulomb", "2", "--static", "1", "--out", str(tmp_path / "p"), *SHORT])
        == 2
    )
    assert (
        "static friction 1.0 N m is below its Coulomb friction 2.0 N m" in capsys.readouterr().err
    )
