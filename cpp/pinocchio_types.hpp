// The Pinocchio types behind the opaque handles of smcvel_native.hpp. Included by
// model.cpp, rnea.cpp and aba.cpp only (the files that instantiate Pinocchio).
//
// Header-only Pinocchio 4.1.0 from the libpinocchio wheel: nothing links
// libpinocchio_default.so, so these instantiations (hidden visibility) cannot clash with
// the ones of Python's pinocchio module loaded in the same process.
#pragma once

#include "smcvel_native.hpp"

#if defined(PINOCCHIO_ENABLE_TEMPLATE_INSTANTIATION)
#error "header-only build: PINOCCHIO_ENABLE_TEMPLATE_INSTANTIATION makes the headers expect libpinocchio_default.so"
#endif
#if !defined(BOOST_MPL_LIMIT_LIST_SIZE) || !defined(BOOST_MPL_CFG_NO_PREPROCESSED_HEADERS)
#error "Pinocchio needs BOOST_MPL_LIMIT_LIST_SIZE=30, BOOST_MPL_LIMIT_VECTOR_SIZE=30, BOOST_MPL_CFG_NO_PREPROCESSED_HEADERS and BOOST_FUSION_INVOKE_MAX_ARITY=12 (set by CMakeLists.txt)"
#endif

#include <Eigen/Core>

#include <pinocchio/multibody.hpp>

namespace smcvel
{
  using Model = pinocchio::Model;
  using Data = pinocchio::Data;
  using ConstMap = Eigen::Map<const Eigen::VectorXd>;
  using Map = Eigen::Map<Eigen::VectorXd>;

  struct RigidBody
  {
    Model model;
  };

  // One Data per user of a model: the controller's nominal model and the plant's true
  // one each have their own (a run owns its workspaces: no shared state between runs).
  struct Workspace
  {
    std::shared_ptr<const RigidBody> body;
    Data data;
    Eigen::VectorXd q, v, x; // the arguments, as Eigen vectors (one instantiation each)

    explicit Workspace(std::shared_ptr<const RigidBody> b)
    : body(std::move(b))
    , data(body->model)
    , q(body->model.nq)
    , v(body->model.nv)
    , x(body->model.nv)
    {
    }
  };
} // namespace smcvel
