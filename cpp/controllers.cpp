// The built-in controllers (see controllers.hpp), operation for operation as their Python
// step(). Notation of the Python code: e = q̃̇ = q̇_d − q̇, ξ = ψ_d − ψ with ψ = q − q(0).
#include "controllers.hpp"

#include "switching.hpp"

#include <cmath>
#include <stdexcept>
#include <string>
#include <utility>

namespace smcvel
{
  namespace
  {
    void check_joints(const char * kind, std::size_t joints, int n)
    {
      if (static_cast<int>(joints) != n)
        throw std::invalid_argument(std::string(kind) + ": " + std::to_string(joints)
                                    + " joints of constants, expected n = " + std::to_string(n));
    }

    // A law of joints J evaluated with RNEA on the nominal model (or none: model-free)
    template<typename J>
    class Law : public Controller
    {
    public:
      Law(const char * kind, const std::vector<J> & joints, int n, int n_signals, WorkspacePtr model,
          bool needs_model)
      : n_(n)
      , joints_(joints)
      , n_signals_(n_signals)
      , model_(std::move(model))
      {
        check_joints(kind, joints.size(), n);
        if (needs_model && (!model_ || workspace_nv(*model_) != n_))
          throw std::invalid_argument(std::string(kind) + " needs its nominal model with nv = "
                                      + std::to_string(n_));
        acc_.assign(n_, 0.0);
      }
      int n_signals() const override { return n_signals_; }

    protected:
      double * row(double * sig, int r) const { return sig + r * n_; }

      int n_;
      std::vector<J> joints_;
      int n_signals_;
      WorkspacePtr model_;
      Vector acc_;
    };

    // InverseDynamicsVelocityController.step. Signals: xi, v, tau.
    class InverseDynamics final : public Law<InverseDynamicsJoint>
    {
    public:
      InverseDynamics(const InverseDynamicsSpec & s, int n, WorkspacePtr m)
      : Law("InverseDynamicsSpec", s.joints, n, 3, std::move(m), true)
      {
        xi_.assign(n_, 0.0);
      }
      void step(double, const double * q, const double * v, const double * ref, double * u, double * sig) override
      {
        const int n = n_;
        for (int j = 0; j < n; ++j)
        {
          const InverseDynamicsJoint & c = joints_[j];
          const double xi = ref[c.jp] - q[j] + c.q0;                         // ξ = ψ_d − ψ
          acc_[j] = ref[c.ja] + c.kv * (ref[c.jv] - v[j]) + c.ki * xi; // v of eq. 5
          xi_[j] = xi;
        }
        rnea(*model_, q, v, acc_.data(), u); // eq. 4
        if (sig != nullptr)
          for (int j = 0; j < n; ++j)
          {
            row(sig, 0)[j] = xi_[j];
            row(sig, 1)[j] = acc_[j];
            row(sig, 2)[j] = u[j];
          }
      }

    private:
      Vector xi_;
    };

    std::int64_t switching_code(const std::string & name)
    {
      if (name == "eq56")
        return SWITCH_EQ56;
      if (name == "sat")
        return SWITCH_SAT;
      if (name == "sign")
        return SWITCH_SIGN;
      if (name == "tanh")
        return SWITCH_TANH;
      throw std::invalid_argument("SlidingModeSpec: unknown switching function '" + name + "'");
    }

    // SlidingModeCompensatedController.step and _record.
    // Signals: xi, zeta, s, s1, v, du_sl, u_sl, a, tau.
    class SlidingMode final : public Law<SlidingModeJoint>
    {
    public:
      SlidingMode(const SlidingModeSpec & s, int n, WorkspacePtr m)
      : Law("SlidingModeSpec", s.joints, n, 9, std::move(m), true)
      , half_period_(s.half_period)
      , on_error_(s.beta_on_error)
      , switching_(switching_code(s.switching))
      {
        for (Vector * x : {&zeta_, &xi_prev_, &e_, &xi_, &s_, &du_})
          x->assign(n_, 0.0);
      }
      void step(double, const double * q, const double * v, const double * ref, double * u, double * sig) override
      {
        const int n = n_;
        const double hh = half_period_;
        for (int j = 0; j < n; ++j)
        {
          const SlidingModeJoint & c = joints_[j];
          const double e = ref[c.jv] - v[j];                   // q̃̇
          const double xi = ref[c.jp] - q[j] + c.q0;           // ξ = ψ_d − ψ
          const double z = zeta_[j] + hh * (xi + xi_prev_[j]); // ζ = ∫ξ, trapezoid rule
          zeta_[j] = z;
          xi_prev_[j] = xi;
          const double sj = e + c.c * xi; // eq. 35
          const double du = (c.alpha + c.beta * std::abs(on_error_ ? e : v[j]) + c.gamma * std::abs(xi))
                            * phi(switching_, sj, c.delta); // eq. 47
          acc_[j] = ref[c.ja] + c.kv_e * e + c.ki_e * xi - c.kz * z + du; // v + u_sl, eqs. 5, 46, 47
          e_[j] = e;
          xi_[j] = xi;
          s_[j] = sj;
          du_[j] = du;
        }
        rnea(*model_, q, v, acc_.data(), u); // eq. 30
        if (sig != nullptr)
          for (int j = 0; j < n; ++j)
          {
            const SlidingModeJoint & c = joints_[j];
            const double s1 = xi_[j] + c.c * zeta_[j]; // eq. 41
            row(sig, 0)[j] = xi_[j];
            row(sig, 1)[j] = zeta_[j];
            row(sig, 2)[j] = s_[j];
            row(sig, 3)[j] = s1;
            row(sig, 4)[j] = ref[c.ja] + c.kv * e_[j] + c.ki * xi_[j]; // eq. 5
            row(sig, 5)[j] = du_[j];
            row(sig, 6)[j] = du_[j] - c.ks1 * s1 + (c.ae * e_[j] + c.ax * xi_[j]); // eq. 46
            row(sig, 7)[j] = acc_[j];
            row(sig, 8)[j] = u[j];
          }
      }

    private:
      double half_period_;
      bool on_error_;
      std::int64_t switching_;
      Vector zeta_, xi_prev_, e_, xi_, s_, du_;
    };

    // PIGravityController.step. Signals: xi, g, tau.
    class PIGravity final : public Law<PIGravityJoint>
    {
    public:
      PIGravity(const PIGravitySpec & s, int n, WorkspacePtr m)
      : Law("PIGravitySpec", s.joints, n, 3, std::move(m), true)
      {
        g_.assign(n_, 0.0);
        xi_.assign(n_, 0.0);
      }
      void step(double, const double * q, const double * v, const double * ref, double * u, double * sig) override
      {
        const int n = n_;
        gravity(*model_, q, g_.data());
        for (int j = 0; j < n; ++j)
        {
          const PIGravityJoint & c = joints_[j];
          const double xi = ref[c.jp] - q[j] + c.q0;
          u[j] = g_[j] + c.kp * (ref[c.jv] - v[j]) + c.ki * xi;
          xi_[j] = xi;
        }
        if (sig != nullptr)
          for (int j = 0; j < n; ++j)
          {
            row(sig, 0)[j] = xi_[j];
            row(sig, 1)[j] = g_[j];
            row(sig, 2)[j] = u[j];
          }
      }

    private:
      Vector g_, xi_;
    };

    // BoundaryLayerSlidingModeController.step. Signals: xi, s, sat, a, tau.
    class BoundaryLayer final : public Law<BoundaryLayerJoint>
    {
    public:
      BoundaryLayer(const BoundaryLayerSpec & s, int n, WorkspacePtr m)
      : Law("BoundaryLayerSpec", s.joints, n, 5, std::move(m), true)
      {
        for (Vector * x : {&xi_, &s_, &x_})
          x->assign(n_, 0.0);
      }
      void step(double, const double * q, const double * v, const double * ref, double * u, double * sig) override
      {
        const int n = n_;
        for (int j = 0; j < n; ++j)
        {
          const BoundaryLayerJoint & c = joints_[j];
          const double e = ref[c.jv] - v[j];
          const double xi = ref[c.jp] - q[j] + c.q0;
          const double sj = e + c.lam * xi;
          double x = sj * c.inv_phi;
          x = x > 1.0 ? 1.0 : (x < -1.0 ? -1.0 : x); // sat(s/Φ)
          acc_[j] = ref[c.ja] + c.lam * e + c.kd * sj + c.k * x;
          xi_[j] = xi;
          s_[j] = sj;
          x_[j] = x;
        }
        rnea(*model_, q, v, acc_.data(), u);
        if (sig != nullptr)
          for (int j = 0; j < n; ++j)
          {
            row(sig, 0)[j] = xi_[j];
            row(sig, 1)[j] = s_[j];
            row(sig, 2)[j] = x_[j];
            row(sig, 3)[j] = acc_[j];
            row(sig, 4)[j] = u[j];
          }
      }

    private:
      Vector xi_, s_, x_;
    };

    // SuperTwistingController.step; state w (0 at reset).
    // Signals: xi, s, v, w, u_st, a, tau.
    class SuperTwisting final : public Law<SuperTwistingJoint>
    {
    public:
      SuperTwisting(const SuperTwistingSpec & s, int n, WorkspacePtr m)
      : Law("SuperTwistingSpec", s.joints, n, 7, std::move(m), true)
      {
        for (Vector * x : {&w_, &xi_, &s_, &v_, &wu_, &ust_})
          x->assign(n_, 0.0);
      }
      void step(double, const double * q, const double * v, const double * ref, double * u, double * sig) override
      {
        const int n = n_;
        for (int j = 0; j < n; ++j)
        {
          const SuperTwistingJoint & c = joints_[j];
          const double e = ref[c.jv] - v[j];
          const double xi = ref[c.jp] - q[j] + c.q0;
          const double sj = e + c.c * xi; // eq. 35
          const double sg = phi_sign(sj);
          const double w = w_[j];
          const double ust = c.k1 * std::sqrt(std::abs(sj)) * sg + w;
          w_[j] = w + c.dk2 * sg; // ẇ = k2 sign(s), forward Euler over Tc
          const double vj = ref[c.ja] + c.kv * e + c.ki * xi; // eq. 5
          acc_[j] = vj + ust;
          xi_[j] = xi;
          s_[j] = sj;
          v_[j] = vj;
          wu_[j] = w;
          ust_[j] = ust;
        }
        rnea(*model_, q, v, acc_.data(), u); // eq. 30
        if (sig != nullptr)
          for (int j = 0; j < n; ++j)
          {
            row(sig, 0)[j] = xi_[j];
            row(sig, 1)[j] = s_[j];
            row(sig, 2)[j] = v_[j];
            row(sig, 3)[j] = wu_[j];
            row(sig, 4)[j] = ust_[j];
            row(sig, 5)[j] = acc_[j];
            row(sig, 6)[j] = u[j];
          }
      }

    private:
      Vector w_, xi_, s_, v_, wu_, ust_;
    };

    // TimeDelayEstimationController.step; state q̇_{k−1} (q̇(0) at reset), τ_{k−1} = 0.
    // Signals: xi, a_hat, n_hat, v, tau.
    class TimeDelay final : public Law<TimeDelayJoint>
    {
    public:
      TimeDelay(const TimeDelaySpec & s, int n, WorkspacePtr m)
      : Law("TimeDelaySpec", s.joints, n, 5, std::move(m), false)
      , inv_period_(s.inv_period)
      {
        if (static_cast<int>(s.v0.size()) != n_)
          throw std::invalid_argument("TimeDelaySpec: v0 must have n values");
        v_prev_ = s.v0;
        for (Vector * x : {&tau_prev_, &xi_, &a_, &nh_, &v_})
          x->assign(n_, 0.0);
      }
      void step(double, const double * q, const double * v, const double * ref, double * u, double * sig) override
      {
        const int n = n_;
        for (int j = 0; j < n; ++j)
        {
          const TimeDelayJoint & c = joints_[j];
          const double e = ref[c.jv] - v[j];
          const double xi = ref[c.jp] - q[j] + c.q0;
          const double a_hat = (v[j] - v_prev_[j]) * inv_period_; // q̈_{k−1}, backward difference
          const double n_hat = tau_prev_[j] - c.mbar * a_hat;     // N̂ = τ_{k−1} − M̄ q̈_{k−1}
          const double vj = ref[c.ja] + c.kv * e + c.ki * xi;     // eq. 5
          const double uj = n_hat + c.mbar * vj;
          tau_prev_[j] = uj;
          v_prev_[j] = v[j];
          u[j] = uj;
          xi_[j] = xi;
          a_[j] = a_hat;
          nh_[j] = n_hat;
          v_[j] = vj;
        }
        if (sig != nullptr)
          for (int j = 0; j < n; ++j)
          {
            row(sig, 0)[j] = xi_[j];
            row(sig, 1)[j] = a_[j];
            row(sig, 2)[j] = nh_[j];
            row(sig, 3)[j] = v_[j];
            row(sig, 4)[j] = u[j];
          }
      }

    private:
      double inv_period_;
      Vector v_prev_, tau_prev_, xi_, a_, nh_, v_;
    };

    // ConstantCommand.step. No signals.
    class Constant final : public Controller
    {
    public:
      Constant(const ConstantSpec & s, int n)
      : command_(s.command)
      {
        check_joints("ConstantSpec", command_.size(), n);
      }
      void step(double, const double *, const double *, const double *, double * u, double *) override
      {
        std::copy(command_.begin(), command_.end(), u);
      }
      int n_signals() const override { return 0; }

    private:
      Vector command_;
    };
  } // namespace

  std::unique_ptr<Controller> make_controller(const InverseDynamicsSpec & s, int n, WorkspacePtr m)
  {
    return std::make_unique<InverseDynamics>(s, n, std::move(m));
  }
  std::unique_ptr<Controller> make_controller(const SlidingModeSpec & s, int n, WorkspacePtr m)
  {
    return std::make_unique<SlidingMode>(s, n, std::move(m));
  }
  std::unique_ptr<Controller> make_controller(const PIGravitySpec & s, int n, WorkspacePtr m)
  {
    return std::make_unique<PIGravity>(s, n, std::move(m));
  }
  std::unique_ptr<Controller> make_controller(const BoundaryLayerSpec & s, int n, WorkspacePtr m)
  {
    return std::make_unique<BoundaryLayer>(s, n, std::move(m));
  }
  std::unique_ptr<Controller> make_controller(const SuperTwistingSpec & s, int n, WorkspacePtr m)
  {
    return std::make_unique<SuperTwisting>(s, n, std::move(m));
  }
  std::unique_ptr<Controller> make_controller(const TimeDelaySpec & s, int n, WorkspacePtr m)
  {
    return std::make_unique<TimeDelay>(s, n, std::move(m));
  }
  std::unique_ptr<Controller> make_controller(const ConstantSpec & s, int n, WorkspacePtr)
  {
    return std::make_unique<Constant>(s, n);
  }
} // namespace smcvel
