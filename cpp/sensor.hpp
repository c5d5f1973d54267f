// What the controller measures: encoder quantization, differenced velocity, white noise
// (samples drawn by Python) and a delay of whole control periods.
// Mirrors smcvel_pin/sim/sensing.py (class Sensor).
#pragma once

#include "smcvel_native.hpp"

#include <optional>

namespace smcvel
{
  // What the sensors are (smcvel_pin.sim.sensing.SensorSpec, mirrored field by field).
  struct SensorSpec
  {
    std::optional<double> resolution; // encoder resolution r [rad]; none: not quantized
    bool difference = false;          // the velocity differenced from the positions
    double period = 0.0;              // Tc [s], for the differenced velocity
    std::int64_t delay = 0;           // whole control periods
  };

  class Sensor
  {
  public:
    // Sensor.__init__: the first measurement, also what the delay queue holds.
    Sensor(SensorSpec spec, int n, const double * q0, const double * v0);

    // Sensor.measure: (q_m, q̇_m) from the state and this control step's noise samples
    // [σ_q·N (n values), σ_v·N (n)] (nullptr: no noise); the results are in qm(), vm().
    void measure(const double * q, const double * v, const double * noise);

    const double * qm() const { return qm_.data(); }
    const double * vm() const { return vm_.data(); }

  private:
    double quantize(double x) const; // Sensor._quantize, one value

    SensorSpec spec_;
    int n_;
    Vector q_prev_, qm_, vm_, noisy_q_;
    std::vector<Vector> queue_; // delay entries of [q_m (n), q̇_m (n)], a ring
    std::size_t head_ = 0;
  };
} // namespace smcvel
