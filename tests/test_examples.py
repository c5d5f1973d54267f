"""The example scripts (the documentation's gallery, examples/plot_*.py) run as a user runs
them (short trips), print what their docstrings say, and write what they promise."""

from __future__ import annotations

import re
import subprocess
import sys
from pathlib import Path

import pandas as pd
import pytest

EXAMPLES = Path(__file__).resolve().parents[1] / "examples"


def run(script: str, *args: str) -> str:
    done = subprocess.run(
        [sys.executable, str(EXAMPLES / script), *args],
        capture_output=True,
        text=True,
        timeout=300,
    )
    assert done.returncode == 0, done.stderr
    return done.stdout


def l2_values(text: str) -> list[float]:
    return [float(x) for x in re.findall(r"L2_T = ([0-9.e+-]+) rad/s", text)]


def test_custom_controller_states_its_trip_and_the_compensation_wins() -> None:
    out = run("plot_custom_controller.py", "--duration", "0.02")
    assert out.splitlines()[0].endswith("T = 0.02 s, h = 1e-05 s")
    pi, smc = l2_values(out)
    assert "gravity + PI" in out and "paper SMC" in out and pi > 10 * smc
    # its docstring: the same numbers on every loop (all digits printed)
    from smcvel_pin.sim import native

    for loop in ("hybrid", "python") if native.available() else ("python",):
        other = run("plot_custom_controller.py", "--duration", "0.02", "--loop", loop)
        assert l2_values(other) == [pi, smc] and f"{loop} loop" in other


def test_custom_controller_offers_only_the_loops_it_can_run() -> None:
    """GravityPI has no native form: "native" is not offered (a one-line usage error, not a
    NativeUnavailableError traceback), and --help says why."""
    done = subprocess.run(
        [sys.executable, str(EXAMPLES / "plot_custom_controller.py"), "--loop", "native"],
        capture_output=True,
        text=True,
        timeout=120,
    )
    assert done.returncode == 2 and "Traceback" not in done.stderr, done.stderr
    assert "argument --loop: invalid choice: 'native'" in done.stderr
    text = " ".join(run("plot_custom_controller.py", "--help").split())
    assert "no native: GravityPI is a Python controller with no C++ form" in text


@pytest.mark.parametrize("script", sorted(p.name for p in EXAMPLES.glob("plot_*.py")))
def test_example_help_keeps_the_docstring_lines(script: str) -> None:
    """The usage line of the docstring stays a line of --help, not run into a paragraph."""
    doc = (EXAMPLES / script).read_text().split('"""')[1]
    usage = next(line.strip() for line in doc.splitlines() if "python examples/" in line)
    lines = [line.strip() for line in run(script, "--help").splitlines()]
    assert usage in lines
    first = doc.strip().splitlines()[0].strip()
    assert first in lines  # the first line ends where the docstring's does


def test_ur5_tracking_writes_logs_and_replays(tmp_path) -> None:  # type: ignore[no-untyped-def]
    out = run("plot_ur5_tracking.py", "--duration", "0.02", "--out", str(tmp_path))
    ident, smc = l2_values(out)
    assert smc < ident and "2000 steps" in out
    for name in ("id", "smc"):
        assert (tmp_path / f"{name}.npz").is_file() and (tmp_path / f"{name}.html").is_file()


def test_inspect_run_prints_short_summaries_and_writes_csv_and_figure(tmp_path) -> None:  # type: ignore[no-untyped-def]
    out = run("plot_inspect_run.py", "--duration", "0.02", "--out", str(tmp_path))
    lines = out.splitlines()
    assert lines[0].startswith("SimulationResult(robot='dd3dof'") and len(lines[0]) < 300
    assert lines[1].startswith("SimulationLog(robot='dd3dof', nv=3, rows=21")
    assert "sliding variable s" in out and "[rad/s]" in out
    table = pd.read_csv(tmp_path / "smc.csv")
    assert table.shape == (21, 55) and (tmp_path / "smc.meta.json").is_file()
    assert (tmp_path / "signals.png").read_bytes()[:4] == b"\x89PNG"


def test_design_gains_prints_what_its_docstring_says() -> None:
    """Run with its defaults (about 6 s): the numbers its docstring states."""
    out = run("plot_design_gains.py")
    doc = (EXAMPLES / "plot_design_gains.py").read_text()
    for figure in ("alpha1 = 335.4 rad/s^2", "delta = 0.9953 rad/s"):
        assert figure in out and figure.replace("\n", " ") in " ".join(doc.split()), figure
    ident, designed = l2_values(out)
    assert (ident, designed) == (0.3255, 0.007386)
    assert "0.3255 rad/s (id) and 0.007386 rad/s (designed)" in " ".join(doc.split())
    assert ident > 30 * designed  # the design's goal at Tc = 1e-3 s


GALLERY = sorted(p.name for p in EXAMPLES.glob("plot_*.py"))


@pytest.mark.parametrize("script", GALLERY)
def test_gallery_script_has_a_title_and_runs_a_short_trip(script: str) -> None:
    """sphinx-gallery's header (a reST title, its underline as long) and a run with a
    short trip that prints an L2_T (design_gains has its own test, at its defaults)."""
    doc = (EXAMPLES / script).read_text().split('"""')[1].strip().splitlines()
    assert len(doc) > 2 and set(doc[1]) == {"="} and len(doc[1]) == len(doc[0]), doc[:2]
    if script == "plot_design_gains.py":
        return
    out = run(script, "--duration", "0.02")
    assert re.search(r"L2(_T)?\b", out) and "nan" not in out.lower(), out


def test_the_gallery_has_at_least_eight_examples() -> None:
    assert len(GALLERY) >= 8, GALLERY


def test_plot_own_law_compiles_two_laws_and_without_numba_gives_the_same_numbers(
    tmp_path: Path,
) -> None:
    """Its two own laws run natively (numba there), beside the built-ins, and the figure is
    written; with numba hidden they run on the Python loop, say so once, same L2_T."""
    pytest.importorskip("numba")
    from smcvel_pin.sim import native

    png = tmp_path / "own.png"
    out = run("plot_own_law.py", "--duration", "0.02", "--out", str(png))
    lines = [line for line in out.splitlines() if "L2_T" in line]
    assert len(lines) == 4 and png.stat().st_size > 0
    own = "native loop" if native.available() else "python loop"
    assert all(own in line for line in lines[:2])
    hidden = (
        "import runpy, sys; sys.modules['numba'] = None; "
        f"sys.argv = ['plot_own_law.py', '--duration', '0.02']; "
        f"runpy.run_path({str(EXAMPLES / 'plot_own_law.py')!r}, run_name='__main__')"
    )
    done = subprocess.run(
        [sys.executable, "-W", "always", "-c", hidden],
        capture_output=True,
        text=True,
        timeout=300,
    )
    assert done.returncode == 0, done.stderr
    assert done.stderr.count("numba is not installed") == 1, done.stderr
    slow = [line for line in done.stdout.splitlines() if "L2_T" in line]
    assert all("python loop" in line for line in slow[:2])
    assert l2_values(done.stdout) == l2_values(out)
