// Translation unit of the Pinocchio part: aba (the plant's forward dynamics) and the floor
// loop of the benchmarks. Each algorithm is called with one argument type only
// (Eigen::VectorXd): every other type would instantiate it again and lengthen the build.
#include "pinocchio_types.hpp"

#include <pinocchio/algorithm/aba.hpp>

namespace smcvel
{
  // mirrors pinocchio.aba(model, data, q, v, tau) (sim/plant.py, _accel and _euler_advance)
  void aba(Workspace & w, const double * q, const double * v, const double * tau, double * qdd)
  {
    const int n = w.body->model.nv;
    w.q = ConstMap(q, n);
    w.v = ConstMap(v, n);
    w.x = ConstMap(tau, n);
    Map(qdd, n) = pinocchio::aba(w.body->model, w.data, w.q, w.v, w.x, pinocchio::Convention::LOCAL);
  }

  void floor_loop(Workspace & nominal, Workspace & truth, double h, std::int64_t K, double * q,
                  double * v, const double * a)
  {
    const int n = truth.body->model.nv;
    Vector tau(n), qdd(n);
    for (std::int64_t k = 0; k < K; ++k)
    {
      rnea(nominal, q, v, a, tau.data());
      aba(truth, q, v, tau.data(), qdd.data());
      for (int j = 0; j < n; ++j) // semi-implicit Euler, as Plant._euler_advance
      {
        const double w = v[j] + h * qdd[j];
        q[j] = q[j] + h * w;
        v[j] = w;
      }
    }
  }
} // namespace smcvel
