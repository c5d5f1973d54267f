// Translation unit of the Pinocchio part: rnea and the generalized gravity (the
// controllers' inverse dynamics). One algorithm family per file, so that the Pinocchio
// files compile in parallel; each algorithm is called with one argument type only
// (Eigen::VectorXd): every other type would instantiate it again and lengthen the build.
#include "pinocchio_types.hpp"

#include <pinocchio/algorithm/rnea.hpp>

namespace smcvel
{
  // mirrors pinocchio.rnea(model, data, q, v, a) (control/inverse_dynamics.py, _rnea)
  void rnea(Workspace & w, const double * q, const double * v, const double * a, double * tau)
  {
    const int n = w.body->model.nv;
    w.q = ConstMap(q, n);
    w.v = ConstMap(v, n);
    w.x = ConstMap(a, n);
    Map(tau, n) = pinocchio::rnea(w.body->model, w.data, w.q, w.v, w.x);
  }

  // mirrors pinocchio.computeGeneralizedGravity(model, data, q) (control/pi_gravity.py)
  void gravity(Workspace & w, const double * q, double * g)
  {
    const int n = w.body->model.nv;
    w.q = ConstMap(q, n);
    Map(g, n) = pinocchio::computeGeneralizedGravity(w.body->model, w.data, w.q);
  }
} // namespace smcvel
