"""The study file's declared models: the reference lists exactly the keys the parser takes,
with the defaults the library uses, and the models mirror the dataclasses they feed."""

from __future__ import annotations

import dataclasses
from pathlib import Path
from typing import Any

import pytest

from smcvel_pin.control import PAPER_SLIDING_MODE_GAINS, SlidingModeGains, VelocityGains
from smcvel_pin.exceptions import StudyError
from smcvel_pin.model.motor import MotorParameters
from smcvel_pin.sim.plant import STICK_VELOCITY
from smcvel_pin.studies import controllers as registry
from smcvel_pin.studies import load_study, schema
from smcvel_pin.studies.actuators import PLANT_OPTIONS
from smcvel_pin.studies.parameters import PARAMETERS
from smcvel_pin.studies.schema import KeyDoc, key_reference

#: A value each key accepts where its default is unset or required (the rest use the default).
SAMPLES: dict[tuple[str, str], Any] = {
    ("[study]", "tool_frame"): "tool",
    ("[study]", "locked_joints"): ["joint3"],
    ("[reference]", "speed_fraction"): 0.5,
    ("[reference]", "max_speed"): 1.0,
    ("[settings]", "controller_period"): 2e-5,
    ("[settings]", "backend"): "python",
    ("[drive]", "voltage_limit"): 100.0,
    ("[drive]", "current_limit"): 5.0,
    ("[motor]", "actuators"): "direct",
    ("[plant]", "viscous"): 0.1,
    ("[plant]", "coulomb"): 0.1,
    ("[plant]", "static_ratio"): 1.2,
    ("[sensing]", "encoder_counts"): 4096,
    ("[controllers.<label>]", "type"): "smc",
    ("[controllers.<label>] baseline", "bound"): 10.0,
    ("[controllers.<label>] baseline", "layer_bandwidth"): 10.0,
}
BASE = {"controllers": {"smc": {}}, "settings": {"duration": 0.01}}


def _value(model: type[schema.BaseModel], key: str) -> Any:
    table = model.TABLE  # type: ignore[attr-defined]
    if (table, key) in SAMPLES:
        return SAMPLES[table, key]
    default = model.model_fields[key].default
    assert default is not None, f"add a sample value for {table} {key}"
    return default


def _file_with(table: str, key: str, value: Any) -> dict[str, Any]:
    data: dict[str, Any] = {k: dict(v) for k, v in BASE.items()}
    name = table.strip("[]")
    if name.startswith("controllers"):
        kind = {"id": "id", "smc": "smc", "baseline": "pi"}.get(table.rsplit(" ", 1)[-1], "smc")
        data["controllers"] = {"c": {"type": kind, key: value}}
    else:
        data.setdefault(name, {})[key] = value
    if (table, key) == ("[settings]", "controller_period"):
        data["settings"]["step"] = 1e-5
    return data


def test_the_reference_lists_every_field_of_every_model_once() -> None:
    rows = key_reference()
    assert all(isinstance(r, KeyDoc) for r in rows)
    assert KeyDoc._fields == ("table", "key", "type", "default", "allowed", "description")
    keys = [(r.table, r.key) for r in rows]
    assert len(keys) == len(set(keys))
    walked = {(m.TABLE, k) for m in schema.MODELS for k in m.model_fields}  # type: ignore[attr-defined]
    assert set(keys) == walked
    for r in rows:  # every key documented: a type, what is allowed, a description
        assert r.type and r.allowed and r.description and r.default, r


def test_the_file_takes_exactly_the_documented_tables() -> None:
    documented = {r.key for r in key_reference() if r.table == "the study file"}
    assert documented == {
        "study", "reference", "settings", "drive", "motor", "plant", "sensing",
        "controllers", "uncertainty",
    }  # fmt: skip
    for table in documented - {"controllers"}:
        load_study({**BASE, table: {}})
    with pytest.raises(StudyError, match="unknown key 'extra' in the study file"):
        load_study({**BASE, "extra": {}})


TABLE_MODELS = [
    schema.StudyTable,
    schema.ReferenceTable,
    schema.SettingsTable,
    schema.DriveTable,
    schema.MotorTable,
    schema.PlantTable,
    schema.SensingTable,
    schema.VelocityOptions,
    schema.SlidingModeOptions,
    schema.BaselineOptions,
]


@pytest.mark.parametrize("model", TABLE_MODELS, ids=lambda m: m.__name__)
def test_every_documented_key_is_accepted_and_no_other(model: Any) -> None:
    documented = [r.key for r in key_reference() if r.table == model.TABLE]
    for key in documented:
        load_study(_file_with(model.TABLE, key, _value(model, key)))
    with pytest.raises(StudyError, match="unknown"):
        load_study(_file_with(model.TABLE, "no_such_key", 1.0))


def test_uncertainty_entries_take_their_documented_keys() -> None:
    for model, entry in (
        (schema.GridRange, {"start": 0.0, "stop": 1.0, "num": 2, "scale": "linear"}),
        (schema.UniformTable, {"dist": "uniform", "low": 0.0, "high": 1.0, "per": "common"}),
        (
            schema.NormalTable,
            {"dist": "normal", "mean": 1.0, "std": 0.1, "per": "common", "min": 0.5, "max": 2},
        ),
    ):
        assert set(entry) == {r.key for r in key_reference() if r.table == model.TABLE}
        kind = "grid" if model is schema.GridRange else "random"
        load_study({**BASE, "uncertainty": {kind: {"payload": entry}}})
        with pytest.raises(StudyError, match="unknown key 'nope'"):
            load_study({**BASE, "uncertainty": {kind: {"payload": {**entry, "nope": 1}}}})


def test_models_mirror_what_they_feed() -> None:
    """A new motor field, gain or parameter needs its declared key (and the same default)."""
    motor = dict(schema.MotorTable.model_fields)
    assert motor.pop("actuators").default is None  # instead of the data: "geared", "direct"
    assert list(motor) == [f.name for f in dataclasses.fields(MotorParameters)]
    assert {k: f.default for k, f in motor.items()} == MotorParameters().as_dict()
    smc = schema.SlidingModeOptions.model_fields
    gains = [f.name for f in dataclasses.fields(VelocityGains)]
    gains += [f.name for f in dataclasses.fields(SlidingModeGains)]
    assert list(smc) == gains
    paper = {**VelocityGains().as_dict(), **PAPER_SLIDING_MODE_GAINS.as_dict()}
    assert {k: f.default for k, f in smc.items()} == paper
    for section, model in (("plant", schema.PlantTable), ("sensing", schema.SensingTable)):
        names = {n for n, p in PARAMETERS.items() if p.section == section}
        options = {"joint_friction", "velocity", *PLANT_OPTIONS}
        assert set(model.model_fields) - options == names
    plant = schema.PlantTable.model_fields
    assert plant["friction"].default == "karnopp" and plant["stick_velocity"].default == (
        STICK_VELOCITY
    )
    for name, model in registry.OPTION_MODELS.items():
        assert registry.resolve(name, "test").options == tuple(model.model_fields)


def test_pydantic_reports_become_one_line(tmp_path: Path) -> None:
    path = tmp_path / "bad.toml"
    path.write_text("[controllers.smc]\n[settings]\nstep = true\nduration = -1\n")
    with pytest.raises(StudyError) as info:
        load_study(path)
    message = str(info.value)
    assert "\n" not in message and "validation error" not in message
    assert "[settings] step = true is not allowed: a number > 0" in message
