// The sensors, operation for operation as smcvel_pin/sim/sensing.py (see sensor.hpp).
#include "sensor.hpp"

#include <cmath>
#include <utility>

namespace smcvel
{
  Sensor::Sensor(SensorSpec spec, int n, const double * q0, const double * v0)
  : spec_(std::move(spec))
  , n_(n)
  {
    q_prev_.resize(n);
    qm_.assign(n, 0.0);
    vm_.assign(n, 0.0);
    noisy_q_.assign(n, 0.0);
    for (int j = 0; j < n; ++j)
      q_prev_[j] = quantize(q0[j]);
    Vector first(2 * n);
    for (int j = 0; j < n; ++j)
    {
      first[j] = q_prev_[j];
      first[n + j] = spec_.difference ? 0.0 : v0[j];
    }
    queue_.assign(static_cast<std::size_t>(spec_.delay), first);
  }

  double Sensor::quantize(double x) const
  {
    // r·round(x/r): Python's round() is round-half-to-even, as std::nearbyint in the
    // default rounding mode; a non-finite value passes through (the loop reports it)
    if (!spec_.resolution || !std::isfinite(x))
      return x;
    const double r = *spec_.resolution;
    double k = std::nearbyint(x / r);
    if (k == 0.0)
      k = 0.0; // Python's round() gives the integer 0, without the sign of −0.0
    return r * k;
  }

  void Sensor::measure(const double * q, const double * v, const double * noise)
  {
    const int n = n_;
    const double * qs = q;
    if (noise != nullptr)
    {
      for (int j = 0; j < n; ++j)
        noisy_q_[j] = q[j] + noise[j];
      qs = noisy_q_.data();
    }
    for (int j = 0; j < n; ++j)
      qm_[j] = quantize(qs[j]);
    for (int j = 0; j < n; ++j)
    {
      if (spec_.difference)
        vm_[j] = (qm_[j] - q_prev_[j]) / spec_.period;
      else
        vm_[j] = noise == nullptr ? v[j] : v[j] + noise[n + j];
    }
    q_prev_ = qm_;
    if (!queue_.empty()) // append the new measurement, act on the oldest
    {
      Vector & slot = queue_[head_];
      for (int j = 0; j < n; ++j)
      {
        std::swap(slot[j], qm_[j]);
        std::swap(slot[n + j], vm_[j]);
      }
      head_ = (head_ + 1) % queue_.size();
    }
  }
} // namespace smcvel
