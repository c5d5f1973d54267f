// The built-in controllers, each mirroring the step() of its Python class:
//
//   InverseDynamicsSpec  InverseDynamicsVelocityController (eqs. 4-6)  control/inverse_dynamics.py
//   SlidingModeSpec      SlidingModeCompensatedController (eq. 30)     control/sliding_mode.py
//   PIGravitySpec        PIGravityController                           control/pi_gravity.py
//   BoundaryLayerSpec    BoundaryLayerSlidingModeController            control/boundary_layer.py
//   SuperTwistingSpec    SuperTwistingController                       control/super_twisting.py
//   TimeDelaySpec        TimeDelayEstimationController                 control/time_delay.py
//   ConstantSpec         ConstantCommand                               control/base.py
//
// Each takes the constants its Python twin computes in reset() (its `constants`, a frozen
// dataclass of the same name whose fields these structs mirror one for one, bound in
// bindings.cpp; tests/native/test_specs.py checks the names), and writes its signals
// (those of the Python signals(), in the same order) when asked to. A new law: its structs
// here, a make_controller overload, its bindings and one line of the factory in
// bindings.cpp (controller_factories).
#pragma once

#include "smcvel_native.hpp"

#include <string>

namespace smcvel
{
  class Controller
  {
  public:
    virtual ~Controller() = default;

    // One control step at time t [s]: the command u (n values) from the measured q [rad],
    // q̇ [rad/s] and the reference row ref = [q̇_d (n), q̈_d (n), ψ_d (n)]. With
    // sig != nullptr, also the signals, n_signals() rows of n values (the built-in laws
    // are time-invariant and ignore t; a Python controller gets it).
    virtual void step(double t, const double * q, const double * v, const double * ref, double * u,
                      double * sig) = 0;
    // False when step() calls into Python (the loop must then keep the GIL).
    virtual bool releases_gil() const { return true; }
    virtual int n_signals() const = 0;
  };

  // Where a joint's q̇_d, q̈_d, ψ_d are in the reference row (j, n + j, 2n + j).
  // ---- InverseDynamicsVelocityController (eqs. 4-6)
  struct InverseDynamicsJoint
  {
    double kv = 0.0, ki = 0.0; // Kv [1/s], Ki [1/s²]
    double q0 = 0.0;           // q(0) [rad]
    std::int64_t jv = 0, ja = 0, jp = 0;
  };
  struct InverseDynamicsSpec
  {
    std::vector<InverseDynamicsJoint> joints;
  };

  // ---- SlidingModeCompensatedController (eqs. 30, 35, 41, 46, 47)
  struct SlidingModeJoint
  {
    double kv_e = 0.0;  // Kv + a_e [1/s]
    double ki_e = 0.0;  // Ki + a_ξ − ks1 [1/s²]
    double kz = 0.0;    // ks1·C [1/s³]
    double c = 0.0;     // C [1/s]
    double alpha = 0.0, beta = 0.0, gamma = 0.0, delta = 0.0; // eq. 47, δ of φ
    double q0 = 0.0;
    std::int64_t jv = 0, ja = 0, jp = 0;
    double kv = 0.0, ki = 0.0, ks1 = 0.0, ae = 0.0, ax = 0.0; // for the signals (eqs. 5, 46)
  };
  struct SlidingModeSpec
  {
    std::vector<SlidingModeJoint> joints;
    double half_period = 0.0; // Tc/2 [s], the trapezoid rule of ζ = ∫ξ
    bool beta_on_error = true;
    std::string switching = "eq56"; // φ: eq56, sat, sign, tanh
  };

  // ---- PIGravityController
  struct PIGravityJoint
  {
    double kp = 0.0, ki = 0.0, q0 = 0.0;
    std::int64_t jv = 0, jp = 0;
  };
  struct PIGravitySpec
  {
    std::vector<PIGravityJoint> joints;
  };

  // ---- BoundaryLayerSlidingModeController
  struct BoundaryLayerJoint
  {
    double lam = 0.0, kd = 0.0, k = 0.0, inv_phi = 0.0, q0 = 0.0; // λ, κ, k, 1/Φ
    std::int64_t jv = 0, ja = 0, jp = 0;
  };
  struct BoundaryLayerSpec
  {
    std::vector<BoundaryLayerJoint> joints;
  };

  // ---- SuperTwistingController
  struct SuperTwistingJoint
  {
    double kv = 0.0, ki = 0.0, c = 0.0, k1 = 0.0, dk2 = 0.0, q0 = 0.0; // dk2 = Tc·k2
    std::int64_t jv = 0, ja = 0, jp = 0;
  };
  struct SuperTwistingSpec
  {
    std::vector<SuperTwistingJoint> joints;
  };

  // ---- TimeDelayEstimationController
  struct TimeDelayJoint
  {
    double mbar = 0.0, kv = 0.0, ki = 0.0, q0 = 0.0;
    std::int64_t jv = 0, ja = 0, jp = 0;
  };
  struct TimeDelaySpec
  {
    std::vector<TimeDelayJoint> joints;
    double inv_period = 0.0; // 1/Tc [1/s]
    Vector v0;               // q̇(0), the first backward difference's q̇_{−1}
  };

  // ---- ConstantCommand
  struct ConstantSpec
  {
    Vector command;
  };

  // The controllers; `model` is the nominal model (TDE and the constant command take
  // none). Throw std::invalid_argument on a spec that does not fit n.
  std::unique_ptr<Controller> make_controller(const InverseDynamicsSpec & s, int n, WorkspacePtr model);
  std::unique_ptr<Controller> make_controller(const SlidingModeSpec & s, int n, WorkspacePtr model);
  std::unique_ptr<Controller> make_controller(const PIGravitySpec & s, int n, WorkspacePtr model);
  std::unique_ptr<Controller> make_controller(const BoundaryLayerSpec & s, int n, WorkspacePtr model);
  std::unique_ptr<Controller> make_controller(const SuperTwistingSpec & s, int n, WorkspacePtr model);
  std::unique_ptr<Controller> make_controller(const TimeDelaySpec & s, int n, WorkspacePtr model);
  std::unique_ptr<Controller> make_controller(const ConstantSpec & s, int n, WorkspacePtr model);
} // namespace smcvel
