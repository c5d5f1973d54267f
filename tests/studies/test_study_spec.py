"""A study's definition: TOML and Python forms, normalization, and every bad input refused
with one typed line before any run."""

from __future__ import annotations

import re
from pathlib import Path

import pytest
from studyutil import tiny_study, write_tiny

from smcvel_pin import MotorParameters
from smcvel_pin.exceptions import InvalidInputError, StudyError
from smcvel_pin.studies import Normal, Study, StudySettings, Uniform, load_study, prepare
from smcvel_pin.studies.spec import shipped_study

SHIPPED = Path(__file__).resolve().parents[2] / "smcvel_pin" / "data" / "studies"


def test_toml_and_python_forms_are_the_same_study(tmp_path: Path) -> None:
    from_file = load_study(write_tiny(tmp_path / "tiny.toml"))
    assert from_file == tiny_study()
    assert Study.from_dict(from_file.to_dict()) == from_file  # normalized tables round-trip
    python = Study(
        name="tiny",
        seed=7,
        samples=2,
        controllers={"smc": {"law": "reduced"}, "id": {}},
        grid={"payload": [0, 5], "coulomb": [0.0, 2.0]},
        random={
            "inertia_scale": Uniform(0.5, 1.5, per="link"),
            "resistance_scale": Normal(1.0, 0.1, per="joint", min=0.5),
        },
        sensing={"encoder_counts": 2**24, "velocity": "difference", "position_noise": 1e-7},
        settings=StudySettings(duration=0.01),
    )
    assert python.to_json() == from_file.to_json()
    assert (python.n_points, python.n_plants, python.n_runs) == (4, 8, 16)
    swapped = Study.from_dict(
        {
            **python.to_dict(),
            "uncertainty": {"grid": {"coulomb": [0.0, 2.0], "payload": [0.0, 5.0]}},
        }
    )
    assert swapped.to_json() != python.to_json()  # the axes' order is the runs' order


def test_shipped_studies_parse_and_prepare() -> None:
    sizes = {}
    for path in sorted(SHIPPED.glob("*.toml")):
        study = load_study(path)
        prepare(study)  # robot, reference, controllers and the first plant all build
        sizes[study.name] = (study.n_runs, study.grid_shape)
    assert sizes == {
        "montecarlo_100": (300, ()),
        "montecarlo_1000": (1000, ()),
        "paper_robustness": (60, (6, 5)),
        "ur5": (24, (4, 3)),
        "ur5_montecarlo": (80, ()),
    }
    assert shipped_study("paper_robustness") == SHIPPED / "paper_robustness.toml"
    assert load_study("paper_robustness").name == "paper_robustness"


def _error(tmp_path: Path, text: str) -> str:
    path = tmp_path / "bad.toml"
    path.write_text(text)
    with pytest.raises(StudyError) as info:
        prepare(load_study(path))
    message = str(info.value)
    assert "\n" not in message
    assert isinstance(info.value, InvalidInputError)
    return message


BASE = "[controllers.smc]\n[settings]\nduration = 0.01\n"


@pytest.mark.parametrize(
    ("text", "expected"),
    [
        ("[study\nrobot = 1", r"not valid TOML: .*line 1"),
        ("[controllers.smc]\n\nx = = 1", r"line 3"),
        (BASE + "[studdy]\n", r"unknown key 'studdy' in the study file; known: study,"),
        (
            BASE + "[plant]\npayloadd = 1\n",
            r"unknown key 'payloadd' in \[plant\]; known: .*payload",
        ),
        (
            BASE + "[uncertainty.grid]\ninertia = [1]\n",
            r"unknown parameter 'inertia' .*inertia_scale",
        ),
        (BASE + "[uncertainty.grid]\npayload = []\n", r"payload is empty"),
        (BASE + "[uncertainty.grid]\npayload = {start = 2, stop = 1, num = 3}\n", r"inverted"),
        (
            BASE + "[uncertainty.grid]\npayload = {start = 0, stop = 1, num = 0}\n",
            r"\[uncertainty.grid\].payload num = 0 is not allowed: an integer >= 1",
        ),
        (BASE + "[uncertainty.grid]\npayload = [-1, 2]\n", r"payload must be >= 0"),
        (
            BASE + '[uncertainty.random]\npayload = {dist = "uniform", low = 3, high = 1}\n',
            r"inverted: low = 3 > high = 1",
        ),
        (
            BASE + '[uncertainty.random]\npayload = {dist = "normal", mean = 1, std = -1}\n',
            r"std = -1 is not allowed",
        ),
        (
            BASE + '[uncertainty.random]\npayload = {dist = "normal", mean = 1, std = 1}\n',
            r"can draw -inf, but payload must be >= 0; truncate it with min >= 0",
        ),
        (
            BASE + '[uncertainty.random]\npayload = {dist = "beta", a = 1}\n',
            r"unknown distribution 'beta'; known: normal, uniform",
        ),
        (
            BASE + '[uncertainty.random]\npayload = {dist = "uniform", low = 0, high = 1, '
            'per = "joint"}\n',
            r"payload is one value for the arm",
        ),
        (
            BASE + '[uncertainty.random]\npayload = {dist = "uniform", lo = 0, high = 1}\n',
            r"unknown key 'lo' in \[uncertainty.random\].payload; known: dist, low, high, per",
        ),
        (
            BASE + "[plant]\npayload = 1\n[uncertainty.grid]\npayload = [1, 2]\n",
            r"payload is fixed in \[plant\] and varied",
        ),
        (BASE + "[plant]\ninertia_scale = [1, 1]\n", r"inertia_scale has 2 values; dd3dof has 3"),
        (BASE + "[sensing]\ndelay = 0.5\n", r"delay is a whole number"),
        (
            BASE + '[sensing]\nvelocity = "tacho"\n',
            r"velocity = 'tacho' is not allowed: 'measured', 'difference'",
        ),
        (
            BASE + "[plant]\njoint_friction = false\n[uncertainty.grid]\nviscous = [0, 1]\n",
            r"joint_friction = false ignores",
        ),
        ("[controllers.pid]\n", r"unknown controller type 'pid' .*known: .*id, .*smc"),
        ("[controllers.smc]\nalfa = 1\n", r"unknown option\(s\) alfa .*known: kv, ki, c, alpha"),
        (
            "[controllers.smc]\nlaw = 'printed'\n",
            r"\[controllers.smc\] law = 'printed' is not allowed: 'paper', 'reduced', 'theorem'",
        ),
        ("[study]\nrobot = 'r2d2'\n[controllers.smc]\n", r"unknown robot 'r2d2'"),
        (
            "[study]\nrobot = 'ur5'\n[reference]\nkind = 'paper'\n[controllers.smc]\n",
            r"the paper arm's \(3 joints\); ur5 has 6",
        ),
        ("[study]\nsamples = 0\n[controllers.smc]\n", r"samples = 0 is not allowed"),
        ("[controllers.smc]\n[settings]\nduration = 0.01\nstep = 3e-3\n", r"whole multiple"),
        (
            "[controllers.smc]\n[settings]\nloop = 'gpu'\n",
            r"\[settings\] loop = 'gpu' is not allowed: 'auto', 'python', 'native', 'hybrid'",
        ),
        (
            "[controllers.smc]\n[settings]\nbackend = 'gpu'\n",
            r"\[settings\] backend = 'gpu' is not allowed: 'native', 'python', 'hybrid'",
        ),
        (
            "[controllers.smc]\n[settings]\nloop = 'native'\nbackend = 'python'\n",
            r"loop = 'native' and backend = 'python', its old name: keep loop only",
        ),
        ("[study]\nlocked_joints = 'gripper'\n[controllers.smc]\n", r"a list of names"),
        ("[study]\nlocked_joints = ['elbow']\n[controllers.smc]\n", r"locked joints \['elbow'\]"),
        (
            "[controllers.smc]\n[settings]\ninitial_current = 'full'\n",
            r"\[settings\] initial_current = 'full' is not allowed: 'zero', 'holding'",
        ),
        (
            "[controllers.smc]\n[motor]\nresistance = -1\n",
            r"\[motor\] resistance = -1 is not allowed: a number > 0, or a list of them",
        ),
        (
            "[controllers.smc]\n[drive]\nkind = 'hydraulic'\n",
            r"\[drive\] kind = 'hydraulic' is not allowed: 'ideal', 'torque', 'voltage'",
        ),
        ("[study]\nrobot = 'dd3dof'\n", r"no \[controllers\]"),
        (
            "[controllers.smc]\n[settings]\nduration = '0.05'\n",
            r"\[settings\] duration = '0.05' is not allowed: a number > 0",
        ),
        (
            "[controllers.smc]\n[settings]\nstep = '1e-5'\n",
            r"step = '1e-5' is not allowed: a number > 0",
        ),
        (
            "[controllers.smc]\ndelta = '0.01'\n" + BASE[len("[controllers.smc]\n") :],
            r"\[controllers.smc\] delta = '0.01' is not allowed: a number > 0, or a list of them",
        ),
        (
            BASE + "[plant]\npayload = '3'\n",
            r"\[plant\] payload = '3' is not allowed: a number >= 0",
        ),
    ],
)
def test_bad_input_is_one_typed_line(tmp_path: Path, text: str, expected: str) -> None:
    message = _error(tmp_path, text)
    assert re.search(expected, message), message


def test_a_held_start_reaches_every_run(tmp_path: Path) -> None:
    from smcvel_pin.studies.runner import prepare, simulate_point

    path = tmp_path / "held.toml"
    path.write_text(BASE + "initial_current = 'holding'\n")
    study = load_study(path)
    assert study.settings.simulation(0, None).initial_current == "holding"
    assert Study.from_dict(study.to_dict()).settings.initial_current == "holding"
    prepared = prepare(study)
    result, _ = simulate_point(prepared, prepared.plan.point(0), log=True)
    assert result.log.current[0].any()  # the motors start with current
    path.write_text(BASE)
    plain = prepare(load_study(path))
    assert "initial_current" not in plain.study.to_dict()["settings"]  # as before: same fingerprint
    result, _ = simulate_point(plain, plain.plan.point(0), log=True)
    assert not result.log.current[0].any()  # by default they start with none


def test_missing_file() -> None:
    with pytest.raises(StudyError, match="does not exist"):
        load_study("/no/such/study.toml")


def test_normal_truncation_and_log_axis() -> None:
    study = Study(
        controllers=["smc"],
        grid={"encoder_counts": {"start": 2**12, "stop": 2**24, "num": 4, "scale": "log"}},
        random={
            "resistance_scale": {
                "dist": "normal",
                "mean": 1.0,
                "std": 0.5,
                "min": 0.9,
                "max": 1.1,
                "per": "joint",
            }
        },
        samples=50,
    )
    assert study.grid["encoder_counts"] == (4096.0, 65536.0, 1048576.0, 16777216.0)
    from smcvel_pin.studies import RunPlan

    plan = RunPlan(study, 3)
    draws = [plan.point(i).values["resistance_scale"] for i in range(0, 200, 7)]
    flat = [x for d in draws for x in d]
    assert min(flat) >= 0.9 and max(flat) <= 1.1 and len(set(flat)) == len(flat)


def test_a_factory_beside_the_study_file_needs_pythonpath() -> None:
    """Robot paths are read from the study file's folder; factories are imported as Python
    imports them: the message says how to make one beside the file importable."""
    with pytest.raises(StudyError, match=r"No module named .*folder that holds .* PYTHONPATH"):
        Study(
            name="x",
            controllers={"mine": {"type": "nosuch_module_xyz:factory"}},
            settings=StudySettings(duration=0.005),
        )


def test_old_backend_key_reads_as_loop(tmp_path: Path) -> None:
    """Old files say ``[settings] backend``; "lockstep" (a loop being removed) reads as auto."""
    for old, loop in (("native", "native"), ("python", "python"), ("hybrid", "hybrid")):
        path = tmp_path / f"{old}.toml"
        path.write_text(f"{BASE}backend = '{old}'\n")
        study = load_study(path)
        assert study.settings.loop == loop
        assert study.to_dict()["settings"]["loop"] == loop and "backend" not in study.to_dict()
    path.write_text(f"{BASE}backend = 'lockstep'\n")
    auto = load_study(path)
    path.write_text(BASE)
    assert auto.settings.loop is None and auto.to_json() == load_study(path).to_json()
    path.write_text(f"{BASE}loop = 'auto'\n")
    assert load_study(path).to_json() == auto.to_json()


def test_locked_joints_reach_the_robot(tmp_path: Path) -> None:
    path = tmp_path / "locked.toml"
    path.write_text("[study]\nlocked_joints = ['joint3']\n[reference]\nkind = 'sinusoid'\n" + BASE)
    study = load_study(path)
    assert study.locked_joints == ("joint3",)
    assert Study.from_dict(study.to_dict()) == study
    prepared = prepare(study, check=False)
    assert prepared.nominal.nv == 2


def test_example_arms_get_geared_actuators_with_their_limits_by_default() -> None:
    from smcvel_pin.studies import Study

    ur5 = Study(robot="ur5", controllers=["id"])
    assert all(95 < n < 105 for n in ur5.motor.gear_ratio)  # type: ignore[union-attr]
    assert ur5.drive["voltage_limit"] == 48.0 and len(ur5.drive["current_limit"]) == 6
    again = Study.from_dict(ur5.to_dict())  # the resolved tables read back alike
    assert again.to_dict() == ur5.to_dict()
    paper = Study(controllers=["id"])
    assert paper.motor == MotorParameters() and "current_limit" not in paper.drive
    direct = Study.from_dict(
        {"study": {"robot": "ur5"}, "motor": {"actuators": "direct"}, "controllers": {"id": {}}}
    )
    assert direct.motor == MotorParameters() and "voltage_limit" not in direct.drive


def test_friction_options_and_actuators_are_checked(tmp_path: Path) -> None:
    assert "friction = 'lugre' is not allowed" in _error(
        tmp_path, BASE + '[plant]\nfriction = "lugre"\n'
    )
    assert "stick_velocity" in _error(tmp_path, BASE + "[plant]\nstick_velocity = 0.0\n")
    assert "static_ratio" in _error(tmp_path, BASE + "[plant]\nstatic_ratio = 0.5\n")
    assert "give one or the other" in _error(
        tmp_path, BASE + '[motor]\nactuators = "geared"\nresistance = 1.0\n'
    )
    assert "actuators = 'belted' is not allowed" in _error(
        tmp_path, BASE + '[motor]\nactuators = "belted"\n'
    )
