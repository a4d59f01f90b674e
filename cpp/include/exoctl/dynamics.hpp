#pragma once
// Rigid-body dynamics of the model, for gravity compensation and the model-based baselines:
//
//   M(q) ddq + C(q, dq) dq + g(q) = tau            (seed 000 Eq. 2; seed 003 Eq. 3 without B_0)
//
// gravity()     g(q)                 (pinocchio computeGeneralizedGravity), N m
// mass_matrix() M(q), symmetric      (pinocchio crba; includes the MJCF armature), kg m^2
// nonlinear()   C(q, dq) dq + g(q)   (pinocchio nonLinearEffects), N m
// Results land in the state; every call is noexcept and allocation-free.

#include <Eigen/Core>
#include <pinocchio/multibody/data.hpp>
#include <pinocchio/multibody/model.hpp>

namespace exoctl {

class Dynamics;

struct DynamicsState {
  explicit DynamicsState(const Dynamics& dynamics);
  pinocchio::Data data;
  Eigen::VectorXd gravity;    ///< g(q), nv
  Eigen::MatrixXd mass;       ///< M(q), nv x nv
  Eigen::VectorXd nonlinear;  ///< C(q, dq) dq + g(q), nv
};

class Dynamics {
 public:
  explicit Dynamics(pinocchio::Model model) : model_(std::move(model)) {}
  void gravity(const Eigen::Ref<const Eigen::VectorXd>& q, DynamicsState& state) const noexcept;
  void mass_matrix(const Eigen::Ref<const Eigen::VectorXd>& q, DynamicsState& state) const noexcept;
  void nonlinear(const Eigen::Ref<const Eigen::VectorXd>& q,
                 const Eigen::Ref<const Eigen::VectorXd>& dq, DynamicsState& state) const noexcept;
  const pinocchio::Model& model() const { return model_; }

 private:
  pinocchio::Model model_;
};

}  // namespace exoctl
