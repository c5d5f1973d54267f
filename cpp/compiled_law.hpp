// A user's control law compiled by numba (smcvel_pin/control/compiled.py), stepped from the
// native loop without the interpreter: every control period the loop calls the law's C
// entry point (a numba.cfunc) at its address,
//
//     int law(double t, const double * q, const double * v, const double * ref,
//             double * state, const double * params, void * model, double * u)
//
// with q [rad], v [rad/s] (n values), ref = [q̇_d, q̈_d, ψ_d] (3n), the law's own state
// and parameters (sizes fixed when it was compiled), `model` the nominal model's workspace
// (nullptr when the law has none) and u the command (n values, NaN before the call: an
// entry the law does not write stays NaN and the run stops as diverged). 0 is success;
// any other value (the law's own code, or −1 for an exception raised inside it, which
// compiled code cannot raise further) makes the step fail: the GIL is taken and the
// Python callback `on_error(code, t, q, v, ref, state_before)` raises the loop's typed
// error (ControllerFailedError with time and step), which propagates as a Python error
// (in a batch, run_chunks keeps it in the run's `raised`).
//
// The law reaches the nominal model through the two C functions below, whose addresses
// compiled_law_symbols() gives to Python (numba calls them through ctypes). They check the
// sizes (a wrong one returns 1 and changes nothing) and call the same Pinocchio
// algorithms as the built-in laws (rnea.cpp), bit for bit as Python's pinocchio.rnea and
// pinocchio.computeGeneralizedGravity.
#pragma once

#include "controllers.hpp"

#include <nanobind/nanobind.h>

#include <algorithm>
#include <cstdint>
#include <limits>
#include <stdexcept>
#include <string>

namespace smcvel
{
  namespace nb = nanobind;

  extern "C"
  {
    // τ = RNEA(q, q̇, a) on the model of workspace `ws`, each array of n values (n = nv).
    inline int smcvel_law_rnea(void * ws, std::int64_t n, const double * q, const double * v,
                               const double * a, double * tau) noexcept
    {
      if (ws == nullptr || n != workspace_nv(*static_cast<Workspace *>(ws)))
        return 1;
      rnea(*static_cast<Workspace *>(ws), q, v, a, tau);
      return 0;
    }

    // g(q), the generalized gravity, on the model of workspace `ws`.
    inline int smcvel_law_gravity(void * ws, std::int64_t n, const double * q, double * g) noexcept
    {
      if (ws == nullptr || n != workspace_nv(*static_cast<Workspace *>(ws)))
        return 1;
      gravity(*static_cast<Workspace *>(ws), q, g);
      return 0;
    }
  }

  // The addresses of the model functions a compiled law calls (for ctypes).
  inline nb::dict compiled_law_symbols()
  {
    nb::dict d;
    d["rnea"] = reinterpret_cast<std::uintptr_t>(&smcvel_law_rnea);
    d["gravity"] = reinterpret_cast<std::uintptr_t>(&smcvel_law_gravity);
    return d;
  }

  // What a CompiledLaw is stepped with: the Python CompiledLawSpec
  // (smcvel_pin/control/compiled.py) field for field (tests/native/test_specs.py).
  struct CompiledLawSpec
  {
    std::uintptr_t address = 0; // the law's C entry point (a numba.cfunc)
    std::int64_t nv = 0;        // joints: q, v, u have nv values, ref 3 nv
    Vector params;              // the law's parameters
    Vector state;               // its state after reset()
    std::int64_t n_signals = 0; // the first n_signals nv values of the state are its signals
    nb::object on_error;        // on_error(code, t, q, v, ref, state_before): raises
  };

  class CompiledLaw final : public Controller
  {
  public:
    using Entry = int (*)(double, const double *, const double *, const double *, double *,
                          const double *, void *, double *);

    // Each run owns its law: its parameters, its state (and the state before the step, for
    // the error callback) and its model workspace, so runs step on several threads at once
    // (run_chunks); only the error path takes the GIL.
    CompiledLaw(const CompiledLawSpec & spec, int n, WorkspacePtr model)
    : n_(n)
    , model_(std::move(model))
    , params_(spec.params)
    , state_(spec.state)
    , before_(spec.state)
    , entry_(reinterpret_cast<Entry>(spec.address))
    , n_signals_(static_cast<int>(spec.n_signals))
    , on_error_(spec.on_error)
    {
      if (spec.nv != n)
        throw std::invalid_argument("a compiled law for nv = " + std::to_string(spec.nv)
                                    + ", expected n = " + std::to_string(n));
      if (entry_ == nullptr || spec.n_signals < 0
          || static_cast<std::size_t>(spec.n_signals) * static_cast<std::size_t>(n) > state_.size())
        throw std::invalid_argument("a compiled law's address or signals are not valid");
      if (!on_error_.is_valid() || on_error_.is_none())
        throw std::invalid_argument("a compiled law needs its on_error callback");
      if (model_ && workspace_nv(*model_) != n_)
        throw std::invalid_argument("a compiled law's model has another nv");
      // never a null pointer to an empty array (numba builds arrays from them)
      params_.push_back(0.0);
      state_.push_back(0.0);
      before_.push_back(0.0);
    }

    void step(double t, const double * q, const double * v, const double * ref, double * u,
              double * sig) override
    {
      const int n = n_;
      std::copy(state_.begin(), state_.end(), before_.begin());
      std::fill(u, u + n, std::numeric_limits<double>::quiet_NaN());
      const int code = entry_(t, q, v, ref, state_.data(), params_.data(), model_.get(), u);
      if (code != 0)
        fail(code, t, q, v, ref);
      if (sig != nullptr)
        std::copy(state_.begin(), state_.begin() + static_cast<std::ptrdiff_t>(n_signals_) * n, sig);
    }

    int n_signals() const override { return n_signals_; }

  private:
    [[noreturn]] void fail(int code, double t, const double * q, const double * v, const double * ref)
    {
      nb::gil_scoped_acquire gil; // the loop runs without the GIL (one run, or a batch's thread)
      const int n = n_;
      nb::list ql, vl, rl, sl;
      for (int j = 0; j < n; ++j)
      {
        ql.append(q[j]);
        vl.append(v[j]);
      }
      for (int j = 0; j < 3 * n; ++j)
        rl.append(ref[j]);
      for (std::size_t k = 0; k + 1 < before_.size(); ++k)
        sl.append(before_[k]);
      on_error_(code, t, ql, vl, rl, sl); // raises the loop's typed error (nb::python_error)
      throw std::logic_error("a compiled law's on_error must raise");
    }

    int n_;
    WorkspacePtr model_;
    Vector params_, state_, before_;
    Entry entry_ = nullptr;
    int n_signals_ = 0;
    nb::object on_error_;
  };

  // The compiled law of a CompiledLawSpec (bindings.cpp's controller_factories).
  inline std::unique_ptr<Controller> make_controller(const CompiledLawSpec & spec, int n, WorkspacePtr model)
  {
    return std::make_unique<CompiledLaw>(spec, n, std::move(model));
  }
} // namespace smcvel
