// smcvel_pin._native: the closed loop of smcvel_pin.sim.loop.simulate() in C++.
//
// Shared declarations of the translation units. Only model.cpp, rnea.cpp and aba.cpp include
// Pinocchio (its algorithms dominate the compile time: one family per file, so that the
// two compile in parallel); the closed loop (plant.cpp, sensor.cpp, controllers.cpp,
// closed_loop.cpp) and the bindings see the rigid body through the opaque handles below.
//
// Arithmetic rule of this module: every formula is written with the same operations in
// the same order as the Python function it mirrors (named in each file), and the build
// forbids FMA contraction (-ffp-contract=off) and -ffast-math, so that a native run gives
// the Python path's numbers bit for bit.
#pragma once

#if defined(__FAST_MATH__)
#error "smcvel_pin._native must not be built with -ffast-math/-Ofast: it must give the Python path's numbers bit for bit and keep NaN semantics"
#endif

#include <cstdint>
#include <memory>
#include <string>
#include <vector>

namespace smcvel
{
  using Vector = std::vector<double>;

  // Joint type codes shared with smcvel_pin/sim/native_specs.py (JOINT_TYPE_CODES).
  enum JointType : std::int64_t
  {
    REVOLUTE_X = 0,
    REVOLUTE_Y = 1,
    REVOLUTE_Z = 2,
    REVOLUTE_UNALIGNED = 3,
    PRISMATIC_X = 4,
    PRISMATIC_Y = 5,
    PRISMATIC_Z = 6,
    PRISMATIC_UNALIGNED = 7,
  };

  // A fixed-base pinocchio::Model as plain numbers (smcvel_pin.sim.native_specs.model_arrays):
  // one entry per joint 1..njoints-1, row-major 3x3 matrices.
  struct ModelArrays
  {
    std::size_t joints = 0;
    const std::int64_t * parents = nullptr;      // (joints,)
    const std::int64_t * joint_types = nullptr;  // (joints,)
    const double * axes = nullptr;               // (joints, 3)
    const double * rotations = nullptr;          // (joints, 3, 3) joint placement
    const double * translations = nullptr;       // (joints, 3)
    const double * masses = nullptr;             // (joints,)
    const double * levers = nullptr;             // (joints, 3) centre of mass in the joint frame
    const double * inertias = nullptr;           // (joints, 3, 3) at the centre of mass
    const double * armature = nullptr;           // (nv,)
    std::size_t armature_size = 0;
    const double * gravity = nullptr;            // (6,) linear, angular
  };

  // ---- model.cpp -------------------------------------------------------------------
  struct RigidBody; // a pinocchio::Model rebuilt from ModelArrays (defined in pinocchio_types.hpp)
  struct Workspace; // a pinocchio::Data of one RigidBody

  struct WorkspaceDeleter
  {
    void operator()(Workspace * w) const;
  };
  using WorkspacePtr = std::unique_ptr<Workspace, WorkspaceDeleter>;

  // Model::addJoint per joint, the body inertia copied as is (bit-exact, unlike
  // appendBodyToJoint on a fresh joint), then armature and gravity. Throws
  // std::invalid_argument on inconsistent arrays.
  std::shared_ptr<const RigidBody> build_rigid_body(const ModelArrays & arrays);
  int rigid_body_nv(const RigidBody & body);
  WorkspacePtr make_workspace(std::shared_ptr<const RigidBody> body);
  int workspace_nv(const Workspace & w);
  const char * pinocchio_version();

  // ---- rnea.cpp ----------------------------------------------------------------------
  // τ = M(q) a + C(q, q̇) q̇ + g(q) (pinocchio::rnea), as Python's pinocchio.rnea.
  void rnea(Workspace & w, const double * q, const double * v, const double * a, double * tau);
  // g(q), generalized gravity (pinocchio::computeGeneralizedGravity): the PI controller.
  void gravity(Workspace & w, const double * q, double * g);

  // ---- aba.cpp -----------------------------------------------------------------------
  // q̈ = ABA(q, q̇, τ) (pinocchio::aba, LOCAL convention), as Python's pinocchio.aba.
  void aba(Workspace & w, const double * q, const double * v, const double * tau, double * qdd);

  // The C++ floor of a closed-loop step, for the benchmarks: K steps of
  // τ = rnea(nominal, q, q̇, a); q̈ = aba(truth, q, q̇, τ); q̇ += h q̈; q += h q̇.
  void floor_loop(Workspace & nominal, Workspace & truth, double h, std::int64_t K, double * q,
                  double * v, const double * a);
} // namespace smcvel
