// The built-in controllers, each mirroring the step() of its Python class:
//
//   "id"       InverseDynamicsVelocityController (eqs. 4-6)   control/inverse_dynamics.py
//   "smc"      SlidingModeCompensatedController (eq. 30)      control/sliding_mode.py
//   "pi"       PIGravityController                            control/pi_gravity.py
//   "bl-smc"   BoundaryLayerSlidingModeController             control/boundary_layer.py
//   "st-smc"   SuperTwistingController                        control/super_twisting.py
//   "tde"      TimeDelayEstimationController                  control/time_delay.py
//   "constant" ConstantCommand                                control/base.py
//
// Each takes the per-joint constants its Python twin precomputes in reset() (the `_joint`
// tuples, built in smcvel_pin.sim.native_specs.controller_spec) as a table with one row per
// joint, and writes its signals (those of the Python signals(), in the same order) when
// asked to.
#pragma once

#include "smcvel_native.hpp"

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

  struct ControllerSpec
  {
    std::string kind;
    int n = 0;
    int columns = 0;
    Vector joint;  // n rows of `columns` constants
    Vector params; // the per-controller scalars
    Vector state;  // initial state after reset (TDE: q̇_{−1}), n values or empty
  };

  // The controller `spec.kind`; `model` is the nominal model (nullptr for TDE and the
  // constant command). Throws std::invalid_argument on a bad spec.
  std::unique_ptr<Controller> make_controller(const ControllerSpec & spec, WorkspacePtr model);
} // namespace smcvel
