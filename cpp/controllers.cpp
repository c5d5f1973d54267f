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
    // Access to one row of the per-joint table: J(j, c)
    struct Table
    {
      const double * data;
      int columns;
      double operator()(int j, int c) const { return data[j * columns + c]; }
    };

    class Base : public Controller
    {
    public:
      Base(const ControllerSpec & spec, int columns, int n_params, int n_signals)
      : n_(spec.n)
      , spec_(spec)
      , n_signals_(n_signals)
      {
        if (spec.columns != columns || static_cast<int>(spec.joint.size()) != columns * n_)
          throw std::invalid_argument("controller '" + spec.kind + "': expected " + std::to_string(columns)
                                      + " constants per joint");
        if (static_cast<int>(spec.params.size()) != n_params)
          throw std::invalid_argument("controller '" + spec.kind + "': expected "
                                      + std::to_string(n_params) + " parameters");
        acc_.assign(n_, 0.0);
      }
      int n_signals() const override { return n_signals_; }

    protected:
      Table J() const { return Table{spec_.joint.data(), spec_.columns}; }
      double * row(double * sig, int r) const { return sig + r * n_; }

      int n_;
      ControllerSpec spec_;
      int n_signals_;
      Vector acc_;
    };

    class ModelBased : public Base
    {
    public:
      ModelBased(const ControllerSpec & spec, int columns, int n_params, int n_signals, WorkspacePtr model)
      : Base(spec, columns, n_params, n_signals)
      , model_(std::move(model))
      {
        if (!model_ || workspace_nv(*model_) != n_)
          throw std::invalid_argument("controller '" + spec.kind + "' needs its nominal model with nv = "
                                      + std::to_string(n_));
      }

    protected:
      WorkspacePtr model_;
    };

    // InverseDynamicsVelocityController.step; joint table: Kv, Ki, q0.
    // Signals: xi, v, tau.
    class InverseDynamics final : public ModelBased
    {
    public:
      InverseDynamics(const ControllerSpec & s, WorkspacePtr m)
      : ModelBased(s, 3, 0, 3, std::move(m))
      {
        xi_.assign(n_, 0.0);
      }
      void step(double, const double * q, const double * v, const double * ref, double * u, double * sig) override
      {
        const Table t = J();
        const int n = n_;
        for (int j = 0; j < n; ++j)
        {
          const double kv = t(j, 0), ki = t(j, 1), q0 = t(j, 2);
          const double xi = ref[2 * n + j] - q[j] + q0;                 // ξ = ψ_d − ψ
          acc_[j] = ref[n + j] + kv * (ref[j] - v[j]) + ki * xi; // v of eq. 5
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

    // SlidingModeCompensatedController.step and _record; joint table: Kv + a_e,
    // Ki + a_ξ − ks1, ks1·C, C, α, β, γ, δ, q0, then Ki, ks1, Kv, a_e, a_ξ (for the
    // signals: u_sl = a_e q̃̇ + a_ξ ξ − ks1 s1 + Δu_sl); parameters: Tc/2,
    // β on the error (1) or on the velocity (0), the switching code.
    // Signals: xi, zeta, s, s1, v, du_sl, u_sl, a, tau.
    class SlidingMode final : public ModelBased
    {
    public:
      SlidingMode(const ControllerSpec & s, WorkspacePtr m)
      : ModelBased(s, 14, 3, 9, std::move(m))
      , half_period_(s.params[0])
      , on_error_(s.params[1] != 0.0)
      , switching_(static_cast<std::int64_t>(s.params[2]))
      {
        for (Vector * x : {&zeta_, &xi_prev_, &e_, &xi_, &s_, &du_})
          x->assign(n_, 0.0);
      }
      void step(double, const double * q, const double * v, const double * ref, double * u, double * sig) override
      {
        const Table t = J();
        const int n = n_;
        const double hh = half_period_;
        for (int j = 0; j < n; ++j)
        {
          const double kv = t(j, 0), kx = t(j, 1), kz = t(j, 2), c = t(j, 3), alpha = t(j, 4),
                       beta = t(j, 5), gamma = t(j, 6), delta = t(j, 7), q0 = t(j, 8);
          const double e = ref[j] - v[j];                  // q̃̇
          const double xi = ref[2 * n + j] - q[j] + q0;    // ξ = ψ_d − ψ
          const double z = zeta_[j] + hh * (xi + xi_prev_[j]); // ζ = ∫ξ, trapezoid rule
          zeta_[j] = z;
          xi_prev_[j] = xi;
          const double sj = e + c * xi; // eq. 35
          const double du = (alpha + beta * std::abs(on_error_ ? e : v[j]) + gamma * std::abs(xi))
                            * phi(switching_, sj, delta); // eq. 47
          acc_[j] = ref[n + j] + kv * e + kx * xi - kz * z + du; // v + u_sl, eqs. 5, 46, 47
          e_[j] = e;
          xi_[j] = xi;
          s_[j] = sj;
          du_[j] = du;
        }
        rnea(*model_, q, v, acc_.data(), u); // eq. 30
        if (sig != nullptr)
          for (int j = 0; j < n; ++j)
          {
            const double c = t(j, 3), ki = t(j, 9), ks1 = t(j, 10), kv = t(j, 11);
            const double ae = t(j, 12), ax = t(j, 13);
            const double s1 = xi_[j] + c * zeta_[j]; // eq. 41
            row(sig, 0)[j] = xi_[j];
            row(sig, 1)[j] = zeta_[j];
            row(sig, 2)[j] = s_[j];
            row(sig, 3)[j] = s1;
            row(sig, 4)[j] = ref[n + j] + kv * e_[j] + ki * xi_[j]; // eq. 5
            row(sig, 5)[j] = du_[j];
            row(sig, 6)[j] = du_[j] - ks1 * s1 + (ae * e_[j] + ax * xi_[j]); // eq. 46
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

    // PIGravityController.step; joint table: Kp, Ki, q0. Signals: xi, g, tau.
    class PIGravity final : public ModelBased
    {
    public:
      PIGravity(const ControllerSpec & s, WorkspacePtr m)
      : ModelBased(s, 3, 0, 3, std::move(m))
      {
        g_.assign(n_, 0.0);
        xi_.assign(n_, 0.0);
      }
      void step(double, const double * q, const double * v, const double * ref, double * u, double * sig) override
      {
        const Table t = J();
        const int n = n_;
        gravity(*model_, q, g_.data());
        for (int j = 0; j < n; ++j)
        {
          const double kp = t(j, 0), ki = t(j, 1), q0 = t(j, 2);
          const double xi = ref[2 * n + j] - q[j] + q0;
          u[j] = g_[j] + kp * (ref[j] - v[j]) + ki * xi;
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

    // BoundaryLayerSlidingModeController.step; joint table: λ, κ, k, 1/Φ, q0.
    // Signals: xi, s, sat, a, tau.
    class BoundaryLayer final : public ModelBased
    {
    public:
      BoundaryLayer(const ControllerSpec & s, WorkspacePtr m)
      : ModelBased(s, 5, 0, 5, std::move(m))
      {
        for (Vector * x : {&xi_, &s_, &x_})
          x->assign(n_, 0.0);
      }
      void step(double, const double * q, const double * v, const double * ref, double * u, double * sig) override
      {
        const Table t = J();
        const int n = n_;
        for (int j = 0; j < n; ++j)
        {
          const double lam = t(j, 0), kd = t(j, 1), k = t(j, 2), inv_phi = t(j, 3), q0 = t(j, 4);
          const double e = ref[j] - v[j];
          const double xi = ref[2 * n + j] - q[j] + q0;
          const double sj = e + lam * xi;
          double x = sj * inv_phi;
          x = x > 1.0 ? 1.0 : (x < -1.0 ? -1.0 : x); // sat(s/Φ)
          acc_[j] = ref[n + j] + lam * e + kd * sj + k * x;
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

    // SuperTwistingController.step; joint table: Kv, Ki, C, k1, Tc·k2, q0.
    // State: w (0 at reset). Signals: xi, s, v, w, u_st, a, tau.
    class SuperTwisting final : public ModelBased
    {
    public:
      SuperTwisting(const ControllerSpec & s, WorkspacePtr m)
      : ModelBased(s, 6, 0, 7, std::move(m))
      {
        for (Vector * x : {&w_, &xi_, &s_, &v_, &wu_, &ust_})
          x->assign(n_, 0.0);
      }
      void step(double, const double * q, const double * v, const double * ref, double * u, double * sig) override
      {
        const Table t = J();
        const int n = n_;
        for (int j = 0; j < n; ++j)
        {
          const double kv = t(j, 0), ki = t(j, 1), c = t(j, 2), k1 = t(j, 3), dk2 = t(j, 4), q0 = t(j, 5);
          const double e = ref[j] - v[j];
          const double xi = ref[2 * n + j] - q[j] + q0;
          const double sj = e + c * xi; // eq. 35
          const double sg = phi_sign(sj);
          const double w = w_[j];
          const double ust = k1 * std::sqrt(std::abs(sj)) * sg + w;
          w_[j] = w + dk2 * sg; // ẇ = k2 sign(s), forward Euler over Tc
          const double vj = ref[n + j] + kv * e + ki * xi; // eq. 5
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

    // TimeDelayEstimationController.step; joint table: M̄, Kv, Ki, q0; parameters: 1/Tc;
    // state: q̇_{k−1} (q̇(0) at reset), τ_{k−1} = 0. Signals: xi, a_hat, n_hat, v, tau.
    class TimeDelay final : public Base
    {
    public:
      explicit TimeDelay(const ControllerSpec & s)
      : Base(s, 4, 1, 5)
      , inv_period_(s.params[0])
      {
        if (static_cast<int>(s.state.size()) != n_)
          throw std::invalid_argument("controller 'tde': expected q̇(0) as its state");
        v_prev_ = s.state;
        for (Vector * x : {&tau_prev_, &xi_, &a_, &nh_, &v_})
          x->assign(n_, 0.0);
      }
      void step(double, const double * q, const double * v, const double * ref, double * u, double * sig) override
      {
        const Table t = J();
        const int n = n_;
        for (int j = 0; j < n; ++j)
        {
          const double mbar = t(j, 0), kv = t(j, 1), ki = t(j, 2), q0 = t(j, 3);
          const double e = ref[j] - v[j];
          const double xi = ref[2 * n + j] - q[j] + q0;
          const double a_hat = (v[j] - v_prev_[j]) * inv_period_; // q̈_{k−1}, backward difference
          const double n_hat = tau_prev_[j] - mbar * a_hat;       // N̂ = τ_{k−1} − M̄ q̈_{k−1}
          const double vj = ref[n + j] + kv * e + ki * xi;        // eq. 5
          const double uj = n_hat + mbar * vj;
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

    // ConstantCommand.step; joint table: the command. No signals.
    class Constant final : public Base
    {
    public:
      explicit Constant(const ControllerSpec & s)
      : Base(s, 1, 0, 0)
      {
      }
      void step(double, const double *, const double *, const double *, double * u, double *) override
      {
        for (int j = 0; j < n_; ++j)
          u[j] = spec_.joint[j];
      }
    };
  } // namespace

  std::unique_ptr<Controller> make_controller(const ControllerSpec & spec, WorkspacePtr model)
  {
    const std::string & k = spec.kind;
    if (k == "id")
      return std::make_unique<InverseDynamics>(spec, std::move(model));
    if (k == "smc")
      return std::make_unique<SlidingMode>(spec, std::move(model));
    if (k == "pi")
      return std::make_unique<PIGravity>(spec, std::move(model));
    if (k == "bl-smc")
      return std::make_unique<BoundaryLayer>(spec, std::move(model));
    if (k == "st-smc")
      return std::make_unique<SuperTwisting>(spec, std::move(model));
    if (k == "tde")
      return std::make_unique<TimeDelay>(spec);
    if (k == "constant")
      return std::make_unique<Constant>(spec);
    throw std::invalid_argument("unknown native controller '" + k + "'");
  }
} // namespace smcvel
