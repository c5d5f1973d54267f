"""URDFs that are wrong in a way the loader used to hide: a mimic joint, a moving link
without <inertial>, two root links, an absurd mass blamed on another link, a folder given
as the URDF, a reason the parser wrote only on stderr; each named with what is allowed."""

from __future__ import annotations

import warnings
from pathlib import Path

import pytest
from badutil import PAPER_URDF, assert_one_line_error, run_cli, sub, urdf_variant

from smcvel_pin import load_robot
from smcvel_pin.exceptions import ModelError, ModelNotFoundError, ModelWarning


def _whole(tmp_path: Path, name: str, edit) -> Path:  # type: ignore[no-untyped-def]
    return urdf_variant(tmp_path, name, edit, whole=True)


def mimic(tmp_path: Path) -> Path:
    return _whole(
        tmp_path,
        "mimic",
        sub(
            r'(<joint name="joint3" type="revolute">)',
            r'\1<mimic joint="joint2" multiplier="1" offset="0"/>',
        ),
    )


def without_inertial(tmp_path: Path, link: str) -> Path:
    text = PAPER_URDF.read_text()
    i = text.index(f'<link name="{link}">')
    k = text.index("<inertial>", i)
    j = text.index("</inertial>", k) + len("</inertial>")
    path = tmp_path / f"no_inertial_{link}.urdf"
    path.write_text(text[:k] + text[j:])
    return path


def test_a_mimic_joint_is_refused_by_name(tmp_path: Path) -> None:
    with pytest.raises(ModelError) as info:
        load_robot(mimic(tmp_path))
    text = str(info.value)
    assert "'joint3' mimics joint 'joint2'" in text and "not supported" in text
    assert "locked_joints=['joint3']" in text  # the way out


def test_a_locked_mimic_joint_loads(tmp_path: Path) -> None:
    arm = load_robot(mimic(tmp_path), locked_joints=["joint3"])
    assert arm.joint_names == ("joint1", "joint2")


def test_cli_a_mimic_joint_is_one_line(tmp_path: Path) -> None:
    proc = run_cli("info", "--robot", str(mimic(tmp_path)), cwd=tmp_path)
    assert_one_line_error(proc, "joint 'joint3' mimics joint 'joint2'", "--locked-joints")


def test_a_moving_link_without_inertial_warns_by_name(tmp_path: Path) -> None:
    path = without_inertial(tmp_path, "link2")
    with pytest.warns(ModelWarning) as caught:
        arm = load_robot(path)
    text = str(caught[0].message)
    assert "link 'link2'" in text and "joint 'joint2'" in text and "massless" in text
    assert arm.nv == 3


def test_a_fixed_link_without_inertial_is_quiet() -> None:
    with warnings.catch_warnings():
        warnings.simplefilter("error", ModelWarning)
        load_robot(PAPER_URDF)  # base_link has no <inertial>: it does not move


def test_cli_a_link_without_inertial_warns_in_one_line(tmp_path: Path) -> None:
    proc = run_cli("info", "--robot", str(without_inertial(tmp_path, "link2")), cwd=tmp_path)
    assert proc.returncode == 0, proc.stderr
    assert "Traceback" not in proc.stderr
    lines = proc.stderr.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("smcvel-pin: warning: "), proc.stderr
    assert "link 'link2'" in lines[0]


def test_the_last_link_without_inertial_warns_then_is_refused(tmp_path: Path) -> None:
    with (
        pytest.warns(ModelWarning, match="link 'link3'"),
        pytest.raises(ModelError, match="joint 'joint3' .*moves no mass"),
    ):
        load_robot(without_inertial(tmp_path, "link3"))


def test_two_root_links_are_named(tmp_path: Path, capfd: pytest.CaptureFixture[str]) -> None:
    path = _whole(tmp_path, "two_roots", sub(r"</robot>", '<link name="stray"/></robot>'))
    with pytest.raises(ModelError) as info:
        load_robot(path)
    text = str(info.value)
    assert "2 root links" in text and "'base_link'" in text and "'stray'" in text
    assert capfd.readouterr().err == ""  # nothing on the parser's stderr


def test_the_parsers_reason_is_in_the_message(
    tmp_path: Path, capfd: pytest.CaptureFixture[str]
) -> None:
    text = PAPER_URDF.read_text()
    i = text.index('<joint name="joint3"')
    path = tmp_path / "bad_parent.urdf"
    path.write_text(
        text[:i] + text[i:].replace('<parent link="link2"/>', '<parent link="nope"/>', 1)
    )
    with pytest.raises(ModelError) as info:
        load_robot(path)
    assert "parent link [nope] of joint [joint3] not found" in str(info.value)
    assert "Failed to build tree" not in capfd.readouterr().err


def test_cli_the_parsers_reason_is_one_line(tmp_path: Path) -> None:
    text = PAPER_URDF.read_text()
    i = text.index('<joint name="joint3"')
    path = tmp_path / "bad_parent.urdf"
    path.write_text(
        text[:i] + text[i:].replace('<parent link="link2"/>', '<parent link="nope"/>', 1)
    )
    proc = run_cli("info", "--robot", str(path), cwd=tmp_path)
    assert_one_line_error(proc, "bad_parent.urdf", "parent link [nope] of joint [joint3]")


@pytest.mark.parametrize(
    ("edit", "needle"),
    [
        (sub(r'<mass value="100.0"/>', '<mass value="1e300"/>'), "mass 1e+300 kg"),
        (sub(r'izz="[^"]*"', 'izz="1e300"'), "inertia entry of 1e+300"),
    ],
    ids=["mass", "inertia"],
)
def test_an_absurd_link_is_blamed_on_itself(tmp_path: Path, edit, needle: str) -> None:  # type: ignore[no-untyped-def]
    """link3's absurd value: the error names link3 (it used to load, or to blame another)."""
    with pytest.raises(ModelError) as info:
        load_robot(urdf_variant(tmp_path, "absurd", edit))
    text = str(info.value)
    assert "link 'link3'" in text and needle in text and "at most 1e+09" in text
    assert "link1" not in text and "link2" not in text


def test_a_folder_given_as_the_urdf_is_called_a_folder(tmp_path: Path) -> None:
    (tmp_path / "arm.urdf").write_text(PAPER_URDF.read_text())
    with pytest.raises(ModelNotFoundError) as info:
        load_robot(tmp_path)
    text = str(info.value)
    assert "is a folder, not a URDF file" in text and "arm.urdf" in text
    assert "does not exist" not in text


def test_cli_a_folder_as_robot_is_one_line(tmp_path: Path) -> None:
    folder = tmp_path / "robots.urdf"  # a folder whose name looks like a URDF's
    folder.mkdir()
    proc = run_cli("info", "--robot", str(folder), cwd=tmp_path)
    assert_one_line_error(proc, "is a folder, not a URDF file")


def test_a_file_whose_root_is_not_robot(tmp_path: Path) -> None:
    path = tmp_path / "model.urdf"
    path.write_text('<?xml version="1.0"?><sdf version="1.6"><model name="m"/></sdf>')
    with pytest.raises(ModelError, match=r"root element is <sdf>, a URDF's is <robot>"):
        load_robot(path)


def test_cli_a_folder_without_the_suffix_is_called_a_folder(tmp_path: Path) -> None:
    """``--robot my_arm/`` (the folder that holds the URDF) is not an "unknown robot"."""
    folder = tmp_path / "my_arm"
    folder.mkdir()
    (folder / "arm.urdf").write_text(PAPER_URDF.read_text())
    proc = run_cli("info", "--robot", str(folder), cwd=tmp_path)
    assert_one_line_error(proc, "is a folder, not a URDF file", "arm.urdf")
