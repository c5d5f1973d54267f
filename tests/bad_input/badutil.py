"""Helpers of the bad-input battery: the real command line run as a subprocess, the check
of its one-line errors, and edits of the paper arm's URDF."""

from __future__ import annotations

import os
import re
import subprocess
import sys
from collections.abc import Callable
from pathlib import Path

from smcvel_pin.model.robots import paper_arm_urdf

PAPER_URDF = paper_arm_urdf()


def _command() -> list[str]:
    script = Path(sys.executable).with_name("smcvel-pin")
    return [str(script)] if script.is_file() else [sys.executable, "-m", "smcvel_pin.cli"]


def run_cli(*args: str, cwd: Path) -> subprocess.CompletedProcess[str]:
    """The installed ``smcvel-pin`` command with ``args``, in ``cwd``."""
    env = {**os.environ, "MPLBACKEND": "Agg"}
    return subprocess.run(
        [*_command(), *args], cwd=cwd, env=env, capture_output=True, text=True, timeout=120
    )


def assert_one_line_error(
    proc: subprocess.CompletedProcess[str], *needles: str, status: int = 2
) -> str:
    """Exit status ``status``, one ``smcvel-pin: error: ...`` line naming ``needles``, no
    traceback, nothing on stdout (the work never started)."""
    assert "Traceback" not in proc.stderr, proc.stderr
    lines = proc.stderr.strip().splitlines()
    assert len(lines) == 1, proc.stderr
    line = lines[0]
    assert line.startswith("smcvel-pin: error: "), line
    for needle in needles:
        assert needle in line, (needle, line)
    assert proc.returncode == status, (proc.returncode, line)
    assert proc.stdout == "", proc.stdout
    return line


def sub(pattern: str, repl: str) -> Callable[[str], str]:
    """An edit replacing the first match of ``pattern``."""
    return lambda s: re.sub(pattern, repl, s, count=1)


def urdf_variant(
    folder: Path, name: str, edit: Callable[[str], str], *, whole: bool = False
) -> Path:
    """The paper arm's URDF with ``edit`` applied to link3's ``<inertial>`` (to the whole
    file with ``whole``), written to ``folder/name.urdf``."""
    text = PAPER_URDF.read_text()
    if whole:
        out = edit(text)
    else:
        i = text.index('<link name="link3">')
        j = text.index("</inertial>", i)
        out = text[:i] + edit(text[i:j]) + text[j:]
    path = folder / f"{name}.urdf"
    path.write_text(out)
    return path
