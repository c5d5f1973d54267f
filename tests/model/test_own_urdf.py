"""A researcher's own URDF through every entry point: the arm is known by its file, not by
its name (the paper's references only for the paper's URDF, a log replayed on the arm that
was simulated, a study's relative path read from the study's folder), and a URDF's own
joint friction reaches the true plant in ``paper`` as in studies."""

from __future__ import annotations

import re
import warnings
from pathlib import Path

import numpy as np
import pytest

from smcvel_pin import (
    InverseDynamicsVelocityController,
    PaperExperiment,
    PaperReference,
    Plant,
    RobotModel,
    SimulationSettings,
    SinusoidReference,
    load_robot,
    simulate,
)
from smcvel_pin.exceptions import UnknownNameError
from smcvel_pin.model.robots import paper_arm_urdf, robot_spec
from smcvel_pin.studies import load_study
from smcvel_pin.viz.trajectory import log_trajectory

PAPER_URDF = paper_arm_urdf()


def _copy(folder: Path, name: str, edit=lambda s: s) -> Path:  # type: ignore[no-untyped-def]
    path = folder / name
    path.write_text(edit(PAPER_URDF.read_text()))
    return path


def _meshed(folder: Path) -> Path:
    """The paper arm with its base drawn from a mesh file that does not exist."""
    mesh = '<geometry><mesh filename="package://nowhere/arm.stl"/></geometry>'
    box = '<geometry><box size="0.05 0.05 0.12"/></geometry>'
    return _copy(folder, "meshed.urdf", lambda s: s.replace(box, mesh, 1))


def _longer(text: str) -> str:
    """The paper arm with its last link's tool 0.5 m further out (same robot name)."""
    pattern = r'(<joint name="tool_joint".*?<origin xyz=")([^ ]+)'
    text, n = re.subn(pattern, _shift, text, count=1, flags=re.S)
    assert n == 1
    return text


def _shift(m: re.Match[str]) -> str:
    return m.group(1) + str(float(m.group(2)) + 0.5)


def test_the_paper_arm_is_known_by_its_file(tmp_path: Path) -> None:
    assert load_robot("paper").is_paper_arm
    assert not load_robot("ur5").is_paper_arm
    copy = load_robot(_copy(tmp_path, "dd3dof.urdf"))  # same name, another file
    assert copy.name == "dd3dof" and not copy.is_paper_arm
    exp = PaperExperiment(robot=str(_copy(tmp_path, "mine.urdf")))
    ref, q0 = exp.reference(exp.nominal())
    assert isinstance(ref, SinusoidReference)  # not the paper's, whatever the name
    ref, q0 = PaperExperiment().reference(load_robot("paper"))
    assert isinstance(ref, PaperReference) and not q0.any()


def test_paper_keeps_a_urdfs_own_joint_friction() -> None:
    exp = PaperExperiment(robot="xarm7")  # its URDF: damping 10, 10, 5, 5, 5, 2, 2; friction 1
    nominal = exp.nominal()
    plant = exp.plant(nominal)
    assert plant.viscous == nominal.model.damping.tolist() == [10, 10, 5, 5, 5, 2, 2]
    assert plant.coulomb == [1.0] * 7
    replaced = PaperExperiment(robot="xarm7", viscous=0.5, coulomb=0.0).plant(nominal)
    assert replaced.viscous == [0.5] * 7 and replaced.coulomb == [0.0] * 7
    paper = PaperExperiment().plant(load_robot("paper"))  # the paper: no friction
    assert paper.viscous == [0.0] * 3 and paper.coulomb == [0.0] * 3


def test_a_log_is_replayed_on_the_arm_that_was_simulated(tmp_path: Path) -> None:
    path = _copy(tmp_path, "long.urdf", _longer)
    arm = load_robot(path)
    shipped = load_robot("paper")
    assert arm.name == shipped.name == "dd3dof"
    s = SimulationSettings(duration=0.002)
    log = simulate(
        Plant(arm), InverseDynamicsVelocityController.paper(arm), PaperReference(), s
    ).log
    saved = tmp_path / "run.npz"
    log.save(saved)
    robot = log_trajectory(saved)[0]
    assert robot.urdf_path == str(path.resolve())
    q0 = np.zeros(3)
    assert robot.tool_position(q0)[0] == pytest.approx(shipped.tool_position(q0)[0] + 0.5)
    path.unlink()  # the file is gone: the name alone is looked up (the shipped arm here)
    assert log_trajectory(saved)[0].urdf_path == str(PAPER_URDF.resolve())


def test_a_log_of_an_unknown_arm_says_how_to_replay_it(tmp_path: Path) -> None:
    path = _copy(tmp_path, "mine.urdf", lambda s: s.replace('name="dd3dof"', 'name="mine"', 1))
    arm = load_robot(path)
    s = SimulationSettings(duration=0.002)
    log = simulate(
        Plant(arm), InverseDynamicsVelocityController.paper(arm), PaperReference(), s
    ).log
    path.unlink()
    with pytest.raises(
        UnknownNameError, match=r"is gone\); pass the robot \(robot=\.\.\. or --robot"
    ):
        log_trajectory(log)


def test_a_studys_urdf_path_is_read_from_the_studys_folder(tmp_path: Path, monkeypatch) -> None:  # type: ignore[no-untyped-def]
    (tmp_path / "urdf").mkdir()
    (tmp_path / "studies").mkdir()
    urdf = _copy(tmp_path / "urdf", "mine.urdf")
    toml = tmp_path / "studies" / "mine.toml"
    toml.write_text('[study]\nrobot = "../urdf/mine.urdf"\n[controllers.id]\n')
    elsewhere = tmp_path / "elsewhere"
    elsewhere.mkdir()
    monkeypatch.chdir(elsewhere)
    study = load_study(toml)
    assert study.robot == str(urdf.resolve())  # absolute: a report reads it from anywhere
    assert PaperExperiment(robot="../urdf/mine.urdf").robot == str(
        (elsewhere / "../urdf/mine.urdf").resolve()
    )
    assert robot_spec("ur5") == "ur5"


def test_a_warning_points_at_the_users_line(tmp_path: Path) -> None:
    from smcvel_pin.viz import export_html

    bare = RobotModel(load_robot("paper").model)  # built in code: no visual geometry
    with warnings.catch_warnings(record=True) as seen:
        warnings.simplefilter("always")
        export_html(bare, [0.0, 0.1], np.zeros((2, 3)), path=tmp_path / "a.html")
    assert [w.filename for w in seen] == [__file__]


def test_a_missing_mesh_is_named_where_the_user_draws(tmp_path: Path) -> None:
    arm = load_robot(_meshed(tmp_path))
    with pytest.warns(
        UserWarning, match=r"visual meshes of .*meshed.urdf could not be loaded"
    ) as seen:
        assert arm.visual_model is None
    assert seen[0].filename == __file__


def _tipless(folder: Path) -> Path:
    """The paper arm without its tool link: the last frame is then joint 3's link."""
    text = PAPER_URDF.read_text()
    start = text.index('<joint name="tool_joint"')
    end = text.index("</link>", start) + len("</link>")  # the joint and the tool link
    path = folder / "tipless.urdf"
    path.write_text(text[:start] + text[end:])
    return path


def test_the_payloads_frame_is_chosen_everywhere(tmp_path: Path) -> None:
    """A URDF without a tip link puts the payload at its last joint unless told: the tool
    frame is an option of load_robot, the experiment, the CLI and a study."""
    from smcvel_pin import cli
    from smcvel_pin.model.robots import load_robot
    from smcvel_pin.studies import Study, prepare

    path = _tipless(tmp_path)
    assert load_robot(path).tool_frame == "link3"
    assert load_robot(path, tool_frame="joint2").tool_frame == "joint2"
    assert load_robot("dd3dof", tool_frame="link2").tool_frame == "link2"
    exp = PaperExperiment(robot=str(path), tool_frame="link2")
    assert exp.nominal().tool_frame == "link2" and exp.as_dict()["tool_frame"] == "link2"
    study = Study(robot=str(path), tool_frame="link2", controllers={"id": {}})
    assert prepare(study).nominal.tool_frame == "link2"
    assert Study.from_dict(study.to_dict()) == study
    assert "tool_frame" not in Study(controllers={"id": {}}).to_dict()["study"]  # old files
    with pytest.raises(UnknownNameError, match="tool frame 'hand' is not in model"):
        PaperExperiment(robot=str(path), tool_frame="hand").nominal()
    out = tmp_path / "out"
    argv = ["paper", "--robot", str(path), "--tool-frame", "link2", "--duration", "0.002"]
    assert cli.main([*argv, "--out", str(out), "--quiet", "--no-figures"]) == 0


def test_review_mends(tmp_path: Path, monkeypatch) -> None:  # type: ignore[no-untyped-def]
    """What the review of this change found: positional fields kept, the tool frame
    checked, package folders kept absolute, a failed mesh load warned once."""
    from smcvel_pin.exceptions import InvalidInputError

    exp = PaperExperiment("dd3dof", 2.0, 1.25)  # the fields' positional order is kept
    assert (exp.payload, exp.inertia_scale, exp.tool_frame) == (2.0, 1.25, None)
    for bad in (3.0, ""):
        with pytest.raises(InvalidInputError, match="tool_frame must be a frame's name"):
            PaperExperiment(tool_frame=bad)
    monkeypatch.chdir(PAPER_URDF.parent)
    arm = load_robot(PAPER_URDF.name, package_dirs=["."])
    assert arm.source()["package_dirs"] == [str(PAPER_URDF.parent.resolve())]
    meshed = load_robot(_meshed(tmp_path))
    with warnings.catch_warnings(record=True) as seen:
        warnings.simplefilter("always")
        assert meshed.visual_model is None and meshed.visual_model is None
    assert len(seen) == 1
