"""The package data is found inside the package, and the sdist holds every file that the
build and the package need (`make wheel-check` builds and installs the wheel itself)."""

from __future__ import annotations

import os
import tarfile
from pathlib import Path

import pytest

import smcvel_pin
import smcvel_pin.data as data
from smcvel_pin.exceptions import ModelNotFoundError
from smcvel_pin.model.robots import PAPER_ARM_URDF, paper_arm_urdf
from smcvel_pin.studies import load_study

try:
    import tomllib
except ModuleNotFoundError:  # pragma: no cover - Python 3.10
    import tomli as tomllib

ROOT = Path(__file__).resolve().parents[1]
PACKAGE = Path(smcvel_pin.__file__).resolve().parent


def test_the_shipped_files_are_found_inside_the_package() -> None:
    names = data.shipped_study_names()
    assert names == sorted(p.stem for p in (PACKAGE / "data" / "studies").glob("*.toml"))
    assert {"paper_robustness", "ur5", "montecarlo_100", "montecarlo_1000"} <= set(names)
    for name in names:
        path = data.shipped_study(name)
        assert path is not None and path.parent == PACKAGE / "data" / "studies"
        assert load_study(name).name == name  # by name, from any folder
    assert paper_arm_urdf() == PACKAGE / "data" / "urdf" / PAPER_ARM_URDF
    assert paper_arm_urdf().read_text(encoding="utf-8").lstrip().startswith("<?xml")


@pytest.mark.parametrize("name", ["ur5.toml", "../studies/ur5", "studies/ur5", "", "UR5"])
def test_a_path_or_a_file_name_is_not_a_shipped_study(name: str) -> None:
    assert data.shipped_study(name) is None


def test_an_unknown_shipped_urdf_names_the_shipped_ones() -> None:
    with pytest.raises(ModelNotFoundError, match=r"no shipped URDF 'ur5.urdf' .*dd3dof\.urdf"):
        data.shipped_urdf("ur5.urdf")
    with pytest.raises(ModelNotFoundError, match="no shipped URDF '../urdf/dd3dof.urdf'"):
        data.shipped_urdf("../urdf/dd3dof.urdf")


def test_a_missing_data_folder_is_a_typed_error() -> None:
    with pytest.raises(ModelNotFoundError, match="package data folder 'meshes' is missing"):
        data.data_dir("meshes")


def _needed_files() -> set[str]:
    """The files a build from the sdist reads, and the package's own (its data too)."""
    needed = {"pyproject.toml", "CMakeLists.txt", "README.md"}
    for folder in ("smcvel_pin", "cpp", "cmake"):
        for path in (ROOT / folder).rglob("*"):
            rel = path.relative_to(ROOT)
            if path.is_symlink() or not path.is_file() or "__pycache__" in rel.parts:
                continue
            if rel.name.startswith("_native"):  # a built module, never a source
                continue
            needed.add(rel.as_posix())
    return needed


def test_the_sdist_holds_every_file_the_build_and_the_package_need(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    build = pytest.importorskip("scikit_build_core.build")
    monkeypatch.chdir(ROOT)
    name = build.build_sdist(str(tmp_path))
    with tarfile.open(tmp_path / name) as sdist:
        members = sdist.getnames()
    prefix = name.removesuffix(".tar.gz") + "/"
    files = {m.removeprefix(prefix) for m in members}
    missing = sorted(_needed_files() - files)
    assert not missing, f"the sdist lacks {missing}"
    assert any(f.startswith("smcvel_pin/data/studies/") for f in files)
    assert "smcvel_pin/data/urdf/dd3dof.urdf" in files
    shipped_anyway = [
        f
        for f in files
        if f.split("/")[0] in {".venv", "build", "dist", "results", "test-artifacts"}
        or os.path.basename(f).startswith("_native")
        or f.endswith(".pid")
    ]
    assert not shipped_anyway, f"the sdist holds build products: {shipped_anyway}"
    with open(ROOT / "pyproject.toml", "rb") as f:
        version = tomllib.load(f)["project"]["version"]
    assert name == f"smcvel_pin-{version}.tar.gz"
