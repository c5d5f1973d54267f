"""Which run is which: a fixed order, draws from (seed, plant index) alone, paired
controllers, and the run's objects built as the study says."""

from __future__ import annotations

import dataclasses
import math

import numpy as np
from studyutil import tiny_study

from smcvel_pin.studies import RunPlan, Study, prepare
from smcvel_pin.studies.runner import _objects


def test_order_grid_then_draws_then_controllers() -> None:
    study = tiny_study()
    plan = RunPlan(study, 3)
    points = [plan.point(i) for i in range(study.n_runs)]
    assert [(p.point, p.draw, p.controller) for p in points] == [
        (g, d, c) for g in range(4) for d in range(2) for c in ("smc", "id")
    ]
    assert [p.values["payload"] for p in points] == [0.0] * 8 + [5.0] * 8  # first axis slowest
    assert [p.values["coulomb"] for p in points] == ([0.0] * 4 + [2.0] * 4) * 2
    for a, b in zip(points[::2], points[1::2]):  # the controllers of a plant share it
        assert a.plant == b.plant and a.values == b.values and a.seed == b.seed
    seeds = {p.seed for p in points}
    draws = {p.values["inertia_scale"] for p in points}
    assert len(seeds) == len(draws) == study.n_plants
    assert all(len(p.values["inertia_scale"]) == 3 for p in points)
    assert set(points[0].columns()) == set(plan.column_names())


def test_draws_depend_on_seed_and_plant_only() -> None:
    study = tiny_study()
    plan = RunPlan(study, 3)
    again = RunPlan(Study.from_dict(study.to_dict()), 3)
    backwards = [again.point(i) for i in reversed(range(study.n_runs))][::-1]
    assert [plan.point(i) for i in range(study.n_runs)] == backwards
    # one more random parameter leaves the others' draws alone
    more = dataclasses.replace(
        study,
        random={**study.random, "payload_z": {"dist": "uniform", "low": 0, "high": 0.1}},
        grid={},
    )
    plan2 = RunPlan(more, 3)
    no_grid = RunPlan(dataclasses.replace(study, grid={}), 3)
    for i in range(4):
        a, b = plan2.point(i).values, no_grid.point(i).values
        assert a["inertia_scale"] == b["inertia_scale"]
        assert a["resistance_scale"] == b["resistance_scale"]
    other = RunPlan(dataclasses.replace(study, seed=8), 3)
    assert other.point(0).values != plan.point(0).values


def test_run_objects_follow_the_study(arm) -> None:  # type: ignore[no-untyped-def]
    study = tiny_study()
    prepared = prepare(study)
    point = prepared.plan.point(14)  # payload 5 kg, Coulomb 2 N m, the second draw, smc
    plant, sensing, controller = _objects(prepared, point)
    scales = np.array(point.values["inertia_scale"])
    nominal_masses = arm.link_masses
    true_masses = plant.robot.link_masses
    assert np.allclose(true_masses[:2], scales[:2] * nominal_masses[:2])
    assert np.isclose(true_masses[2], scales[2] * nominal_masses[2] + 5.0)  # the payload
    assert plant.coulomb == [point.values["coulomb"]] * 3
    r = np.array(point.values["resistance_scale"]) * 1.26
    assert np.allclose(plant.motor.resistance, r)
    # the amplifier believes the nominal motor
    assert plant.drive.nominal_motor == study.motor
    assert math.isclose(sensing.encoder_resolution, 2 * math.pi / 2**24)
    assert sensing.velocity == "difference" and sensing.position_noise == 1e-7
    assert type(controller).__name__ == "SlidingModeCompensatedController"
    assert controller.smc.law == "reduced"
