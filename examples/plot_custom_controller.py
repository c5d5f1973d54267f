"""
Your own controller
===================

Plug your own controller into the simulator: a velocity PI on gravity compensation,
compared with the paper's sliding-mode compensated controller on the same true plant.

    python examples/plot_custom_controller.py [--duration 1.0] [--loop hybrid]

Under the default loop ("auto") the PI runs on the Python loop and the paper's
controller natively; ``--loop hybrid`` calls both controllers' Python steps from the
native loop, ``--loop python`` runs all in Python: the same numbers, to every digit
printed.
"""

from __future__ import annotations

import argparse

import numpy as np

from smcvel_pin import (
    Controller,
    PaperReference,
    Plant,
    RobotModel,
    SimulationSettings,
    SlidingModeCompensatedController,
    load_robot,
    simulate,
)
from smcvel_pin.sim import LOOP_NAMES, native

#: The loops this example can run: not "native" (GravityPI has no C++ form: every native
#: trip of it ends in NativeUnavailableError), and "hybrid" only where the C++ loop is built.
LOOPS = tuple(b for b in LOOP_NAMES if b != "native" and (b != "hybrid" or native.available()))

# the docstring's line breaks kept (its usage line stays a line)
parser = argparse.ArgumentParser(
    description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter
)
parser.add_argument("--duration", type=float, default=1.0, help="trip time T [s] (1)")
parser.add_argument(
    "--loop",
    choices=LOOPS,
    default="auto",
    help="the simulation loop (auto); no native: GravityPI is a Python controller with "
    "no C++ form"
    + (
        " (hybrid runs its Python step in the C++ loop)"
        if native.available()
        else f"; no hybrid: the C++ loop is off here ({native.unavailable_reason()})"
    ),
)
args = parser.parse_args()


# %%
# A controller is a class with ``reset`` and ``compute``: ``compute(t, q, v, ref)``
# returns the drive's command (a torque [N·m] for the default torque drive); ``ref``
# holds q̇_d, q̈_d and ψ_d. The simulator calls it every control period and holds its
# output (zero-order hold).
class GravityPI(Controller):
    """tau = g(q) + Kp e + Ki int(e), e = qd_dot - q_dot, on the nominal model."""

    def __init__(self, robot: RobotModel, kp: float, ki: float) -> None:
        super().__init__(robot.nv)
        self.robot, self.kp, self.ki = robot, kp, ki

    def reset(self, t0, q0, v0, period):  # type: ignore[no-untyped-def]
        super().reset(t0, q0, v0, period)
        self.z = np.zeros(self.nv)

    def compute(self, t, q, v, ref):  # type: ignore[no-untyped-def]
        e = ref.velocity - v
        self.z += self.period * e
        return self.robot.gravity(q) + self.kp * e + self.ki * self.z


# %%
# Both controllers on the paper's true plant (links ×1.5, 3 kg payload).
arm = load_robot("paper")
true = arm.perturbed(inertia_scale=1.5, payload=3.0)
settings = SimulationSettings(duration=args.duration)
print(
    f"paper arm, inertia x1.5 and 3 kg payload behind DC motors; "
    f"T = {settings.duration:g} s, h = {settings.step:g} s"
)
results = {}
for name, ctrl in [
    ("gravity + PI", GravityPI(arm, kp=400.0, ki=4000.0)),
    ("paper SMC", SlidingModeCompensatedController.paper(arm)),
]:
    result = simulate(Plant(true), ctrl, PaperReference(), settings, loop=args.loop)
    results[name] = result
    m = result.metrics
    print(
        f"{name:<14} L2_T = {m.L2:.4g} rad/s   max|e| = {m.max_abs_error:.3g} rad/s   "
        f"({result.wall_time:.1f} s wall, {result.loop} loop)"
    )

# %%
# The PI's velocity error per joint: without feedforward it lags the reference.
fig = results["gravity + PI"].plot(signals=["error"])
