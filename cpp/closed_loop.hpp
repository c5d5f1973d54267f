// The fixed-step closed loop of one run, advanced chunk by chunk: reference → sensors →
// controller → drive → motor → true plant. Mirrors the hot loop of
// smcvel_pin/sim/python_loop.py (PythonLoop.chunk_steps, .control and .final_row); the
// per-chunk work around it (the reference table, the noise samples, the checks, the metrics
// and the log: the run's RunRecord, smcvel_pin/sim/record.py) stays in Python, shared with
// the Python loop.
//
// No limit logic here: a non-finite or runaway value is recorded like any other, and the
// checks made on the records in Python report it (the same error for both paths).
#pragma once

#include "controllers.hpp"
#include "plant.hpp"
#include "sensor.hpp"

#include <optional>

namespace smcvel
{
  struct LoopSpec
  {
    int n = 0;
    double h = 0.0;              // integration step [s]
    std::int64_t control_every = 1; // N = Tc / h
    std::int64_t log_every = 1;     // D = (1/log_rate) / h
  };

  // Where a chunk writes (arrays allocated by Python, C order):
  //   rec    (4, steps, n): q, q̇ after each step, V and ī over it
  //   rec_u  (control steps, n): the command of each control step
  //   log_t  (rows,), log (rows, 6 + signals, n): t; q, q̇, i, u before the step;
  //          V, τ over it; the controller's signals of the last logged control step
  struct ChunkOut
  {
    double * rec = nullptr;
    double * rec_u = nullptr;
    std::int64_t n_u = 0;
    double * log_t = nullptr;
    double * log = nullptr;
    std::int64_t n_log = 0;
  };

  class ClosedLoop
  {
  public:
    ClosedLoop(LoopSpec spec, std::unique_ptr<Plant> plant, std::unique_ptr<Controller> controller,
               std::optional<Sensor> sensor);

    // Steps k0 .. k1−1 (the loop of PythonLoop.chunk_steps). ref_rows: one row [q̇_d, q̈_d, ψ_d]
    // (3n) per control instant of the chunk; noise: one row (2n) per control instant, or
    // nullptr. Returns the number of control steps taken. An exception from the controller
    // (a Python controller's) propagates with failed_step() = the step it was raised at;
    // the records and log rows of the steps before it are written.
    std::int64_t chunk(std::int64_t k0, std::int64_t k1, const double * ref_rows, std::int64_t n_ref,
                       const double * noise, const ChunkOut & out);

    // PythonLoop.final_row: the log row at t = K h; with `control`, a control step at K first.
    void final_row(std::int64_t K, bool control, const double * ref_row, const double * noise,
                   double * log_t, double * log);

    std::int64_t failed_step() const { return failed_step_; }
    bool releases_gil() const { return controller_->releases_gil(); }
    int log_columns() const { return 6 + controller_->n_signals(); }
    int n_signals() const { return controller_->n_signals(); }
    const Plant & plant() const { return *plant_; }
    const Vector & command() const { return u_; }
    const Vector & signals() const { return signals_; }

  private:
    // PythonLoop.control: the controller's step at step k, with the sensors in between.
    void control(double t, const double * ref_row, const double * noise, bool record);
    void log_before(double t, double * row) const;
    void log_after(double * row, const double * V, const double * tau) const;

    LoopSpec spec_;
    std::unique_ptr<Plant> plant_;
    std::unique_ptr<Controller> controller_;
    std::optional<Sensor> sensor_;
    Vector u_;       // the command held since the last control step
    Vector signals_; // the signals of the last control step that recorded them
    std::int64_t failed_step_ = -1;
    double no_signals_ = 0.0; // what sig points to when the controller has no signals
  };
} // namespace smcvel
