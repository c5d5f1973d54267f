// The closed loop of one run (see closed_loop.hpp), step for step as loop.py.
#include "closed_loop.hpp"

#include <cmath>
#include <limits>
#include <stdexcept>
#include <utility>

namespace smcvel
{
  namespace
  {
    // −(−k // N) * N: the first multiple of N at or after k (k >= 0)
    std::int64_t first_multiple(std::int64_t k, std::int64_t N)
    {
      return (k + N - 1) / N * N;
    }
  } // namespace

  ClosedLoop::ClosedLoop(LoopSpec spec, std::unique_ptr<Plant> plant,
                         std::unique_ptr<Controller> controller, std::optional<Sensor> sensor)
  : spec_(spec)
  , plant_(std::move(plant))
  , controller_(std::move(controller))
  , sensor_(std::move(sensor))
  {
    if (spec_.control_every < 1 || spec_.log_every < 1 || !(spec_.h > 0.0))
      throw std::invalid_argument("the loop needs N >= 1, D >= 1 and h > 0");
    if (plant_->n() != spec_.n)
      throw std::invalid_argument("the plant and the loop differ in n");
    u_.assign(spec_.n, 0.0);
    // PythonLoop.signals starts as {}: a row logged before any signal would hold NaN
    signals_.assign(static_cast<std::size_t>(controller_->n_signals()) * spec_.n,
                    std::numeric_limits<double>::quiet_NaN());
  }

  void ClosedLoop::control(double t, const double * ref_row, const double * noise, bool record)
  {
    const Plant & p = *plant_;
    const double * q = p.q.data();
    const double * v = p.v.data();
    if (sensor_)
    {
      sensor_->measure(q, v, noise);
      q = sensor_->qm();
      v = sensor_->vm();
    }
    // sig != nullptr asks for the signals (a controller without any still learns it)
    double * sig = record ? (signals_.empty() ? &no_signals_ : signals_.data()) : nullptr;
    controller_->step(t, q, v, ref_row, u_.data(), sig);
  }

  void ClosedLoop::log_before(double t, double * row) const
  {
    (void)t;
    const int n = spec_.n;
    const Plant & p = *plant_;
    for (int j = 0; j < n; ++j)
    {
      row[j] = p.q[j];
      row[n + j] = p.v[j];
      row[2 * n + j] = p.i[j];
      row[3 * n + j] = u_[j];
    }
  }

  void ClosedLoop::log_after(double * row, const double * V, const double * tau) const
  {
    const int n = spec_.n;
    for (int j = 0; j < n; ++j)
    {
      row[4 * n + j] = V[j];
      row[5 * n + j] = tau[j];
    }
    const std::size_t m = signals_.size();
    for (std::size_t k = 0; k < m; ++k)
      row[6 * n + k] = signals_[k];
  }

  std::int64_t ClosedLoop::chunk(std::int64_t k0, std::int64_t k1, const double * ref_rows,
                                 std::int64_t n_ref, const double * noise, const ChunkOut & out)
  {
    const int n = spec_.n;
    const std::int64_t N = spec_.control_every, D = spec_.log_every;
    const double h = spec_.h;
    const std::int64_t L = log_columns() * n;
    Plant & p = *plant_;
    std::int64_t next_ctrl = first_multiple(k0, N), next_log = first_multiple(k0, D);
    std::int64_t ci = 0, li = 0;
    failed_step_ = -1;
    const std::int64_t stride = (k1 - k0) * n; // one record block of rec
    double * rec = out.rec;
    for (std::int64_t k = k0; k < k1; ++k)
    {
      if (k == next_ctrl)
      {
        if (ci >= n_ref || ci >= out.n_u)
          throw std::invalid_argument("chunk: fewer reference rows than control instants");
        // the signals are logged at the log instants of this control period
        try
        {
          control(static_cast<double>(k) * h, ref_rows + ci * 3 * n,
                  noise == nullptr ? nullptr : noise + ci * 2 * n, next_log < k + N);
        }
        catch (...)
        {
          failed_step_ = k;
          throw;
        }
        for (int j = 0; j < n; ++j)
          out.rec_u[ci * n + j] = u_[j];
        ++ci;
        next_ctrl += N;
      }
      if (k == next_log)
      {
        if (li >= out.n_log)
          throw std::invalid_argument("chunk: fewer log rows than log instants");
        double * row = out.log + li * L;
        out.log_t[li] = static_cast<double>(k) * h;
        log_before(out.log_t[li], row);
        p.step(u_.data());
        log_after(row, p.voltage.data(), p.torque.data());
        ++li;
        next_log += D;
      }
      else
        p.step(u_.data());
      for (int j = 0; j < n; ++j)
      {
        rec[j] = p.q[j];
        rec[stride + j] = p.v[j];
        rec[2 * stride + j] = p.voltage[j];
        rec[3 * stride + j] = p.mean_current[j];
      }
      rec += n;
    }
    if (li != out.n_log)
      throw std::invalid_argument("chunk: more log rows than log instants");
    return ci;
  }

  void ClosedLoop::final_row(std::int64_t K, bool control_step, const double * ref_row,
                             const double * noise, double * log_t, double * log)
  {
    const int n = spec_.n;
    if (control_step)
    {
      failed_step_ = K;
      control(static_cast<double>(K) * spec_.h, ref_row, noise, true);
      failed_step_ = -1;
    }
    Vector V(n), tau(n);
    plant_->outputs(u_.data(), V.data(), tau.data());
    log_t[0] = static_cast<double>(K) * spec_.h;
    log_before(log_t[0], log);
    log_after(log, V.data(), tau.data());
  }
} // namespace smcvel
