"""The files shipped inside the package and found by name: the studies that
``smcvel-pin study run NAME``, ``compare --study NAME`` and ``design --study NAME`` read
(``studies/NAME.toml``), and the paper arm's URDF (``urdf/dd3dof.urdf``).

They are found with :mod:`importlib.resources`, so wherever the package is installed: a
wheel, an sdist's build, or an editable install of the source tree (whose ``smcvel_pin/data``
is this folder)."""

from __future__ import annotations

from importlib import resources
from pathlib import Path

from ..exceptions import ModelNotFoundError

STUDY_SUFFIX = ".toml"


def data_dir(part: str) -> Path:
    """The folder ``part`` ("studies" or "urdf") of the package's data, on disk.

    A package with a native extension is installed as files (never imported from a zip), so
    :func:`importlib.resources.files` gives a real folder; anything else is an install this
    package does not support, said in a :class:`ModelNotFoundError`."""
    folder = resources.files(__name__) / part
    if not isinstance(folder, Path) or not folder.is_dir():
        raise ModelNotFoundError(
            f"the package data folder {part!r} is missing: looked in {folder} "
            "(a broken install of smcvel-pin; reinstall it)"
        )
    return folder


def shipped_study_names() -> list[str]:
    """The names of the shipped studies (their files' stems), sorted."""
    return sorted(p.stem for p in data_dir("studies").glob(f"*{STUDY_SUFFIX}") if p.is_file())


def shipped_study(name: str) -> Path | None:
    """The file of the shipped study called ``name`` (e.g. "ur5", "paper_robustness"), or
    None when no shipped study has that name (a path or a file name is never one)."""
    if name not in shipped_study_names():
        return None
    return data_dir("studies") / f"{name}{STUDY_SUFFIX}"


def shipped_urdf(filename: str) -> Path:
    """The shipped URDF file ``filename`` (e.g. "dd3dof.urdf")."""
    folder = data_dir("urdf")
    path = folder / filename
    if filename not in {p.name for p in folder.iterdir()} or not path.is_file():
        shipped = ", ".join(sorted(p.name for p in folder.glob("*.urdf")))
        raise ModelNotFoundError(
            f"no shipped URDF {filename!r} in {folder}; shipped: {shipped or 'none'}"
        )
    return path


__all__ = ["STUDY_SUFFIX", "data_dir", "shipped_study", "shipped_study_names", "shipped_urdf"]
