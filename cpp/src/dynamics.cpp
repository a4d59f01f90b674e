#include "exoctl/dynamics.hpp"

#include <pinocchio/algorithm/crba.hpp>
#include <pinocchio/algorithm/rnea.hpp>

namespace exoctl {

DynamicsState::DynamicsState(const Dynamics& dynamics)
    : data(dynamics.model()),
      gravity(Eigen::VectorXd::Zero(dynamics.model().nv)),
      mass(Eigen::MatrixXd::Zero(dynamics.model().nv, dynamics.model().nv)),
      nonlinear(Eigen::VectorXd::Zero(dynamics.model().nv)) {}

void Dynamics::gravity(const Eigen::Ref<const Eigen::VectorXd>& q,
                       DynamicsState& state) const noexcept {
  state.gravity = pinocchio::computeGeneralizedGravity(model_, state.data, q);
}

void Dynamics::mass_matrix(const Eigen::Ref<const Eigen::VectorXd>& q,
                           DynamicsState& state) const noexcept {
  pinocchio::crba(model_, state.data, q, pinocchio::Convention::WORLD);
  state.mass.triangularView<Eigen::Upper>() = state.data.M;
  state.mass.triangularView<Eigen::StrictlyLower>() = state.data.M.transpose();
}

void Dynamics::nonlinear(const Eigen::Ref<const Eigen::VectorXd>& q,
                         const Eigen::Ref<const Eigen::VectorXd>& dq,
                         DynamicsState& state) const noexcept {
  state.nonlinear = pinocchio::nonLinearEffects(model_, state.data, q, dq);
}

}  // namespace exoctl
