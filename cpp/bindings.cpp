// The nanobind module smcvel_pin._native: the rebuilt model, the closed-loop Run, the
// floor loop of the benchmarks and the build information. Python's side is
// smcvel_pin/sim/native.py, which validates everything before it gets here: the checks
// below only keep a wrong call from writing out of bounds.
#include "closed_loop.hpp"
#include "compiled_law.hpp"
#include "python_controller.hpp"

#include <nanobind/nanobind.h>
#include <nanobind/ndarray.h>
#include <nanobind/stl/optional.h>
#include <nanobind/stl/pair.h>
#include <nanobind/stl/string.h>

#include <Eigen/Core>
#include <boost/version.hpp>

#include <cmath>
#include <stdexcept>
#include <string>

namespace nb = nanobind;
using namespace nb::literals;

namespace smcvel
{
  namespace
  {
    template<typename T, typename... Shape>
    using In = nb::ndarray<const T, nb::c_contig, nb::device::cpu, Shape...>;
    template<typename... Shape>
    using Out = nb::ndarray<double, nb::c_contig, nb::device::cpu, Shape...>;
    using Ints = In<std::int64_t, nb::ndim<1>>;
    using Array1 = In<double, nb::ndim<1>>;
    using Array2 = In<double, nb::ndim<2>>;
    using ArrayN3 = In<double, nb::shape<-1, 3>>;
    using ArrayN33 = In<double, nb::shape<-1, 3, 3>>;
    using NumpyVector = nb::ndarray<nb::numpy, double, nb::ndim<1>>;
    using NumpyMatrix = nb::ndarray<nb::numpy, double, nb::ndim<2>>;

    void check_rows(const char * what, std::size_t rows, std::size_t expected)
    {
      if (rows != expected)
        throw std::invalid_argument(std::string(what) + " has " + std::to_string(rows)
                                    + " rows, expected " + std::to_string(expected));
    }

    void check_size(const char * what, std::size_t got, std::size_t expected)
    {
      if (got != expected)
        throw std::invalid_argument(std::string(what) + " has " + std::to_string(got)
                                    + " values, expected " + std::to_string(expected));
    }

    Vector column(const Array2 & a, std::size_t c)
    {
      Vector out(a.shape(0));
      for (std::size_t j = 0; j < a.shape(0); ++j)
        out[j] = a.data()[j * a.shape(1) + c];
      return out;
    }

    NumpyVector to_numpy(const Vector & x)
    {
      double * data = new double[x.size()];
      std::copy(x.begin(), x.end(), data);
      nb::capsule owner(data, [](void * p) noexcept { delete[] static_cast<double *>(p); });
      return NumpyVector(data, {x.size()}, owner);
    }

    NumpyMatrix to_numpy(const Vector & x, std::size_t rows, std::size_t cols)
    {
      double * data = new double[x.size()];
      std::copy(x.begin(), x.end(), data);
      nb::capsule owner(data, [](void * p) noexcept { delete[] static_cast<double *>(p); });
      return NumpyMatrix(data, {rows, cols}, owner);
    }

    // A rebuilt model with a workspace for one-shot calls (tests; not thread-safe).
    struct NativeModel
    {
      std::shared_ptr<const RigidBody> body;
      WorkspacePtr workspace;
      int nv;
    };

    NativeModel make_model(const Ints & parents, const Ints & joint_types, const ArrayN3 & axes,
                           const ArrayN33 & rotations, const ArrayN3 & translations,
                           const Array1 & masses, const ArrayN3 & levers, const ArrayN33 & inertias,
                           const Array1 & armature, const Array1 & gravity)
    {
      const std::size_t n = parents.shape(0);
      check_rows("joint_types", joint_types.shape(0), n);
      check_rows("axes", axes.shape(0), n);
      check_rows("rotations", rotations.shape(0), n);
      check_rows("translations", translations.shape(0), n);
      check_rows("masses", masses.shape(0), n);
      check_rows("levers", levers.shape(0), n);
      check_rows("inertias", inertias.shape(0), n);
      check_size("gravity", gravity.shape(0), 6);
      ModelArrays a;
      a.joints = n;
      a.parents = parents.data();
      a.joint_types = joint_types.data();
      a.axes = axes.data();
      a.rotations = rotations.data();
      a.translations = translations.data();
      a.masses = masses.data();
      a.levers = levers.data();
      a.inertias = inertias.data();
      a.armature = armature.data();
      a.armature_size = armature.shape(0);
      a.gravity = gravity.data();
      NativeModel m;
      m.body = build_rigid_body(a);
      m.workspace = make_workspace(m.body);
      m.nv = rigid_body_nv(*m.body);
      return m;
    }

    Vector vec(const Array1 & x, std::size_t n, const char * what)
    {
      check_size(what, x.shape(0), n);
      return Vector(x.data(), x.data() + n);
    }

    // One simulate() run held in C++ between chunks.
    struct Run
    {
      std::unique_ptr<ClosedLoop> loop;
      int n;
    };

    Run make_run(const NativeModel & truth, const NativeModel * nominal, double h,
                 std::int64_t control_every, std::int64_t log_every,
                 // plant (Plant.configure's constants)
                 bool motor, bool rk4, const Array2 & drive, std::optional<double> voltage_limit,
                 const Array2 & exact, const Array2 & lawson, const Array2 & torque,
                 const Array1 & q0, const Array1 & v0, const Array1 & i0,
                 // controller (its reset()'s constants)
                 const std::string & controller, const Array2 & joint, const Array1 & params,
                 const Array1 & state,
                 // sensors (None: exact measurements)
                 bool sensed, std::optional<double> resolution, bool difference, double period,
                 std::int64_t delay, nb::object command, nb::object qa,
                 nb::object va)
    {
      const int n = truth.nv;
      PlantSpec ps;
      ps.n = n;
      ps.motor = motor;
      ps.rk4 = rk4;
      ps.h = h;
      check_rows("torque coefficients", torque.shape(0), n);
      check_size("torque coefficients per joint", torque.shape(1), 3);
      ps.k = column(torque, 0);
      ps.b = column(torque, 1);
      ps.fc = column(torque, 2);
      if (motor)
      {
        check_rows("drive coefficients", drive.shape(0), n);
        check_size("drive coefficients per joint", drive.shape(1), 2);
        check_rows("exact current update", exact.shape(0), n);
        check_size("exact current update per joint", exact.shape(1), 4);
        check_rows("Lawson factors", lawson.shape(0), n);
        check_size("Lawson factors per joint", lawson.shape(1), 4);
        ps.drive_a = column(drive, 0);
        ps.drive_b = column(drive, 1);
        ps.limited = voltage_limit.has_value();
        ps.limit = voltage_limit.value_or(0.0);
        ps.kb = column(exact, 0);
        ps.inv_r = column(exact, 1);
        ps.decay = column(exact, 2);
        ps.mean_factor = column(exact, 3);
        ps.inv_l = column(lawson, 1);
        ps.half_decay = column(lawson, 3);
      }
      auto plant = std::make_unique<Plant>(ps, make_workspace(truth.body));
      Vector q = vec(q0, n, "q0"), v = vec(v0, n, "v0"), i = vec(i0, n, "i0");
      plant->reset(q.data(), v.data(), i.data());

      ControllerSpec cs;
      cs.kind = controller;
      cs.n = n;
      check_rows("controller constants", joint.shape(0), n);
      cs.columns = static_cast<int>(joint.shape(1));
      cs.joint.assign(joint.data(), joint.data() + joint.size());
      cs.params.assign(params.data(), params.data() + params.size());
      cs.state.assign(state.data(), state.data() + state.size());
      std::unique_ptr<Controller> ctrl;
      if (controller == "python") // a Python controller stepped from here (PythonController)
      {
        if (command.is_none() || qa.is_none() || va.is_none())
          throw std::invalid_argument("controller 'python' needs command, qa and va");
        ctrl = std::make_unique<PythonController>(n, command, qa, va, sensed);
      }
      else
      {
        WorkspacePtr nominal_ws;
        if (nominal != nullptr)
          nominal_ws = make_workspace(nominal->body);
        ctrl = controller == "compiled" // a user's law compiled by numba (compiled_law.hpp)
               ? make_compiled_law(cs, std::move(nominal_ws), command)
               : make_controller(cs, std::move(nominal_ws));
      }

      std::optional<Sensor> sensor;
      if (sensed)
      {
        SensorSpec ss;
        ss.n = n;
        ss.quantized = resolution.has_value();
        ss.resolution = resolution.value_or(0.0);
        ss.difference = difference;
        ss.period = period;
        if (delay < 0)
          throw std::invalid_argument("delay must be >= 0");
        ss.delay = static_cast<int>(delay);
        sensor.emplace(ss, q.data(), v.data());
      }
      LoopSpec ls;
      ls.n = n;
      ls.h = h;
      ls.control_every = control_every;
      ls.log_every = log_every;
      return Run{std::make_unique<ClosedLoop>(ls, std::move(plant), std::move(ctrl), std::move(sensor)), n};
    }

#define SMCVEL_STR2(x) #x
#define SMCVEL_STR(x) SMCVEL_STR2(x)

    nb::dict build_info()
    {
      nb::dict d;
      d["pinocchio_version"] = std::string(pinocchio_version());
      d["eigen_version"] = std::to_string(EIGEN_WORLD_VERSION) + "." + std::to_string(EIGEN_MAJOR_VERSION)
                           + "." + std::to_string(EIGEN_MINOR_VERSION);
      d["boost_version"] = std::to_string(BOOST_VERSION / 100000) + "."
                           + std::to_string(BOOST_VERSION / 100 % 1000) + "."
                           + std::to_string(BOOST_VERSION % 100);
      d["nanobind_version"] = std::to_string(NB_VERSION_MAJOR) + "." + std::to_string(NB_VERSION_MINOR)
                              + "." + std::to_string(NB_VERSION_PATCH);
      d["compiler"] = std::string(__VERSION__);
#if defined(SMCVEL_CXX_FLAGS)
      d["cxx_flags"] = std::string(SMCVEL_CXX_FLAGS);
#else
      d["cxx_flags"] = std::string();
#endif
#if defined(NDEBUG)
      d["ndebug"] = true;
#else
      d["ndebug"] = false;
#endif
#if defined(__FAST_MATH__)
      d["fast_math"] = true;
#else
      d["fast_math"] = false;
#endif
#if defined(__OPTIMIZE__)
      d["optimize"] = true;
#else
      d["optimize"] = false;
#endif
#if defined(__AVX__)
      d["avx"] = true;
#else
      d["avx"] = false;
#endif
#if defined(__FP_FAST_FMA)
      d["fma"] = true;
#else
      d["fma"] = false;
#endif
      return d;
    }
  } // namespace
} // namespace smcvel

NB_MODULE(_native, m)
{
  using namespace smcvel;
  m.doc() = "smcvel-pin's native closed loop on header-only Pinocchio (see smcvel_pin.sim.native)";

  nb::class_<NativeModel>(m, "Model", "A pinocchio::Model rebuilt from smcvel_pin.sim.native_specs.model_arrays(...)")
    .def(
      "__init__",
      [](NativeModel * self, const Ints & parents, const Ints & joint_types, const ArrayN3 & axes,
         const ArrayN33 & rotations, const ArrayN3 & translations, const Array1 & masses,
         const ArrayN3 & levers, const ArrayN33 & inertias, const Array1 & armature,
         const Array1 & gravity) {
        new (self) NativeModel(make_model(parents, joint_types, axes, rotations, translations, masses,
                                          levers, inertias, armature, gravity));
      },
      "parents"_a, "joint_types"_a, "axes"_a, "rotations"_a, "translations"_a, "masses"_a,
      "levers"_a, "inertias"_a, "armature"_a, "gravity"_a)
    .def_prop_ro("nv", [](const NativeModel & s) { return s.nv; })
    .def(
      "rnea",
      [](NativeModel & s, const Array1 & q, const Array1 & v, const Array1 & a) {
        Vector tau(s.nv);
        rnea(*s.workspace, vec(q, s.nv, "q").data(), vec(v, s.nv, "v").data(), vec(a, s.nv, "a").data(),
             tau.data());
        return to_numpy(tau);
      },
      "q"_a, "v"_a, "a"_a, "Inverse dynamics [N m] (as pinocchio.rnea)")
    .def(
      "aba",
      [](NativeModel & s, const Array1 & q, const Array1 & v, const Array1 & tau) {
        Vector qdd(s.nv);
        aba(*s.workspace, vec(q, s.nv, "q").data(), vec(v, s.nv, "v").data(),
            vec(tau, s.nv, "tau").data(), qdd.data());
        return to_numpy(qdd);
      },
      "q"_a, "v"_a, "tau"_a, "Forward dynamics [rad/s^2] (as pinocchio.aba)")
    .def(
      "gravity",
      [](NativeModel & s, const Array1 & q) {
        Vector g(s.nv);
        gravity(*s.workspace, vec(q, s.nv, "q").data(), g.data());
        return to_numpy(g);
      },
      "q"_a, "Generalized gravity [N m] (as pinocchio.computeGeneralizedGravity)");

  nb::class_<Run>(m, "Run", "One closed-loop run held in C++ between chunks (see native.py)")
    .def(
      "__init__",
      [](Run * self, const NativeModel & truth, const NativeModel * nominal, double h,
         std::int64_t control_every, std::int64_t log_every, bool motor, bool rk4,
         const Array2 & drive, std::optional<double> voltage_limit, const Array2 & exact,
         const Array2 & lawson, const Array2 & torque, const Array1 & q0, const Array1 & v0,
         const Array1 & i0, const std::string & controller, const Array2 & joint,
         const Array1 & params, const Array1 & state, bool sensed, std::optional<double> resolution,
         bool difference, double period, std::int64_t delay, nb::object command,
         nb::object qa, nb::object va) {
        new (self) Run(make_run(truth, nominal, h, control_every, log_every, motor, rk4, drive,
                                voltage_limit, exact, lawson, torque, q0, v0, i0, controller, joint,
                                params, state, sensed, resolution, difference, period, delay,
                                command, qa, va));
      },
      "truth"_a, "nominal"_a.none(), nb::kw_only(), "h"_a, "control_every"_a, "log_every"_a,
      "motor"_a, "rk4"_a, "drive"_a, "voltage_limit"_a.none(), "exact"_a, "lawson"_a, "torque"_a,
      "q0"_a, "v0"_a, "i0"_a, "controller"_a, "joint"_a, "params"_a, "state"_a, "sensed"_a,
      "resolution"_a.none(), "difference"_a, "period"_a, "delay"_a, "command"_a = nb::none(),
      "qa"_a = nb::none(), "va"_a = nb::none())
    .def_prop_ro("failed_step", [](const Run & r) { return r.loop->failed_step(); },
                 "The step whose control step raised (-1: none)")
    .def_prop_ro("n_signals", [](const Run & r) { return r.loop->n_signals(); })
    .def_prop_ro("log_columns", [](const Run & r) { return r.loop->log_columns(); })
    .def(
      "chunk",
      [](Run & r, std::int64_t k0, std::int64_t k1, const Array2 & ref_rows, const Array2 & noise,
         Out<nb::ndim<3>> rec, Out<nb::ndim<2>> rec_u, Out<nb::ndim<1>> log_t, Out<nb::ndim<3>> log) {
        const std::size_t n = r.n;
        if (k0 < 0 || k1 < k0)
          throw std::invalid_argument("chunk: need 0 <= k0 <= k1");
        const std::size_t B = static_cast<std::size_t>(k1 - k0);
        if (rec.shape(0) != 4 || rec.shape(1) != B || rec.shape(2) != n)
          throw std::invalid_argument("chunk: rec must have shape (4, k1 - k0, n)");
        if (ref_rows.shape(1) != 3 * n || rec_u.shape(1) != n || rec_u.shape(0) != ref_rows.shape(0))
          throw std::invalid_argument("chunk: ref_rows (c, 3n) and rec_u (c, n) must agree");
        const bool noisy = noise.shape(0) > 0;
        if (noisy && (noise.shape(0) != ref_rows.shape(0) || noise.shape(1) != 2 * n))
          throw std::invalid_argument("chunk: noise must have shape (c, 2n) or (0, 2n)");
        if (log.shape(0) != log_t.shape(0) || log.shape(1) != std::size_t(r.loop->log_columns())
            || log.shape(2) != n)
          throw std::invalid_argument("chunk: log must have shape (rows, log_columns, n)");
        ChunkOut out{rec.data(), rec_u.data(), std::int64_t(rec_u.shape(0)), log_t.data(), log.data(),
                     std::int64_t(log_t.shape(0))};
        auto run = [&] {
          return r.loop->chunk(k0, k1, ref_rows.data(), std::int64_t(ref_rows.shape(0)),
                               noisy ? noise.data() : nullptr, out);
        };
        if (!r.loop->releases_gil()) // a Python controller: its steps need the GIL
          return run();
        nb::gil_scoped_release unlocked; // the run owns all it touches
        return run();
      },
      // outputs: never a converted copy (the writes would be lost)
      "k0"_a, "k1"_a, "ref_rows"_a, "noise"_a, "rec"_a.noconvert(), "rec_u"_a.noconvert(),
      "log_t"_a.noconvert(), "log"_a.noconvert(),
      "Steps k0 .. k1-1; fills the records and log rows; returns the control steps taken.")
    .def(
      "final_row",
      [](Run & r, std::int64_t K, bool control, const Array1 & ref_row, const Array1 & noise,
         Out<nb::ndim<1>> log_t, Out<nb::ndim<3>> log) {
        const std::size_t n = r.n;
        check_size("ref_row", ref_row.shape(0), 3 * n);
        if (noise.shape(0) != 0)
          check_size("noise", noise.shape(0), 2 * n);
        if (log_t.shape(0) != 1 || log.shape(0) != 1 || log.shape(1) != std::size_t(r.loop->log_columns())
            || log.shape(2) != n)
          throw std::invalid_argument("final_row: log must have shape (1, log_columns, n)");
        r.loop->final_row(K, control, ref_row.data(), noise.shape(0) ? noise.data() : nullptr,
                          log_t.data(), log.data());
      },
      "K"_a, "control"_a, "ref_row"_a, "noise"_a, "log_t"_a.noconvert(), "log"_a.noconvert(),
      "The log row at t = K h (a control step there first when `control`).")
    .def(
      "state",
      [](const Run & r) {
        const Plant & p = r.loop->plant();
        nb::dict d;
        d["q"] = to_numpy(p.q);
        d["v"] = to_numpy(p.v);
        d["i"] = to_numpy(p.i);
        d["voltage"] = to_numpy(p.voltage);
        d["mean_current"] = to_numpy(p.mean_current);
        d["torque"] = to_numpy(p.torque);
        d["command"] = to_numpy(r.loop->command());
        d["signals"] = to_numpy(r.loop->signals(), r.loop->n_signals(), p.n());
        return d;
      },
      "The plant's state, the held command and the last signals, as copies.");

  m.def(
    "floor_loop",
    [](const NativeModel & nominal, const NativeModel & truth, double h, std::int64_t K,
       const Array1 & q0, const Array1 & v0, const Array1 & a) {
      const std::size_t n = truth.nv;
      if (nominal.nv != truth.nv)
        throw std::invalid_argument("floor_loop: the two models differ in nv");
      if (K < 0 || !(h > 0.0))
        throw std::invalid_argument("floor_loop: need K >= 0 and h > 0");
      Vector q = vec(q0, n, "q0"), v = vec(v0, n, "v0"), acc = vec(a, n, "a");
      {
        WorkspacePtr wn = make_workspace(nominal.body), wt = make_workspace(truth.body);
        nb::gil_scoped_release unlocked;
        floor_loop(*wn, *wt, h, K, q.data(), v.data(), acc.data());
      }
      return std::make_pair(to_numpy(q), to_numpy(v));
    },
    "nominal"_a, "truth"_a, "h"_a, "K"_a, "q0"_a, "v0"_a, "a"_a,
    "The C++ floor of a closed-loop step: K steps of tau = rnea(nominal, q, v, a); "
    "qdd = aba(truth, q, v, tau); v += h qdd; q += h v. Returns the final (q, v).");

  m.def("compiled_law_symbols", &compiled_law_symbols,
        "Addresses of the model functions a compiled law calls (compiled_law.hpp).");
  m.def("build_info", &build_info, "Versions, flags and macros this module was compiled with.");
}
