"""The README's quick start and the code of the docs' pages run as written (short trips);
the README stays short and points at what exists."""

from __future__ import annotations

import re
import subprocess
import sys
from pathlib import Path
from typing import Any

import numpy as np
import pytest

ROOT = Path(__file__).resolve().parent.parent


def _python_blocks(text: str) -> list[str]:
    return re.findall(r"```python\n(.*?)```", text, flags=re.S)


def test_quick_start_runs(capsys) -> None:  # type: ignore[no-untyped-def]
    readme = (ROOT / "README.md").read_text(encoding="utf-8")
    marker = readme.index("<!-- quickstart")
    block = _python_blocks(readme[marker:])[0]
    assert len([line for line in block.splitlines() if line.strip()]) == 5  # five lines
    exec(compile(block, "README quick start", "exec"), {})
    out = capsys.readouterr().out
    assert re.match(r"L2_T = [0-9.e-]+ rad/s", out)


def test_custom_controller_block_runs() -> None:
    readme = (ROOT / "README.md").read_text(encoding="utf-8")
    block = next(b for b in _python_blocks(readme) if "class GravityPI" in b)
    block = block.replace("duration=1.0", "duration=0.05")
    ns: dict[str, object] = {}
    exec(compile(block, "README custom controller", "exec"), ns)
    result = ns["result"]
    assert result.completed  # type: ignore[attr-defined]
    # a user controller through the numpy adapter: it runs, and it tracks (loosely)
    assert result.metrics.L2 < 1.0  # type: ignore[attr-defined]
    assert set(result.log.metadata["controller"]) == {"type"}  # type: ignore[attr-defined]


def test_float_kernel_block_matches_the_numpy_controller() -> None:
    page = (ROOT / "docs" / "tutorials" / "own_controller.md").read_text(encoding="utf-8")
    gravity_pi = next(b for b in _python_blocks(page) if "class GravityPI" in b)
    fast = next(b for b in _python_blocks(page) if "class FastGravityPI" in b)
    ns: dict[str, Any] = {}
    exec(compile(gravity_pi.replace("duration=1.0", "duration=0.02"), "README", "exec"), ns)
    exec(compile(fast, "README fast controller", "exec"), ns)
    arm, settings = ns["arm"], ns["SimulationSettings"](duration=0.02)

    def run(cls):  # type: ignore[no-untyped-def]
        plant = ns["Plant"](arm.perturbed(1.5, payload=3.0))
        return ns["simulate"](plant, cls(arm, 400.0, 4000.0), ns["PaperReference"](), settings)

    slow, quick = run(ns["GravityPI"]), run(ns["FastGravityPI"])
    np.testing.assert_allclose(quick.log.command, slow.log.command, rtol=1e-12, atol=1e-9)
    assert quick.metrics.L2 == pytest.approx(slow.metrics.L2, rel=1e-12)
    ctrl = ns["FastGravityPI"](arm, 400.0, 4000.0)  # compute() comes from FloatController
    ctrl.reset(0.0, np.zeros(3), np.zeros(3), 1e-5)
    sample = ns["PaperReference"]().sample(0.1)
    assert np.all(np.isfinite(ctrl.compute(0.1, np.zeros(3), np.zeros(3), sample)))


def test_examples_run(tmp_path) -> None:  # type: ignore[no-untyped-def]
    for script, args in [
        ("plot_custom_controller.py", ["--duration", "0.02"]),
        ("plot_ur5_tracking.py", ["--duration", "0.02", "--out", str(tmp_path)]),
    ]:
        proc = subprocess.run(
            [sys.executable, str(ROOT / "examples" / script), *args],
            capture_output=True,
            text=True,
            timeout=300,
            check=False,
        )
        assert proc.returncode == 0, proc.stderr
        assert "L2_T" in proc.stdout
    assert (tmp_path / "smc.html").is_file() and (tmp_path / "id.npz").is_file()


def test_readme_is_short_and_points_at_what_exists() -> None:
    readme = (ROOT / "README.md").read_text(encoding="utf-8")
    assert len(readme.splitlines()) <= 200
    for path in re.findall(r"\]\(([^)#]+)\)", readme):  # every linked file is there
        assert (ROOT / path).is_file(), path
    assert "make docs" in readme and "docs/_build/html/index.html" in readme
    assert "make paper" in readme and "make test" in readme
    assert "DESIGN" not in readme  # no file a user does not have
    assert (ROOT / "CHANGELOG.md").is_file()


def test_the_commands_of_the_readme_exist() -> None:
    """Every `smcvel-pin <command>` the README shows is a subcommand of the CLI."""
    from smcvel_pin.cli import build_parser

    sub = next(a for a in build_parser()._actions if a.dest == "command")
    readme = (ROOT / "README.md").read_text(encoding="utf-8")
    shell = "".join(re.findall(r"```sh\n(.*?)```", readme, flags=re.S))
    for command in re.findall(r"^smcvel-pin (\w+)", shell, flags=re.M):
        assert command in sub.choices, command


def test_docs_quick_start_is_the_readmes_and_the_robot_block_runs(capsys) -> None:  # type: ignore[no-untyped-def]
    readme = (ROOT / "README.md").read_text(encoding="utf-8")
    quick = _python_blocks(readme[readme.index("<!-- quickstart") :])[0]
    docs = ROOT / "docs"
    assert quick in _python_blocks((docs / "index.md").read_text(encoding="utf-8"))
    assert quick in _python_blocks((docs / "get_started.md").read_text(encoding="utf-8"))
    page = (docs / "tutorials" / "own_robot.md").read_text(encoding="utf-8")
    block = next(b for b in _python_blocks(page) if "for_robot" in b)
    exec(compile(block, "own_robot.md", "exec"), {})
    assert capsys.readouterr().out.startswith("SimulationResult(robot='ur5'")
