// The plant step, operation for operation as smcvel_pin/sim/plant.py (see plant.hpp).
#include "plant.hpp"

#include <stdexcept>
#include <string>
#include <utility>

namespace smcvel
{
  namespace
  {
    // (q̇ > 0) − (q̇ < 0) of Plant._torques: 0 for NaN and ±0
    inline double sign_of(double x)
    {
      return static_cast<double>(static_cast<int>(x > 0.0) - static_cast<int>(x < 0.0));
    }
  } // namespace

  Plant::Plant(PlantSpec spec, int n, WorkspacePtr truth)
  : spec_(std::move(spec))
  , n_(n)
  , truth_(std::move(truth))
  {
    if (workspace_nv(*truth_) != n)
      throw std::invalid_argument("the plant's model has another nv than its spec");
    const std::size_t joints = spec_.motor ? n : 0;
    if (spec_.torque.size() != std::size_t(n) || spec_.drive.size() != joints
        || spec_.motors.size() != joints)
      throw std::invalid_argument("PlantSpec: torque (n), drive and motors (n, or 0 for the ideal "
                                  "drive) do not fit n = " + std::to_string(n));
    for (Vector * x : {&q, &v, &i, &voltage, &mean_current, &torque, &acc_, &V1_, &q2_, &q3_, &q4_,
                       &v2_, &v3_, &v4_, &c2_, &c3_, &c4_, &E_, &E2_, &held_, &bias_, &zeros_})
      x->assign(n, 0.0);
    mode_.assign(n, 0);
    band_.assign(n, 0);
    for (int j = 0; j < n && spec_.karnopp; ++j) // Plant._stick: the joints with f_s > 0
      stick_ = stick_ || spec_.torque[j].fs > 0.0;
    for (int s = 0; s < 4; ++s)
    {
      a_[s].assign(n, 0.0);
      g_[s].assign(n, 0.0);
      t_[s].assign(n, 0.0);
    }
    for (int j = 0; j < n; ++j)
    {
      E_[j] = spec_.motor ? spec_.motors[j].decay : 1.0;
      E2_[j] = spec_.motor ? spec_.motors[j].half_decay : 1.0;
    }
  }

  void Plant::reset(const double * q0, const double * v0, const double * i0)
  {
    for (int j = 0; j < n_; ++j)
    {
      q[j] = q0[j];
      v[j] = v0[j];
      i[j] = i0[j];
      voltage[j] = mean_current[j] = torque[j] = 0.0;
    }
  }

  void Plant::voltages(const double * u, const double * vel, double * V) const
  {
    for (int j = 0; j < n_; ++j)
    {
      // min(max(u, −c), c) as in Python: the current limit (c = inf: none, u unchanged)
      const double c = spec_.drive[j].limit;
      double uj = (-c > u[j]) ? -c : u[j];
      uj = (c < uj) ? c : uj;
      double x = spec_.drive[j].a * uj + spec_.drive[j].b * vel[j];
      if (spec_.voltage_limit) // min(max(x, −lim), lim): NaN passes through, as in Python
      {
        const double lim = *spec_.voltage_limit;
        x = (-lim > x) ? -lim : x;
        x = (lim < x) ? lim : x;
      }
      V[j] = x;
    }
  }

  void Plant::torques(const double * x, const double * vel, double * tau) const
  {
    for (int j = 0; j < n_; ++j)
      tau[j] = spec_.torque[j].k * x[j] - spec_.torque[j].b * vel[j] - spec_.torque[j].fc * sign_of(vel[j]);
  }

  void Plant::euler_motor(const double * u)
  {
    voltages(u, v.data(), voltage.data());
    for (int j = 0; j < n_; ++j)
    {
      const MotorJoint & m = spec_.motors[j];
      const double i_inf = (voltage[j] - m.kb * v[j]) * m.inv_r;
      const double d = i[j] - i_inf;
      i[j] = i_inf + d * m.decay;
      mean_current[j] = i_inf + d * m.mean_factor;
    }
    torques(mean_current.data(), v.data(), torque.data());
    euler_advance(mean_current.data());
  }

  void Plant::euler_advance(const double * x)
  {
    const double h = spec_.h;
    if (stick_)
      karnopp(x, v.data(), torque.data());
    aba(*truth_, q.data(), v.data(), torque.data(), acc_.data());
    for (int j = 0; j < n_; ++j)
    {
      const double vj = v[j];
      double w = vj + h * acc_[j];
      if (stick_ && (mode_[j] == 2 || (mode_[j] == 1 && w * vj < 0.0)))
        w = 0.0; // stuck, or a sliding joint that stops within the step
      const double y = q[j] + h * w;
      v[j] = w;
      q[j] = y;
    }
  }

  void Plant::karnopp(const double * x, const double * vel, double * tau)
  {
    bool any = false;
    for (int j = 0; j < n_; ++j)
    {
      mode_[j] = 0;
      band_[j] = 0;
      if (spec_.torque[j].fs > 0.0)
      {
        const double dv = spec_.torque[j].dv;
        if (-dv < vel[j] && vel[j] < dv)
          band_[j] = 1, any = true;
        else
          mode_[j] = 1;
      }
    }
    if (!any)
      return;
    rnea(*truth_, q.data(), v.data(), zeros_.data(), bias_.data());
    for (int j = 0; j < n_; ++j)
    {
      if (!band_[j])
        continue;
      const TorqueJoint & t = spec_.torque[j];
      const double fs = t.fs;
      const double ta = t.k * x[j] - t.b * vel[j];
      const double net = ta - bias_[j];
      double f = (-fs > net) ? -fs : net; // min(max(net, −f_s), f_s), as in Python
      f = (fs < f) ? fs : f;
      held_[j] = f;
      tau[j] = ta - f;
      if (-fs <= net && net <= fs)
        mode_[j] = 2;
    }
  }

  void Plant::hold(const double * x, const double * vel, double * tau) const
  {
    for (int j = 0; j < n_; ++j)
      if (band_[j])
        tau[j] = spec_.torque[j].k * x[j] - spec_.torque[j].b * vel[j] - held_[j];
  }

  void Plant::stage(const double * u, const double * vel, const double * cur, double * V,
                    double * g, double * tau) const
  {
    const int n = n_;
    if (!spec_.motor)
    {
      for (int j = 0; j < n; ++j)
        V[j] = g[j] = 0.0;
      torques(u, vel, tau);
      return;
    }
    voltages(u, vel, V);
    for (int j = 0; j < n; ++j)
      g[j] = (V[j] - spec_.motors[j].kb * vel[j]) * spec_.motors[j].inv_l;
    torques(cur, vel, tau);
  }

  void Plant::rk4(const double * u)
  {
    const int n = n_;
    const double h = spec_.h;
    const double hh = 0.5 * h;
    const double h6 = h / 6.0;
    const double * E = E_.data();
    const double * E2 = E2_.data();
    Vector scratch(n);
    stage(u, v.data(), i.data(), V1_.data(), g_[0].data(), t_[0].data());
    const bool stick = stick_;
    if (stick) // decided at the first stage, held over the step
      karnopp(spec_.motor ? i.data() : u, v.data(), t_[0].data());
    aba(*truth_, q.data(), v.data(), t_[0].data(), a_[0].data());
    for (int j = 0; j < n; ++j)
    {
      q2_[j] = q[j] + hh * v[j];
      v2_[j] = v[j] + hh * a_[0][j];
      c2_[j] = E2[j] * (i[j] + hh * g_[0][j]);
    }
    stage(u, v2_.data(), c2_.data(), scratch.data(), g_[1].data(), t_[1].data());
    if (stick)
      hold(spec_.motor ? c2_.data() : u, v2_.data(), t_[1].data());
    aba(*truth_, q2_.data(), v2_.data(), t_[1].data(), a_[1].data());
    for (int j = 0; j < n; ++j)
    {
      q3_[j] = q[j] + hh * v2_[j];
      v3_[j] = v[j] + hh * a_[1][j];
      c3_[j] = E2[j] * i[j] + hh * g_[1][j];
    }
    stage(u, v3_.data(), c3_.data(), scratch.data(), g_[2].data(), t_[2].data());
    if (stick)
      hold(spec_.motor ? c3_.data() : u, v3_.data(), t_[2].data());
    aba(*truth_, q3_.data(), v3_.data(), t_[2].data(), a_[2].data());
    for (int j = 0; j < n; ++j)
    {
      q4_[j] = q[j] + h * v3_[j];
      v4_[j] = v[j] + h * a_[2][j];
      c4_[j] = E[j] * i[j] + h * E2[j] * g_[2][j];
    }
    stage(u, v4_.data(), c4_.data(), scratch.data(), g_[3].data(), t_[3].data());
    if (stick)
      hold(spec_.motor ? c4_.data() : u, v4_.data(), t_[3].data());
    aba(*truth_, q4_.data(), v4_.data(), t_[3].data(), a_[3].data());
    for (int j = 0; j < n; ++j)
    {
      // rk(x0, k1..k4) = x + h/6 (k1 + 2 k2 + 2 k3 + k4)
      double qn = q[j] + h6 * (v[j] + 2.0 * v2_[j] + 2.0 * v3_[j] + v4_[j]);
      double vn = v[j] + h6 * (a_[0][j] + 2.0 * a_[1][j] + 2.0 * a_[2][j] + a_[3][j]);
      if (stick && mode_[j] == 2)
        qn = q[j], vn = 0.0;
      else if (stick && mode_[j] == 1 && vn * v[j] < 0.0)
        vn = 0.0;
      if (spec_.motor)
      {
        const double c = i[j];
        i[j] = E[j] * c
               + h6 * (E[j] * g_[0][j] + 2.0 * E2[j] * (g_[1][j] + g_[2][j]) + g_[3][j]);
        mean_current[j] = (c + 2.0 * c2_[j] + 2.0 * c3_[j] + c4_[j]) / 6.0;
      }
      voltage[j] = V1_[j];
      torque[j] = (t_[0][j] + 2.0 * t_[1][j] + 2.0 * t_[2][j] + t_[3][j]) / 6.0;
      q[j] = qn;
      v[j] = vn;
    }
  }

  void Plant::step(const double * u)
  {
    if (spec_.rk4)
      rk4(u);
    else if (spec_.motor)
      euler_motor(u);
    else
    {
      torques(u, v.data(), torque.data()); // Plant._euler_ideal
      euler_advance(u);
    }
  }

  void Plant::outputs(const double * u, double * V, double * tau) const
  {
    if (!spec_.motor)
    {
      for (int j = 0; j < n_; ++j)
        V[j] = 0.0;
      torques(u, v.data(), tau);
      return;
    }
    voltages(u, v.data(), V);
    torques(i.data(), v.data(), tau);
  }
} // namespace smcvel
