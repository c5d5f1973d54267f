"""A user's law compiled by numba (:mod:`smcvel_pin.control.compiled`) against the
built-in inverse-dynamics law, on the paper arm (x1.5 inertia, 3 kg payload, the motor):

- per step of simulate() (median over rounds; each round times every variant in turn,
  so a slow spell of the shared machine hits all alike): the built-in
  InverseDynamicsVelocityController on the native loop; a compiled PD + gravity law and
  a compiled inverse-dynamics law (the built-in's eqs. 4-6 written as a user would) on the
  native loop; the same PD + gravity law (its Python form) on the hybrid and Python loops;
- a study of ``plants`` plants (payload grid) with the compiled PD + gravity law against the
  same study with the built-in law, serial in this process (the law compiled before: its
  one-off compile time is reported apart), run alternately ``study_rounds`` times.

    python -m benchmarks.compiled_law [--duration 0.2] [--rounds 7] [--plants 64]

Prints the figures and returns them from :func:`measure` as a dict (µs a step, ratios).
"""

from __future__ import annotations

import argparse
import json
import statistics
import tempfile
import time
from pathlib import Path
from typing import Any

from smcvel_pin import (
    InverseDynamicsVelocityController,
    PaperReference,
    Plant,
    RobotModel,
    SimulationSettings,
    load_robot,
    simulate,
)
from smcvel_pin.control.compiled import CompiledLaw, gravity, rnea


def pd_gravity(t, q, v, ref, state, params, model, u):  # type: ignore[no-untyped-def]
    """τ = g(q) + Kd q̃̇ + Kp ξ, ξ = ψ_d − (q − q0); params (Kd, Kp); state: q0."""
    n = q.shape[0]
    gravity(model, q, u)
    for j in range(n):
        xi = ref[2 * n + j] - q[j] + state[j]
        u[j] += params[0] * (ref[j] - v[j]) + params[1] * xi


def inverse_dynamics(t, q, v, ref, state, params, model, u):  # type: ignore[no-untyped-def]
    """Eqs. 4-6 as the built-in: a = q̈_d + Kv q̃̇ + Ki ξ, τ = RNEA(q, q̇, a); state: q0, a."""
    n = q.shape[0]
    a = state[n : 2 * n]
    for j in range(n):
        xi = ref[2 * n + j] - q[j] + state[j]
        a[j] = ref[n + j] + params[0] * (ref[j] - v[j]) + params[1] * xi
    rnea(model, q, v, a, u)


def _store_q0(t0, q0, v0, period, state, params):  # type: ignore[no-untyped-def]
    state[: q0.shape[0]] = q0


def factory(nominal: RobotModel, kd: float = 40.0, kp: float = 400.0) -> CompiledLaw:
    """The compiled PD + gravity law (a study's ``type = "benchmarks.compiled_law:factory"``)."""
    return CompiledLaw(
        pd_gravity, nominal, params=[kd, kp], state=[0.0] * nominal.nv, reset=_store_q0
    )


def id_factory(nominal: RobotModel) -> CompiledLaw:
    return CompiledLaw(
        inverse_dynamics,
        nominal,
        params=[60.0, 900.0],
        state=[0.0] * (2 * nominal.nv),
        reset=_store_q0,
    )


def _step_us(arm: RobotModel, make: Any, loop: str, settings: SimulationSettings) -> float:
    plant = Plant(arm.perturbed(1.5, payload=3.0))
    ctrl = make(arm)
    t0 = time.perf_counter()
    res = simulate(plant, ctrl, PaperReference(), settings, loop=loop)
    wall = time.perf_counter() - t0
    assert res.loop == loop and res.completed
    return wall / settings.n_steps * 1e6


def _study_seconds(label: str, controller: dict[str, Any], plants: int, duration: float) -> float:
    from smcvel_pin.studies import Study, StudySettings, run_study

    study = Study(
        controllers={label: controller},
        grid={"payload": {"start": 0.0, "stop": 6.0, "num": plants}},
        settings=StudySettings(duration=duration),
    )
    with tempfile.TemporaryDirectory() as out:
        t0 = time.perf_counter()
        done = run_study(study, Path(out) / "s", executor="serial", csv=False)
        wall = time.perf_counter() - t0
    assert done.finished == plants, done
    return wall


def measure(
    duration: float = 0.2,
    rounds: int = 7,
    plants: int = 64,
    study_duration: float = 0.2,
    study_rounds: int = 3,
) -> dict[str, Any]:
    """The figures (see the module docstring): µs a step, seconds a study, ratios."""
    arm = load_robot("paper")
    settings = SimulationSettings(duration=duration)
    t0 = time.perf_counter()
    factory(arm).entry_point()  # numba's compile, once per process
    compile_s = time.perf_counter() - t0
    id_factory(arm).entry_point()
    variants = {
        "builtin_id_native": (lambda r: InverseDynamicsVelocityController.paper(r), "native"),
        "compiled_pd_gravity_native": (factory, "native"),
        "compiled_id_native": (id_factory, "native"),
        "pd_gravity_hybrid": (factory, "hybrid"),
        "pd_gravity_python": (factory, "python"),
    }
    short = SimulationSettings(duration=0.002)
    for make, loop in variants.values():  # warm up
        _step_us(arm, make, loop, short)
    per_round: dict[str, list[float]] = {k: [] for k in variants}
    for r in range(rounds):
        names = list(variants)
        names = names[r % len(names) :] + names[: r % len(names)]
        for name in names:
            make, loop = variants[name]
            s = settings if loop != "python" else SimulationSettings(duration=duration / 4)
            per_round[name].append(_step_us(arm, make, loop, s))
    out: dict[str, Any] = {"compile_s": compile_s, "duration_s": duration, "rounds": rounds}
    base = per_round["builtin_id_native"]
    for name, values in per_round.items():
        out[f"{name}_us"] = statistics.median(values)
        out[f"{name}_ratio"] = statistics.median(v / b for v, b in zip(values, base))
    studies: dict[str, list[float]] = {"builtin": [], "compiled": []}
    _study_seconds("id", {}, 2, 0.002)  # warm up: the study machinery's imports
    _study_seconds("mine", {"type": "benchmarks.compiled_law:factory"}, 2, 0.002)
    for _ in range(study_rounds):
        studies["builtin"].append(_study_seconds("id", {}, plants, study_duration))
        studies["compiled"].append(
            _study_seconds(
                "mine", {"type": "benchmarks.compiled_law:factory"}, plants, study_duration
            )
        )
    out["study_plants"] = plants
    out["study_trip_s"] = study_duration
    out["study_builtin_s"] = statistics.median(studies["builtin"])
    out["study_compiled_s"] = statistics.median(studies["compiled"])
    out["study_ratio"] = statistics.median(
        c / b for c, b in zip(studies["compiled"], studies["builtin"])
    )
    return out


def main() -> None:
    p = argparse.ArgumentParser(
        description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter
    )
    p.add_argument("--duration", type=float, default=0.2, help="trip per timing [s] (0.2)")
    p.add_argument("--rounds", type=int, default=7, help="rounds of the step timings (7)")
    p.add_argument("--plants", type=int, default=64, help="plants of the study (64)")
    p.add_argument("--study-duration", type=float, default=0.2, help="study trip [s] (0.2)")
    p.add_argument("--study-rounds", type=int, default=3, help="study repetitions (3)")
    a = p.parse_args()
    figures = measure(a.duration, a.rounds, a.plants, a.study_duration, a.study_rounds)
    print(json.dumps(figures, indent=2))


if __name__ == "__main__":
    main()
