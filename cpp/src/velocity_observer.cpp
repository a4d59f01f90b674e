#include "exoctl/velocity_observer.hpp"

#include <cmath>
#include <pinocchio/algorithm/aba.hpp>
#include <pinocchio/algorithm/frames.hpp>
#include <pinocchio/algorithm/jacobian.hpp>

#include "exoctl/params.hpp"
#include "exoctl/pinocchio_ref.hpp"

namespace exoctl {

VelocityObserverState::VelocityObserverState(const VelocityObserver& observer)
    : data(observer.model()),
      q(Eigen::VectorXd::Zero(observer.model().nq)),
      v(Eigen::VectorXd::Zero(observer.model().nv)),
      disturbance(Eigen::VectorXd::Zero(observer.model().nv)),
      torque(Eigen::VectorXd::Zero(observer.model().nv)),
      acceleration(Eigen::VectorXd::Zero(observer.model().nv)),
      jacobian(Eigen::Matrix<double, 6, Eigen::Dynamic>::Zero(6, observer.model().nv)) {}

VelocityObserver::VelocityObserver(pinocchio::Model model, VelocityObserverParams params)
    : model_(std::move(model)), params_(std::move(params)) {
  params::require_positive("dt", params_.dt);
  params::require_positive("bandwidth_hz", params_.bandwidth_hz);
  const double nyquist_fraction = 2 * M_PI * params_.bandwidth_hz * params_.dt;
  params::require(nyquist_fraction < 1, "bandwidth_hz must be below 1 / (2 pi dt) = " +
                                            params::number(1 / (2 * M_PI * params_.dt)) +
                                            " Hz, got " + params::number(params_.bandwidth_hz));
  params::require(model_.nq == model_.nv,
                  "the model must have only 1-dof joints (nq == nv), got nq " +
                      std::to_string(model_.nq) + ", nv " + std::to_string(model_.nv));
  if (!params_.force_frame.empty()) {
    params::require(model_.existFrame(params_.force_frame),
                    "force_frame: no frame '" + params_.force_frame + "'");
    force_frame_ = model_.getFrameId(params_.force_frame);
    has_force_ = true;
  }
  const double p = std::exp(-nyquist_fraction);
  const double alpha = 1 - p * p * p;
  const double sum = 3 - 3 * p - alpha;                 // beta + gamma
  const double difference = 3 * p * p - 3 + 2 * alpha;  // gamma - beta
  gains_ << alpha, (sum - difference) / 2, (sum + difference) / 2;
}

void VelocityObserver::reset(const Eigen::Ref<const Eigen::VectorXd>& q,
                             VelocityObserverState& state) const noexcept {
  state.q = q;
  state.v.setZero();
  state.disturbance.setZero();
}

void VelocityObserver::correct(const Eigen::Ref<const Eigen::VectorXd>& q_measured,
                               VelocityObserverState& state) const noexcept {
  if (!q_measured.allFinite()) return;  // a lost reading: keep the prediction
  const double dt = params_.dt;
  for (Eigen::Index j = 0; j < model_.nv; ++j) {
    const double e = q_measured[j] - state.q[j];
    state.q[j] += gains_[0] * e;
    state.v[j] += gains_[1] / dt * e;
    state.disturbance[j] += 2 * gains_[2] / (dt * dt) * e;
  }
}

void VelocityObserver::predict(const Eigen::Ref<const Eigen::VectorXd>& tau,
                               const Eigen::Vector3d& force,
                               VelocityObserverState& state) const noexcept {
  const double dt = params_.dt;
  state.acceleration = state.disturbance;
  if (tau.allFinite() && (!has_force_ || force.allFinite())) {
    state.torque = tau - model_.damping.cwiseProduct(state.v);
    if (has_force_) {
      // computeJointJacobians links to pinocchio's compiled copy; computeFrameJacobian is a
      // header template that alone cost this file 23 CPU s to compile (issue 25). getFrameJacobian
      // writes only the columns of the frame's supporting joints.
      pinocchio::computeJointJacobians(model_, state.data, state.q);
      state.jacobian.setZero();
      pinocchio::getFrameJacobian(model_, state.data, force_frame_, pinocchio::LOCAL,
                                  state.jacobian);
      state.torque.noalias() += state.jacobian.topRows<3>().transpose() * force;
    }
    state.acceleration += pinocchio::aba(model_, state.data, as_ref(state.q), as_ref(state.v),
                                         as_ref(state.torque), pinocchio::Convention::WORLD);
  }
  state.q += dt * state.v + 0.5 * dt * dt * state.acceleration;
  state.v += dt * state.acceleration;
}

}  // namespace exoctl
