// The true plant: drive → DC motors → rigid body, with its state (q, q̇, i).
// Mirrors smcvel_pin/sim/plant.py (class Plant) with the constants Plant.configure()
// precomputed in Python (smcvel_pin.sim.native_specs.plant_spec), so that both use the same numbers.
#pragma once

#include "smcvel_native.hpp"

namespace smcvel
{
  struct PlantSpec
  {
    int n = 0;
    bool motor = true; // false: the ideal drive (the command is the joint torque)
    bool rk4 = false;  // false: semi-implicit Euler
    double h = 0.0;    // integration step [s]
    // Plant._drive_coeffs: V = a·u + b·q̇, clipped to ±limit when limited
    Vector drive_a, drive_b;
    bool limited = false;
    double limit = 0.0;
    // Plant._command_limit: the command clipped to ±limit per joint first (the amplifier's
    // current limit, as a torque command) when clipped
    bool clipped = false;
    Vector command_limit;
    // Plant._exact: Kb, 1/R, e^(−hR/L), (1 − e^(−hR/L))/(hR/L); Plant._lawson: 1/L, e^(−hR/2L)
    Vector kb, inv_r, decay, mean_factor, inv_l, half_decay;
    // Plant._torque_coeffs: τ = k·x − b·q̇ − f_c sign(q̇)
    Vector k, b, fc;
    // Plant._stick: Karnopp's law on the joints with f_s > 0 (static friction [N·m], stick
    // band [rad/s]; f_s = 0: none); karnopp false: no joint has it (or the law is "coulomb")
    bool karnopp = false;
    Vector fs, dv;
  };

  class Plant
  {
  public:
    Plant(PlantSpec spec, WorkspacePtr truth);

    // Plant.reset: the state (q, q̇, i), and V, ī, τ of the last step zeroed.
    void reset(const double * q0, const double * v0, const double * i0);
    // Plant.step: advance one step h with the command u held over it.
    void step(const double * u);
    // Plant.outputs: (V, τ) the drive and motors apply at the current state for u, no step.
    void outputs(const double * u, double * V, double * tau) const;

    int n() const { return spec_.n; }

    Vector q, v, i;                        // state [rad], [rad/s], [A]
    Vector voltage, mean_current, torque; // over the last step [V], [A], [N·m]

  private:
    void voltages(const double * u, const double * vel, double * V) const; // Plant._voltages
    void torques(const double * x, const double * vel, double * tau) const; // Plant._torques
    void euler_motor(const double * u);                                    // Plant._euler_motor
    void euler_advance(const double * x);                                  // Plant._euler_advance
    void karnopp(const double * x, const double * vel, double * tau);      // Plant._karnopp
    void hold(const double * x, const double * vel, double * tau) const;   // Plant._hold
    void stage(const double * u, const double * vel, const double * cur, double * V, double * g,
               double * tau) const;                                        // Plant._stage
    void rk4(const double * u);                                            // Plant._rk4

    PlantSpec spec_;
    WorkspacePtr truth_;
    // RK4 scratch: stages 1..4 of q̇, q̈, current, forcing and torque
    Vector acc_, V1_, q2_, q3_, q4_, v2_, v3_, v4_, c2_, c3_, c4_, a_[4], g_[4], t_[4], E_, E2_;
    // Karnopp: each joint's mode over the step (0 free, 1 sliding, 2 stuck), whether it is in
    // the stick band, the band's friction torque, RNEA(q, q̇, 0) and its zero acceleration
    std::vector<int> mode_, band_;
    Vector held_, bias_, zeros_;
  };
} // namespace smcvel
