"""The public API: a sorted __all__ of names that exist; the console script."""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

import smcvel_pin


def test_all_is_sorted_and_importable() -> None:
    assert smcvel_pin.__all__ == sorted(smcvel_pin.__all__)
    for name in smcvel_pin.__all__:
        assert getattr(smcvel_pin, name) is not None, name


def test_every_error_derives_from_the_project_error() -> None:
    for name in smcvel_pin.__all__:
        obj = getattr(smcvel_pin, name)
        if isinstance(obj, type) and issubclass(obj, Exception):
            assert issubclass(obj, smcvel_pin.SmcvelError), name


def test_console_script() -> None:
    exe = Path(sys.executable).parent / "smcvel-pin"  # installed beside the interpreter
    assert exe.is_file(), "the package is installed with its console script"
    out = subprocess.run([str(exe), "--version"], capture_output=True, text=True, check=True)
    assert out.stdout.strip() == f"smcvel-pin {smcvel_pin.__version__}"
