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


def test_the_top_level_is_what_a_user_needs() -> None:
    """About 30 names (issue 23): load a robot, the paper's controllers and gains, a trip or
    a batch of trips, the paper's experiment, a study, the root errors; every other public
    name lives in its subpackage and is not repeated here."""
    assert 25 <= len(smcvel_pin.__all__) <= 35, len(smcvel_pin.__all__)
    public = {n for n in vars(smcvel_pin) if not n.startswith("_")}
    subpackages = {"control", "data", "design", "exceptions", "experiments", "model", "sim"}
    subpackages |= {"studies", "viz", "cli"}
    assert public - subpackages <= set(smcvel_pin.__all__), public - set(smcvel_pin.__all__)


def test_every_error_derives_from_the_project_error() -> None:
    import smcvel_pin.exceptions as exceptions

    for name in exceptions.__all__:
        obj = getattr(exceptions, name)
        if isinstance(obj, type) and issubclass(obj, Warning):
            assert issubclass(obj, exceptions.SmcvelWarning), name
        elif isinstance(obj, type) and issubclass(obj, Exception):
            assert issubclass(obj, smcvel_pin.SmcvelError), name


def test_console_script() -> None:
    exe = Path(sys.executable).parent / "smcvel-pin"  # installed beside the interpreter
    assert exe.is_file(), "the package is installed with its console script"
    out = subprocess.run([str(exe), "--version"], capture_output=True, text=True, check=True)
    assert out.stdout.strip() == f"smcvel-pin {smcvel_pin.__version__}"


def test_every_public_exception_is_exported() -> None:
    """Every exception class of the package (raised anywhere) is defined in
    smcvel_pin.exceptions and exported there (the top level keeps the root ones)."""
    import importlib
    import pkgutil

    import smcvel_pin.exceptions as exceptions

    found = {}
    for info in pkgutil.walk_packages(smcvel_pin.__path__, "smcvel_pin."):
        if info.name.rsplit(".", 1)[-1].startswith("_native") or info.name.endswith("__main__"):
            continue
        module = importlib.import_module(info.name)
        for name, obj in vars(module).items():
            if (
                isinstance(obj, type)
                and issubclass(obj, BaseException)
                and obj.__module__.startswith("smcvel_pin")
                and not name.startswith("_")
            ):
                found[name] = obj
    assert {"NativeUnavailableError", "CommandShapeError", "ServerTimeoutError"} <= set(found)
    for name, cls in found.items():
        assert cls.__module__ == "smcvel_pin.exceptions", (name, cls.__module__)
        assert name in exceptions.__all__, name
    assert {"SmcvelError", "InvalidInputError", "SimulationStoppedError"} <= set(smcvel_pin.__all__)
