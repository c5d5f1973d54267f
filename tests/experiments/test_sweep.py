"""Sweeps around the paper experiment, serial and in processes."""

from __future__ import annotations

import dataclasses

import pytest

from smcvel_pin.exceptions import InvalidInputError, UnknownNameError
from smcvel_pin.experiments import PaperExperiment, sweep


def short(duration: float) -> PaperExperiment:
    return PaperExperiment().replace(**{"settings.duration": duration})


def test_sweep_rows(tmp_path) -> None:  # type: ignore[no-untyped-def]
    rows = sweep(
        "delta",
        [1e-3, 1e-1],
        laws=["reduced"],
        controllers=["id", "smc"],
        config=short(0.02),
    )
    assert [(r.controller, r.law, r.value) for r in rows] == [
        ("id", "-", 1e-3),
        ("id", "-", 1e-1),
        ("smc", "reduced", 1e-3),
        ("smc", "reduced", 1e-1),
    ]
    assert rows[0].L2 == rows[1].L2  # delta does not enter inverse dynamics
    assert all(r.diverged_at is None and r.L2 > 0 for r in rows)
    assert [r.settings["smc"]["delta"] for r in rows] == [1e-3, 1e-1, 1e-3, 1e-1]
    assert rows[2].settings["smc"]["law"] == "reduced"
    with pytest.raises(UnknownNameError, match="sweep parameter"):
        sweep("gravity", [1.0])


def test_parallel_sweep_gives_the_same_rows() -> None:
    kw: dict = {
        "laws": ["paper"],
        "controllers": ["id", "smc"],
        "config": short(0.01),
    }
    done: list[str] = []
    serial = sweep("delta", [1e-3, 1.0], **kw)
    parallel = sweep(
        "delta", [1e-3, 1.0], jobs=2, progress=lambda label: lambda f: done.append(label), **kw
    )

    def strip(rows):  # type: ignore[no-untyped-def]
        return [dataclasses.replace(r, wall_time=0.0) for r in rows]

    assert strip(parallel) == strip(serial) and len(serial) == 4
    assert all(r.wall_time > 0 for r in parallel)
    assert sorted(done) == sorted(
        f"{c} {'paper' if c == 'smc' else ''} delta={v:g}"
        for c in ("id", "smc")
        for v in (1e-3, 1.0)
    )
    with pytest.raises(InvalidInputError, match="jobs = 0"):
        sweep("delta", [1e-3], jobs=0)


def test_the_law_defaults_to_the_experiments_and_names_take_dashes() -> None:
    cfg = short(0.005).replace(**{"smc.law": "reduced"})
    rows = sweep("inertia-scale", [1.0], config=cfg)
    assert [(r.parameter, r.law) for r in rows] == [("inertia_scale", "reduced")]
