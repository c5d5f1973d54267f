// Switching functions φ(s; δ) of the sliding-mode term (eq. 56 and the alternatives).
// Mirrors smcvel_pin/control/switching.py, one function each, the same comparisons
// (so that NaN takes the same branch).
#pragma once

#include <cmath>
#include <cstdint>

namespace smcvel
{
  // The switching functions (SlidingModeSpec.switching names one).
  enum Switching : std::int64_t
  {
    SWITCH_EQ56 = 0,
    SWITCH_SAT = 1,
    SWITCH_SIGN = 2,
    SWITCH_TANH = 3,
  };

  // sign(s), with sign(0) = 0 (δ unused); NaN gives 0 as in Python
  inline double phi_sign(double s)
  {
    return s > 0.0 ? 1.0 : (s < 0.0 ? -1.0 : 0.0);
  }

  // s / (|s| + δ), eq. (56)
  inline double phi_eq56(double s, double delta)
  {
    return s / (std::abs(s) + delta);
  }

  // s/δ clipped to [−1, 1]
  inline double phi_sat(double s, double delta)
  {
    const double x = s / delta;
    return x > 1.0 ? 1.0 : (x < -1.0 ? -1.0 : x);
  }

  // tanh(s/δ) (libm's tanh, as Python's math.tanh)
  inline double phi_tanh(double s, double delta)
  {
    return std::tanh(s / delta);
  }

  inline double phi(std::int64_t kind, double s, double delta)
  {
    switch (kind)
    {
    case SWITCH_SAT:
      return phi_sat(s, delta);
    case SWITCH_SIGN:
      return phi_sign(s);
    case SWITCH_TANH:
      return phi_tanh(s, delta);
    default:
      return phi_eq56(s, delta);
    }
  }
} // namespace smcvel
