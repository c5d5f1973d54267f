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
#include <nanobind/stl/vector.h>

#include <Eigen/Core>
#include <boost/version.hpp>

#include <algorithm>
#include <atomic>
#include <cmath>
#include <map>
#include <stdexcept>
#include <string>
#include <thread>
#include <vector>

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

    // The arrays of one chunk (Python allocates them, C order), checked against the run.
    struct Chunk
    {
      std::int64_t k0 = 0, k1 = 0;
      Array2 ref_rows, noise;
      Out<nb::ndim<3>> rec;
      Out<nb::ndim<2>> rec_u;
      Out<nb::ndim<1>> log_t;
      Out<nb::ndim<3>> log;
    };

    // One simulate() run held in C++ between chunks, and its next chunk (run_chunks).
    struct Run
    {
      std::unique_ptr<ClosedLoop> loop;
      int n;
      std::optional<Chunk> pending;
      std::string error; // what a batch's chunk of this run raised (a C++ error)
      nb::object raised; // the Python exception it raised (a compiled law's error callback)
    };

    void check_chunk(const Run & r, const Chunk & c)
    {
      const std::size_t n = r.n;
      if (c.k0 < 0 || c.k1 < c.k0)
        throw std::invalid_argument("chunk: need 0 <= k0 <= k1");
      const std::size_t B = static_cast<std::size_t>(c.k1 - c.k0);
      if (c.rec.shape(0) != 4 || c.rec.shape(1) != B || c.rec.shape(2) != n)
        throw std::invalid_argument("chunk: rec must have shape (4, k1 - k0, n)");
      if (c.ref_rows.shape(1) != 3 * n || c.rec_u.shape(1) != n
          || c.rec_u.shape(0) != c.ref_rows.shape(0))
        throw std::invalid_argument("chunk: ref_rows (c, 3n) and rec_u (c, n) must agree");
      if (c.noise.shape(0) > 0 && (c.noise.shape(0) != c.ref_rows.shape(0) || c.noise.shape(1) != 2 * n))
        throw std::invalid_argument("chunk: noise must have shape (c, 2n) or (0, 2n)");
      if (c.log.shape(0) != c.log_t.shape(0) || c.log.shape(1) != std::size_t(r.loop->log_columns())
          || c.log.shape(2) != n)
        throw std::invalid_argument("chunk: log must have shape (rows, log_columns, n)");
    }

    std::int64_t step_chunk(Run & r, Chunk & c)
    {
      ChunkOut out{c.rec.data(), c.rec_u.data(), std::int64_t(c.rec_u.shape(0)), c.log_t.data(),
                   c.log.data(), std::int64_t(c.log_t.shape(0))};
      return r.loop->chunk(c.k0, c.k1, c.ref_rows.data(), std::int64_t(c.ref_rows.shape(0)),
                           c.noise.shape(0) > 0 ? c.noise.data() : nullptr, out);
    }

    // The pending chunks of many runs on `threads` threads, the GIL released (each run owns
    // all it touches); what a run's chunk raised is kept in its `error`.
    void run_chunks(std::vector<Run *> & runs, int threads)
    {
      for (Run * r : runs)
      {
        if (!r->pending)
          throw std::invalid_argument("run_chunks: a run has no pending chunk (set_chunk)");
        if (!r->loop->releases_gil())
          throw std::invalid_argument("run_chunks: a run with a Python controller (hybrid) runs alone");
        r->error.clear();
        r->raised.reset();
      }
      std::atomic<std::size_t> next{0};
      auto work = [&] {
        for (std::size_t k; (k = next.fetch_add(1)) < runs.size();)
        {
          Run & r = *runs[k];
          try
          {
            step_chunk(r, *r.pending);
          }
          catch (nb::python_error & e) // the typed error of a law's callback: kept as it is
          {
            nb::gil_scoped_acquire gil;
            r.raised = nb::borrow(e.value());
            e.restore(); // consumed with the GIL held
            PyErr_Clear();
          }
          catch (const std::exception & e)
          {
            r.error = e.what();
          }
        }
      };
      {
        nb::gil_scoped_release unlocked;
        const std::size_t extra = std::min<std::size_t>(std::max(threads, 1), runs.size());
        std::vector<std::thread> pool;
        for (std::size_t t = 1; t < extra; ++t)
          pool.emplace_back(work);
        work();
        for (std::thread & t : pool)
          t.join();
      }
      for (Run * r : runs)
        r->pending.reset(); // drop the arrays (with the GIL held)
    }

    using Factory = std::unique_ptr<Controller> (*)(nb::handle, int, WorkspacePtr);

    template<typename Spec>
    std::unique_ptr<Controller> make_from(nb::handle spec, int n, WorkspacePtr model)
    {
      return make_controller(nb::cast<const Spec &>(spec), n, std::move(model));
    }

    // The controller factory, keyed by the name of the spec's class (the Python dataclass
    // and the C++ struct share it): a new law is one line here.
    const std::map<std::string, Factory> & controller_factories()
    {
      static const std::map<std::string, Factory> table{
        {"InverseDynamicsSpec", &make_from<InverseDynamicsSpec>},
        {"SlidingModeSpec", &make_from<SlidingModeSpec>},
        {"PIGravitySpec", &make_from<PIGravitySpec>},
        {"BoundaryLayerSpec", &make_from<BoundaryLayerSpec>},
        {"SuperTwistingSpec", &make_from<SuperTwistingSpec>},
        {"TimeDelaySpec", &make_from<TimeDelaySpec>},
        {"ConstantSpec", &make_from<ConstantSpec>},
        {"CompiledLawSpec", &make_from<CompiledLawSpec>}, // a user's law (compiled_law.hpp)
      };
      return table;
    }

    Run make_run(const NativeModel & truth, const NativeModel * nominal, const PlantSpec & plant_spec,
                 const Array1 & q0, const Array1 & v0, const Array1 & i0, nb::object controller,
                 std::int64_t control_every, std::int64_t log_every, const std::optional<SensorSpec> & sensing,
                 nb::object command, nb::object qa, nb::object va)
    {
      const int n = truth.nv;
      auto plant = std::make_unique<Plant>(plant_spec, n, make_workspace(truth.body));
      Vector q = vec(q0, n, "q0"), v = vec(v0, n, "v0"), i = vec(i0, n, "i0");
      plant->reset(q.data(), v.data(), i.data());
      std::unique_ptr<Controller> ctrl;
      if (controller.is_none()) // a Python controller stepped from here (PythonController)
      {
        if (command.is_none() || qa.is_none() || va.is_none())
          throw std::invalid_argument("a Python controller needs command, qa and va");
        ctrl = std::make_unique<PythonController>(n, command, qa, va, sensing.has_value());
      }
      else
      {
        const std::string full = nb::cast<std::string>(nb::type_name(controller.type()));
        const std::string kind = full.substr(full.rfind('.') + 1); // the struct's own name
        const auto & table = controller_factories();
        const auto found = table.find(kind);
        if (found == table.end())
          throw std::invalid_argument("no native controller for a " + kind);
        WorkspacePtr nominal_ws;
        if (nominal != nullptr)
          nominal_ws = make_workspace(nominal->body);
        ctrl = found->second(controller, n, std::move(nominal_ws));
      }
      std::optional<Sensor> sensor;
      if (sensing)
      {
        if (sensing->delay < 0)
          throw std::invalid_argument("delay must be >= 0");
        sensor.emplace(*sensing, n, q.data(), v.data());
      }
      LoopSpec ls;
      ls.n = n;
      ls.h = plant_spec.h;
      ls.control_every = control_every;
      ls.log_every = log_every;
      return Run{std::make_unique<ClosedLoop>(ls, std::move(plant), std::move(ctrl), std::move(sensor)), n, {}, {}};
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

#define RW(T, f) .def_rw(#f, &T::f)
  nb::class_<DriveJoint>(m, "DriveJoint").def(nb::init<>()) RW(DriveJoint, a) RW(DriveJoint, b)
    RW(DriveJoint, limit);
  nb::class_<MotorJoint>(m, "MotorJoint")
    .def(nb::init<>()) RW(MotorJoint, kb) RW(MotorJoint, inv_r) RW(MotorJoint, decay)
      RW(MotorJoint, mean_factor) RW(MotorJoint, inv_l) RW(MotorJoint, half_decay);
  nb::class_<TorqueJoint>(m, "TorqueJoint")
    .def(nb::init<>()) RW(TorqueJoint, k) RW(TorqueJoint, b) RW(TorqueJoint, fc)
      RW(TorqueJoint, fs) RW(TorqueJoint, dv);
  nb::class_<PlantSpec>(m, "PlantSpec")
    .def(nb::init<>()) RW(PlantSpec, h) RW(PlantSpec, rk4) RW(PlantSpec, motor)
      RW(PlantSpec, voltage_limit) RW(PlantSpec, drive) RW(PlantSpec, motors) RW(PlantSpec, torque)
        RW(PlantSpec, karnopp);
  nb::class_<SensorSpec>(m, "SensorSpec")
    .def(nb::init<>()) RW(SensorSpec, resolution) RW(SensorSpec, difference) RW(SensorSpec, period)
      RW(SensorSpec, delay);
  nb::class_<InverseDynamicsJoint>(m, "InverseDynamicsJoint")
    .def(nb::init<>()) RW(InverseDynamicsJoint, kv) RW(InverseDynamicsJoint, ki)
      RW(InverseDynamicsJoint, q0) RW(InverseDynamicsJoint, jv) RW(InverseDynamicsJoint, ja)
        RW(InverseDynamicsJoint, jp);
  nb::class_<InverseDynamicsSpec>(m, "InverseDynamicsSpec").def(nb::init<>()) RW(InverseDynamicsSpec, joints);
  nb::class_<SlidingModeJoint>(m, "SlidingModeJoint")
    .def(nb::init<>()) RW(SlidingModeJoint, kv_e) RW(SlidingModeJoint, ki_e) RW(SlidingModeJoint, kz)
      RW(SlidingModeJoint, c) RW(SlidingModeJoint, alpha) RW(SlidingModeJoint, beta)
        RW(SlidingModeJoint, gamma) RW(SlidingModeJoint, delta) RW(SlidingModeJoint, q0)
          RW(SlidingModeJoint, jv) RW(SlidingModeJoint, ja) RW(SlidingModeJoint, jp)
            RW(SlidingModeJoint, kv) RW(SlidingModeJoint, ki) RW(SlidingModeJoint, ks1)
              RW(SlidingModeJoint, ae) RW(SlidingModeJoint, ax);
  nb::class_<SlidingModeSpec>(m, "SlidingModeSpec")
    .def(nb::init<>()) RW(SlidingModeSpec, joints) RW(SlidingModeSpec, half_period)
      RW(SlidingModeSpec, beta_on_error) RW(SlidingModeSpec, switching);
  nb::class_<PIGravityJoint>(m, "PIGravityJoint")
    .def(nb::init<>()) RW(PIGravityJoint, kp) RW(PIGravityJoint, ki) RW(PIGravityJoint, q0)
      RW(PIGravityJoint, jv) RW(PIGravityJoint, jp);
  nb::class_<PIGravitySpec>(m, "PIGravitySpec").def(nb::init<>()) RW(PIGravitySpec, joints);
  nb::class_<BoundaryLayerJoint>(m, "BoundaryLayerJoint")
    .def(nb::init<>()) RW(BoundaryLayerJoint, lam) RW(BoundaryLayerJoint, kd) RW(BoundaryLayerJoint, k)
      RW(BoundaryLayerJoint, inv_phi) RW(BoundaryLayerJoint, q0) RW(BoundaryLayerJoint, jv)
        RW(BoundaryLayerJoint, ja) RW(BoundaryLayerJoint, jp);
  nb::class_<BoundaryLayerSpec>(m, "BoundaryLayerSpec").def(nb::init<>()) RW(BoundaryLayerSpec, joints);
  nb::class_<SuperTwistingJoint>(m, "SuperTwistingJoint")
    .def(nb::init<>()) RW(SuperTwistingJoint, kv) RW(SuperTwistingJoint, ki) RW(SuperTwistingJoint, c)
      RW(SuperTwistingJoint, k1) RW(SuperTwistingJoint, dk2) RW(SuperTwistingJoint, q0)
        RW(SuperTwistingJoint, jv) RW(SuperTwistingJoint, ja) RW(SuperTwistingJoint, jp);
  nb::class_<SuperTwistingSpec>(m, "SuperTwistingSpec").def(nb::init<>()) RW(SuperTwistingSpec, joints);
  nb::class_<TimeDelayJoint>(m, "TimeDelayJoint")
    .def(nb::init<>()) RW(TimeDelayJoint, mbar) RW(TimeDelayJoint, kv) RW(TimeDelayJoint, ki)
      RW(TimeDelayJoint, q0) RW(TimeDelayJoint, jv) RW(TimeDelayJoint, ja) RW(TimeDelayJoint, jp);
  nb::class_<TimeDelaySpec>(m, "TimeDelaySpec")
    .def(nb::init<>()) RW(TimeDelaySpec, joints) RW(TimeDelaySpec, inv_period) RW(TimeDelaySpec, v0);
  nb::class_<ConstantSpec>(m, "ConstantSpec").def(nb::init<>()) RW(ConstantSpec, command);
  nb::class_<CompiledLawSpec>(m, "CompiledLawSpec")
    .def(nb::init<>()) RW(CompiledLawSpec, address) RW(CompiledLawSpec, nv) RW(CompiledLawSpec, params)
      RW(CompiledLawSpec, state) RW(CompiledLawSpec, n_signals) RW(CompiledLawSpec, on_error);
#undef RW

  nb::class_<Run>(m, "Run", "One closed-loop run held in C++ between chunks (see native.py)")
    .def(
      "__init__",
      [](Run * self, const NativeModel & truth, const NativeModel * nominal, const PlantSpec & plant,
         const Array1 & q0, const Array1 & v0, const Array1 & i0, nb::object controller,
         std::int64_t control_every, std::int64_t log_every, const std::optional<SensorSpec> & sensor,
         nb::object command, nb::object qa, nb::object va) {
        new (self) Run(make_run(truth, nominal, plant, q0, v0, i0, controller, control_every,
                                log_every, sensor, command, qa, va));
      },
      "truth"_a, "nominal"_a.none(), nb::kw_only(), "plant"_a, "q0"_a, "v0"_a, "i0"_a,
      "controller"_a.none(), "control_every"_a, "log_every"_a, "sensor"_a.none(),
      "command"_a = nb::none(), "qa"_a = nb::none(), "va"_a = nb::none())
    .def_prop_ro("failed_step", [](const Run & r) { return r.loop->failed_step(); },
                 "The step whose control step raised (-1: none)")
    .def_prop_ro("n_signals", [](const Run & r) { return r.loop->n_signals(); })
    .def_prop_ro("log_columns", [](const Run & r) { return r.loop->log_columns(); })
    .def(
      "chunk",
      [](Run & r, std::int64_t k0, std::int64_t k1, const Array2 & ref_rows, const Array2 & noise,
         Out<nb::ndim<3>> rec, Out<nb::ndim<2>> rec_u, Out<nb::ndim<1>> log_t, Out<nb::ndim<3>> log) {
        Chunk c{k0, k1, ref_rows, noise, rec, rec_u, log_t, log};
        check_chunk(r, c);
        if (!r.loop->releases_gil()) // a Python controller: its steps need the GIL
          return step_chunk(r, c);
        nb::gil_scoped_release unlocked; // the run owns all it touches
        return step_chunk(r, c);
      },
      // outputs: never a converted copy (the writes would be lost)
      "k0"_a, "k1"_a, "ref_rows"_a, "noise"_a, "rec"_a.noconvert(), "rec_u"_a.noconvert(),
      "log_t"_a.noconvert(), "log"_a.noconvert(),
      "Steps k0 .. k1-1; fills the records and log rows; returns the control steps taken.")
    .def(
      "set_chunk",
      [](Run & r, std::int64_t k0, std::int64_t k1, const Array2 & ref_rows, const Array2 & noise,
         Out<nb::ndim<3>> rec, Out<nb::ndim<2>> rec_u, Out<nb::ndim<1>> log_t, Out<nb::ndim<3>> log) {
        Chunk c{k0, k1, ref_rows, noise, rec, rec_u, log_t, log};
        check_chunk(r, c);
        r.pending = std::move(c);
      },
      "k0"_a, "k1"_a, "ref_rows"_a, "noise"_a, "rec"_a.noconvert(), "rec_u"_a.noconvert(),
      "log_t"_a.noconvert(), "log"_a.noconvert(),
      "As chunk(), but only noted: run_chunks steps it.")
    .def_prop_ro("error", [](const Run & r) { return r.error; },
                 "What the last run_chunks raised in this run's chunk ('' if nothing)")
    .def_prop_ro("raised", [](const Run & r) { return r.raised.is_valid() ? r.raised : nb::none(); },
                 "The Python exception the last run_chunks raised in this run's chunk (None: none)")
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

  m.def(
    "run_chunks",
    [](std::vector<Run *> runs, int threads) { run_chunks(runs, threads); },
    "runs"_a, "threads"_a,
    "The pending chunks (set_chunk) of many runs, on `threads` threads with the GIL released.");

  m.def("compiled_law_symbols", &compiled_law_symbols,
        "Addresses of the model functions a compiled law calls (compiled_law.hpp).");
  m.def("build_info", &build_info, "Versions, flags and macros this module was compiled with.");
}
