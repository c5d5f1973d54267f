"""Figures: no backend forced on import, the paper's files, result.plot(signals=[...]),
joint names on the axes, legends off the data, the reference on top, the ±δ band."""

from __future__ import annotations

import subprocess
import sys

import numpy as np
import pytest
from matplotlib.figure import Figure

from smcvel_pin.exceptions import InvalidInputError, UnknownNameError
from smcvel_pin.experiments import PaperExperiment, run_paper_experiment
from smcvel_pin.experiments.paper import Run
from smcvel_pin.sim import SimulationLog
from smcvel_pin.viz import plots

PNG = b"\x89PNG\r\n\x1a\n"


@pytest.fixture(scope="module")
def runs() -> dict[str, Run]:
    return run_paper_experiment(PaperExperiment().replace(**{"settings.duration": 0.05}))


@pytest.fixture(scope="module")
def logs(runs: dict[str, Run]) -> dict[str, SimulationLog]:
    return {name: run.result.log for name, run in runs.items()}


def test_importing_the_figures_forces_no_backend() -> None:
    code = (
        "import sys, matplotlib; import smcvel_pin.viz.plots; "
        "from smcvel_pin.sim import SimulationLog; SimulationLog.plot; "
        "assert 'matplotlib.pyplot' not in sys.modules, 'pyplot imported'; "
        "assert matplotlib.rcParams._get_backend_or_none() is None, 'a backend was set'"
    )
    done = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True)
    assert done.returncode == 0, done.stderr


def _rows(fig: Figure) -> list[list]:  # type: ignore[type-arg]
    """The figure's axes as rows (joints) of columns."""
    axes = fig.get_axes()
    tops = sorted({round(a.get_position().y0, 3) for a in axes}, reverse=True)
    rows = [[a for a in axes if round(a.get_position().y0, 3) == y] for y in tops]
    return [sorted(r, key=lambda a: a.get_position().x0) for r in rows]


def _legend_is_off_the_data(fig: Figure) -> None:
    assert fig.legends, "no figure legend"
    assert all(ax.get_legend() is None for ax in fig.get_axes()), "a legend inside an axes"
    fig.canvas.draw()
    box = fig.legends[0].get_window_extent()
    for ax in fig.get_axes():
        assert not box.overlaps(ax.get_window_extent()), "the legend covers an axes"


def test_paper_figures_are_all_written(logs: dict[str, SimulationLog], tmp_path) -> None:  # type: ignore[no-untyped-def]
    written = plots.paper_figures(logs, tmp_path)
    assert sorted(written) == sorted(
        [
            "fig3_velocity.png",
            "fig4_error_id.png",
            "fig5_error_smc.png",
            "fig_position_error.png",
            "fig_sliding.png",
            "fig_command.png",
            "fig_motor.png",
        ]
    )
    for name, path in written.items():
        data = path.read_bytes()
        assert data[:8] == PNG and len(data) > 10_000, name
    assert sorted(p.name for p in tmp_path.iterdir()) == sorted(written)  # no temporaries


def test_velocity_figure_names_the_joints_and_draws_the_reference_on_top(
    logs: dict[str, SimulationLog],
) -> None:
    fig = plots.velocity_figure(logs)
    rows = _rows(fig)
    assert len(rows) == 3 and all(len(r) == 1 for r in rows)
    for j, (ax,) in enumerate(rows):
        assert ax.get_ylabel() == f"joint{j + 1}\n[rad/s]"
        lines = {line.get_label(): line for line in ax.get_lines()}
        ref = lines[r"reference $\dot q_d$"]
        np.testing.assert_array_equal(ref.get_ydata(), logs["id"].v_ref[:, j])
        responses = [lines["inverse dynamics"], lines["ID + sliding-mode compensation"]]
        assert all(ref.get_zorder() > r.get_zorder() for r in responses)
        assert ref.get_linestyle() == "--" and ref.get_color() == "k"
        assert all(r.get_linewidth() > ref.get_linewidth() for r in responses)
    assert rows[-1][0].get_xlabel() == "t [s]"
    _legend_is_off_the_data(fig)


def test_the_sliding_figure_shades_the_boundary_layer(logs: dict[str, SimulationLog]) -> None:
    log = logs["smc"]
    fig = plots.sliding_figure(log)
    assert "0.001 rad/s" in fig.get_suptitle()
    for j, (ax,) in enumerate(_rows(fig)):
        (s,) = [line for line in ax.get_lines() if line.get_label() == "$s$"]
        np.testing.assert_array_equal(s.get_ydata(), log.signals["s"][:, j])
        (band,) = ax.patches  # axhspan: a rectangle from -δ to δ
        assert band.get_label().startswith("boundary layer")
        assert (band.get_y(), band.get_y() + band.get_height()) == pytest.approx((-1e-3, 1e-3))
        edges = sorted(
            line.get_ydata()[0] for line in ax.get_lines() if line.get_linestyle() == "--"
        )
        assert edges == [-0.001, 0.001]
    _legend_is_off_the_data(fig)
    id_log = logs["id"]
    with pytest.raises(UnknownNameError, match="unknown signal 's'"):
        plots.sliding_figure(id_log)


def test_position_error_and_motor_figures(logs: dict[str, SimulationLog]) -> None:
    fig = plots.position_error_figure(logs)
    rows = _rows(fig)
    assert [len(r) for r in rows] == [2, 2, 2]
    for j, row in enumerate(rows):
        for ax, name in zip(row, ("id", "smc"), strict=True):
            line = ax.get_lines()[0]
            np.testing.assert_array_equal(
                line.get_ydata(), logs[name].q[:, j] - logs[name].q_ref[:, j]
            )
        assert row[0].get_ylabel() == f"joint{j + 1}\n[rad]" and row[1].get_ylabel() == "[rad]"
    fig = plots.motor_figure(logs)
    rows = _rows(fig)
    assert rows[0][0].get_title() == "armature current $i$"
    assert rows[1][0].get_ylabel() == "joint2\n[A]" and rows[1][1].get_ylabel() == "[V]"
    currents = [line.get_ydata() for line in rows[2][0].get_lines()]
    np.testing.assert_array_equal(currents[1], logs["smc"].current[:, 2])
    _legend_is_off_the_data(fig)


def test_result_plot_draws_the_chosen_signals_per_joint(runs: dict[str, Run]) -> None:
    result = runs["smc"].result
    fig = result.plot(signals=["error", "s", "current"])
    assert isinstance(fig, Figure)
    rows = _rows(fig)
    assert [len(r) for r in rows] == [2, 2, 2]  # rad/s: error and s; A: current
    for j, (speed, amps) in enumerate(rows):
        labels = [line.get_label() for line in speed.get_lines() if not line.get_label()[0] == "_"]
        assert labels[0].startswith("error") and labels[1].startswith("s:")
        assert speed.get_ylabel() == f"joint{j + 1}\n[rad/s]" and amps.get_ylabel() == "[A]"
        np.testing.assert_array_equal(amps.get_lines()[0].get_ydata(), result.log.current[:, j])
        assert speed.patches, "the ±δ band is missing next to s"
    _legend_is_off_the_data(fig)
    one = result.log.plot("signal_v")  # the controller's v (eq. 5), not q̇
    np.testing.assert_array_equal(
        _rows(one)[0][0].get_lines()[0].get_ydata(), result.log.signals["v"][:, 0]
    )
    assert _rows(one)[0][0].get_ylabel() == "joint1\n[rad/s²]"
    assert len(_rows(result.plot())) == 3  # default: the velocity error


def test_result_plot_refuses_unknown_names(runs: dict[str, Run]) -> None:
    result = runs["id"].result
    with pytest.raises(UnknownNameError, match="unknown signal 's'; this log has: q, v, q_ref"):
        result.plot(signals=["error", "s"])
    with pytest.raises(InvalidInputError, match="signals is empty"):
        result.plot(signals=[])


def test_a_figure_shows_itself_in_a_notebook(runs: dict[str, Run]) -> None:
    """IPython displays the returned figure as PNG without pyplot or a chosen backend."""
    from IPython.core.interactiveshell import InteractiveShell

    fig = runs["smc"].result.plot(["s"])
    assert fig._repr_png_()[:8] == PNG
    data, _ = InteractiveShell.instance().display_formatter.format(fig)
    assert data["image/png"][:8] == PNG
