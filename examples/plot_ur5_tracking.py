"""
Your own robot: a UR5
=====================

The same controllers on a UR5 from example-robot-data (6 joints), with a payload.

python examples/plot_ur5_tracking.py [--duration 0.5] [--out results/ur5]

Inverse dynamics and the sliding-mode compensation (reduced law, δ = 0.01 rad/s) with the
paper's gains, on a UR5 whose links are 30 % heavier than the model with a 2 kg payload,
behind the default DC motors. ``--out`` writes each run's log (NPZ) and an HTML replay.
Any URDF loads the same way: ``load_robot(path, tool_frame=...)``.
"""

from __future__ import annotations

import argparse
from pathlib import Path

import numpy as np

from smcvel_pin import (
    InverseDynamicsVelocityController,
    MotorParameters,
    Plant,
    SimulationSettings,
    SlidingModeCompensatedController,
    load_robot,
    simulate,
)
from smcvel_pin.sim import CallableReference
from smcvel_pin.viz.html import export_html

parser = argparse.ArgumentParser(
    description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter
)
parser.add_argument("--duration", type=float, default=0.5, help="trip time T [s] (0.5)")
parser.add_argument("--out", type=Path, default=None, help="write logs and HTML here")
args = parser.parse_args()

# %%
# The arm from example-robot-data (installed with smcvel-pin: nothing is downloaded), its
# true plant heavier than the model, and a reference of one sinusoid per joint given as
# functions of time (vectorized over an array of instants).
AMPLITUDE = np.array([0.8, 0.6, 0.9, 1.2, 1.2, 1.5])  # [rad/s]
OMEGA = np.array([2.0, 1.5, 2.5, 3.0, 3.5, 4.0])  # [rad/s]


def velocity(t: np.ndarray) -> np.ndarray:
    """q_dot_d = A sin(w t): starts at rest, one sinusoid per joint."""
    return AMPLITUDE * np.sin(OMEGA * np.asarray(t)[:, None])


ur5 = load_robot("ur5")
true = ur5.perturbed(inertia_scale=1.3, payload=2.0)
ref = CallableReference(
    velocity,
    ur5.nv,
    vectorized=True,
    acceleration=lambda t: AMPLITUDE * OMEGA * np.cos(OMEGA * np.asarray(t)[:, None]),
    integral=lambda t: AMPLITUDE / OMEGA * (1 - np.cos(OMEGA * np.asarray(t)[:, None])),
)
settings = SimulationSettings(duration=args.duration)
q0 = np.array([0.0, -1.2, 1.4, -0.3, 1.2, 0.0])
print(
    f"UR5, inertia x1.3 and 2 kg payload behind DC motors; "
    f"T = {settings.duration:g} s, h = {settings.step:g} s"
)

# %%
# Inverse dynamics and the compensation, each on a fresh plant.
results = {}
for name, ctrl in [
    ("id", InverseDynamicsVelocityController.paper(ur5)),
    ("smc", SlidingModeCompensatedController.paper(ur5, law="reduced", delta=0.01)),
]:
    result = simulate(Plant(true, MotorParameters()), ctrl, ref, settings, q0=q0)
    results[name] = result
    m = result.metrics
    print(
        f"{name:<4} L2_T = {m.L2:.4g} rad/s  max|e| = {m.max_abs_error:.3g} rad/s  "
        f"({result.metrics.steps} steps in {result.wall_time:.1f} s)"
    )
    if args.out is not None:
        log = result.log
        log.save(args.out / f"{name}.npz")
        export_html(ur5, log.t, log.q, log.q_ref, args.out / f"{name}.html")

# %%
# The velocity error of inverse dynamics alone, per joint.
fig = results["id"].plot(signals=["error"])
