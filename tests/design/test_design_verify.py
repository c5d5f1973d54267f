"""Verification by robustness studies: the designed gains against the paper's (tiny runs)."""

from __future__ import annotations

import json
import math

from designutil import synthetic_bounds as _bounds

from smcvel_pin.design import design_gains, design_study, verification_table, verify_designs
from smcvel_pin.design.verify import LABELS
from smcvel_pin.studies import read_rows


def test_verification_runs_the_three_controllers_on_the_same_plants(tmp_path):
    designs = [design_gains(_bounds(), T, c=60.0) for T in (1e-5, 1e-4)]
    study = design_study(inertia_scale=(0.5, 1.5), payload=(0.0, 10.0))
    v = verify_designs(designs, study, tmp_path, plants=2, duration=0.02, executor="serial")
    assert [p.controller_period for p in v.periods] == [1e-5, 1e-4]
    for p in v.periods:
        assert set(p.set_stats) == set(LABELS) and p.set_stats["designed"].runs == 2
        assert p.paper_stats["id"].runs == 1
        rows = read_rows(p.out[0])
        assert sorted(set(rows["controller"])) == sorted(LABELS)
        # the same plants under every controller
        per = rows.pivot(index="plant", columns="controller", values="inertia_scale_0")
        assert (per.nunique(axis=1) == 1).all()
        assert math.isfinite(p.ratios["chattering_paper_over_designed"][1])
    texts = [g.text for g in v.goals]
    assert any("paper's plant: chattering(paper)" in t for t in texts)
    assert any("Tc = 0.0001 s, median over the set" in t for t in texts)
    table = verification_table(v)
    assert "designed" in table and "goals:" in table
    saved = json.loads((tmp_path / "verification.json").read_text())
    assert saved["plants"] == 2 and len(saved["periods"]) == 2
    again = verify_designs(designs, study, tmp_path, plants=2, duration=0.02, executor="serial")
    assert again.periods[0].set_stats == v.periods[0].set_stats  # resumed: same rows


def test_the_verification_starts_held_unless_asked(tmp_path):
    designs = [design_gains(_bounds(), 1e-4, c=60.0)]
    study = design_study(inertia_scale=(0.5, 1.5), payload=(0.0, 10.0))
    held = verify_designs(designs, study, tmp_path, plants=1, duration=0.01, executor="serial")
    zero = verify_designs(
        designs, study, tmp_path, plants=1, duration=0.01, executor="serial", initial_current="zero"
    )
    starts = []
    for v in (held, zero):
        meta = json.loads((tmp_path / v.periods[0].out[0] / "study.json").read_text())
        starts.append(meta["study"]["settings"].get("initial_current", "zero"))
    assert starts == ["holding", "zero"]
    assert held.periods[0].out[0] != zero.periods[0].out[0]  # each its own folder
    # the start shows in the figures (inverse dynamics sags less when held)
    assert held.periods[0].set_stats["id"].l2_median != zero.periods[0].set_stats["id"].l2_median
