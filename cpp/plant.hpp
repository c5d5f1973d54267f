// The true plant: drive → DC motors → rigid body, with its state (q, q̇, i).
// Mirrors smcvel_pin/sim/plant.py (class Plant) with the constants Plant.configure()
// precomputed in Python (smcvel_pin.sim.plant.PlantSpec), so that both use the same numbers.
#pragma once

#include "smcvel_native.hpp"

#include <optional>

namespace smcvel
{
  // Plant.configure's constants (smcvel_pin.sim.plant.PlantSpec, mirrored field by field).
  struct DriveJoint // V = a·sat(u, ±limit) + b·q̇ [V]
  {
    double a = 0.0, b = 0.0;
    double limit = 0.0; // the command limit of the amplifier's current limit [N·m]; inf: none
  };
  struct MotorJoint // the exact current update and the Lawson RK4 factors
  {
    double kb = 0.0;          // Kb [V·s/rad]
    double inv_r = 0.0;       // 1/R [1/Ω]
    double decay = 0.0;       // e^(−hR/L)
    double mean_factor = 0.0; // (1 − e^(−hR/L))/(hR/L)
    double inv_l = 0.0;       // 1/L [1/H]
    double half_decay = 0.0;  // e^(−hR/2L)
  };
  struct TorqueJoint // τ = k·x − b·q̇ − f_c sign(q̇) [N·m], Karnopp's band |q̇| < dv if f_s > 0
  {
    double k = 0.0, b = 0.0, fc = 0.0;
    double fs = 0.0; // static friction f_s [N·m] (0: none)
    double dv = 0.0; // stick band [rad/s]
  };
  struct PlantSpec
  {
    double h = 0.0;    // integration step [s]
    bool rk4 = false;  // false: semi-implicit Euler
    bool motor = true; // false: the ideal drive (the command is the joint torque)
    std::optional<double> voltage_limit; // |V| clipped to it when set [V]
    std::vector<DriveJoint> drive;       // empty for the ideal drive
    std::vector<MotorJoint> motors;      // empty for the ideal drive
    std::vector<TorqueJoint> torque;
    bool karnopp = false; // Karnopp's law on the joints with f_s > 0 (false: the Coulomb law)
  };

  class Plant
  {
  public:
    Plant(PlantSpec spec, int n, WorkspacePtr truth);

    // Plant.reset: the state (q, q̇, i), and V, ī, τ of the last step zeroed.
    void reset(const double * q0, const double * v0, const double * i0);
    // Plant.step: advance one step h with the command u held over it.
    void step(const double * u);
    // Plant.outputs: (V, τ) the drive and motors apply at the current state for u, no step.
    void outputs(const double * u, double * V, double * tau) const;

    int n() const { return n_; }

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
    int n_;
    WorkspacePtr truth_;
    // RK4 scratch: stages 1..4 of q̇, q̈, current, forcing and torque
    Vector acc_, V1_, q2_, q3_, q4_, v2_, v3_, v4_, c2_, c3_, c4_, a_[4], g_[4], t_[4], E_, E2_;
    // Karnopp: whether any joint has it; each joint's mode over the step (0 free, 1 sliding,
    // 2 stuck), whether it is in the stick band, the band's friction torque, RNEA(q, q̇, 0)
    // and its zero acceleration
    bool stick_ = false;
    std::vector<int> mode_, band_;
    Vector held_, bias_, zeros_;
  };
} // namespace smcvel
