"""Plug your own controller into the simulator: a velocity PI on gravity compensation,
compared with the paper's sliding-mode compensated controller on the same true plant.

    python examples/custom_controller.py [--duration 4.0] [--backend hybrid]

With the default 4 s trip (the paper's) it prints L2_T = 0.3502 rad/s for the PI and
0.002766 rad/s for the paper's controller (the `smcvel-pin paper` figure); over 0.5 s,
0.2779 and 0.003366 rad/s. Under the default loop ("auto") the PI runs on the Python loop
and the paper's controller natively; ``--backend hybrid`` calls both controllers' Python
steps from the native loop, ``--backend python`` runs all in Python: the same numbers.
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
    simulate,
)
from smcvel_pin.sim import LOOP_NAMES, native

#: The loops this example can run: not "native" (GravityPI has no C++ form: every native
#: trip of it ends in NativeUnavailableError), and "hybrid" only where the C++ loop is built.
LOOPS = tuple(b for b in LOOP_NAMES if b != "native" and (b != "hybrid" or native.available()))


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


def main() -> None:
    # the docstring's line breaks kept (its usage line stays a line)
    parser = argparse.ArgumentParser(
        description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter
    )
    parser.add_argument("--duration", type=float, default=4.0, help="trip time T [s] (4)")
    parser.add_argument(
        "--backend",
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
    arm = RobotModel.paper_arm()
    true = arm.perturbed(inertia_scale=1.5, payload=3.0)
    settings = SimulationSettings(duration=args.duration)
    print(
        f"paper arm, inertia x1.5 and 3 kg payload behind DC motors; "
        f"T = {settings.duration:g} s, h = {settings.step:g} s"
    )
    for name, ctrl in [
        ("gravity + PI", GravityPI(arm, kp=400.0, ki=4000.0)),
        ("paper SMC", SlidingModeCompensatedController.paper(arm)),
    ]:
        result = simulate(Plant(true), ctrl, PaperReference(), settings, loop=args.backend)
        m = result.metrics
        print(
            f"{name:<14} L2_T = {m.L2:.4g} rad/s   max|e| = {m.max_abs_error:.3g} rad/s   "
            f"({result.wall_time:.1f} s wall, {result.loop} loop)"
        )


if __name__ == "__main__":
    main()
