// Translation unit of the Pinocchio part: the rebuild of a pinocchio::Model from plain
// numbers, and its Data.
//
// A Python pinocchio.Model is a Boost.Python object that nanobind cannot take, so Python
// flattens it (smcvel_pin.sim.native_specs.model_arrays) and this file calls Model::addJoint
// for each joint with the same joint type, axis and placement, and copies the same body
// inertia, armature and gravity. rnea/aba/computeGeneralizedGravity on the rebuilt model
// then equal Python pinocchio's bit for bit (tests/native/test_model.py).
#include "pinocchio_types.hpp"

#include <cmath>
#include <stdexcept>
#include <string>

namespace smcvel
{
  namespace
  {
    using RowMatrix3 = Eigen::Matrix<double, 3, 3, Eigen::RowMajor>;

    std::string joint_label(std::size_t i)
    {
      return "joint " + std::to_string(i + 1);
    }

    pinocchio::JointModel make_joint(std::int64_t code, const Eigen::Vector3d & axis, std::size_t i)
    {
      const bool unaligned = code == REVOLUTE_UNALIGNED || code == PRISMATIC_UNALIGNED;
      if (unaligned && !(std::abs(axis.norm() - 1.0) <= 1e-9))
        throw std::invalid_argument(joint_label(i) + ": the axis of an unaligned joint must be a unit vector");
      switch (code)
      {
      case REVOLUTE_X:
        return pinocchio::JointModelRX();
      case REVOLUTE_Y:
        return pinocchio::JointModelRY();
      case REVOLUTE_Z:
        return pinocchio::JointModelRZ();
      case REVOLUTE_UNALIGNED:
        return pinocchio::JointModelRevoluteUnaligned(axis);
      case PRISMATIC_X:
        return pinocchio::JointModelPX();
      case PRISMATIC_Y:
        return pinocchio::JointModelPY();
      case PRISMATIC_Z:
        return pinocchio::JointModelPZ();
      case PRISMATIC_UNALIGNED:
        return pinocchio::JointModelPrismaticUnaligned(axis);
      default:
        throw std::invalid_argument(joint_label(i) + ": unknown joint type code " + std::to_string(code));
      }
    }
  } // namespace

  std::shared_ptr<const RigidBody> build_rigid_body(const ModelArrays & a)
  {
    auto body = std::make_shared<RigidBody>();
    Model & model = body->model;
    for (std::size_t i = 0; i < a.joints; ++i)
    {
      const std::int64_t parent = a.parents[i];
      if (parent < 0 || parent > static_cast<std::int64_t>(i))
        throw std::invalid_argument(
          joint_label(i) + ": parent index " + std::to_string(parent)
          + " must be below the joint's own index (joints in depth-first order)");
      const Eigen::Map<const Eigen::Vector3d> axis(a.axes + 3 * i);
      const Eigen::Map<const RowMatrix3> R(a.rotations + 9 * i);
      const Eigen::Map<const Eigen::Vector3d> p(a.translations + 3 * i);
      const Eigen::Map<const Eigen::Vector3d> com(a.levers + 3 * i);
      const Eigen::Map<const RowMatrix3> I(a.inertias + 9 * i);
      if (!((I - I.transpose()).cwiseAbs().maxCoeff() <= 1e-12 * (1.0 + I.cwiseAbs().maxCoeff())))
        throw std::invalid_argument(joint_label(i) + ": rotational inertia is not symmetric");
      const pinocchio::SE3 placement{Eigen::Matrix3d(R), Eigen::Vector3d(p)};
      const auto id = model.addJoint(static_cast<pinocchio::JointIndex>(parent),
                                     make_joint(a.joint_types[i], axis, i), placement,
                                     "joint_" + std::to_string(i + 1));
      // Python's merged body inertia, copied: Zero + Y (appendBodyToJoint) would round
      model.inertias[id] = pinocchio::Inertia(a.masses[i], Eigen::Vector3d(com), Eigen::Matrix3d(I));
    }
    if (static_cast<int>(a.armature_size) != model.nv)
      throw std::invalid_argument("armature has " + std::to_string(a.armature_size)
                                  + " entries, expected nv = " + std::to_string(model.nv));
    if (model.nv != model.nq)
      throw std::invalid_argument("only one-degree-of-freedom joints are supported (nq = nv)");
    model.armature = ConstMap(a.armature, model.nv);
    model.gravity = pinocchio::Motion(Eigen::Vector3d(a.gravity[0], a.gravity[1], a.gravity[2]),
                                      Eigen::Vector3d(a.gravity[3], a.gravity[4], a.gravity[5]));
    return body;
  }

  int rigid_body_nv(const RigidBody & body)
  {
    return body.model.nv;
  }

  void WorkspaceDeleter::operator()(Workspace * w) const
  {
    delete w;
  }

  WorkspacePtr make_workspace(std::shared_ptr<const RigidBody> body)
  {
    return WorkspacePtr(new Workspace(std::move(body)));
  }

  int workspace_nv(const Workspace & w)
  {
    return w.body->model.nv;
  }

  const char * pinocchio_version()
  {
    return PINOCCHIO_VERSION;
  }
} // namespace smcvel
