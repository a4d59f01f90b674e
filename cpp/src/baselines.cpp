#include "exoctl/baselines.hpp"

#include <pinocchio/spatial/explog.hpp>

#include "exoctl/params.hpp"

namespace exoctl {

JointPdGravityInput::JointPdGravityInput(Eigen::Index joints)
    : q(Eigen::VectorXd::Zero(joints)),
      dq(Eigen::VectorXd::Zero(joints)),
      q_desired(Eigen::VectorXd::Zero(joints)),
      dq_desired(Eigen::VectorXd::Zero(joints)),
      gravity(Eigen::VectorXd::Zero(joints)) {}

JointPdGravity::JointPdGravity(JointPdGravityParams params)
    : params_(std::move(params)), output_stage_(params_.torque_limit) {
  const Eigen::Index n = params_.Kp.size();
  params::require(n > 0, "Kp must have at least one joint");
  params::require_gains(n, {{"Kp", params_.Kp}, {"Kd", params_.Kd}});
  params::require_size("torque_limit", params_.torque_limit, n);
}

void JointPdGravity::update(const JointPdGravityInput& input,
                            JointPdGravityOutput& output) const noexcept {
  const bool finite = input.q.allFinite() && input.dq.allFinite() && input.q_desired.allFinite() &&
                      input.dq_desired.allFinite() && input.gravity.allFinite();
  output.tau = params_.Kp.cwiseProduct(input.q_desired - input.q) +
               params_.Kd.cwiseProduct(input.dq_desired - input.dq) + input.gravity;
  output.flags = output_stage_.apply(output.tau, finite);
}

ModelImpedanceInput::ModelImpedanceInput(Eigen::Index joints)
    : jacobian(Eigen::MatrixXd::Zero(6, joints)),
      dq(Eigen::VectorXd::Zero(joints)),
      mass(Eigen::MatrixXd::Identity(joints, joints)),
      nonlinear(Eigen::VectorXd::Zero(joints)) {}

ModelImpedanceState::ModelImpedanceState(Eigen::Index task_rows, Eigen::Index joints)
    : augmentation(task_rows, joints),
      lu(joints),
      acceleration(Eigen::VectorXd::Zero(joints)),
      joint_acceleration(Eigen::VectorXd::Zero(joints)) {}

ModelImpedance::ModelImpedance(Eigen::Index joints, ModelImpedanceParams params)
    : joints_(joints),
      params_(std::move(params)),
      augmentation_(static_cast<Eigen::Index>(params_.task), joints, params_.augmentation),
      output_stage_(params_.torque_limit) {
  params::require_positive("dt", params_.dt);
  params::require_gains(joints, {{"M", params_.M}, {"B", params_.B, true}, {"D", params_.D, true}});
  params::require_size("torque_limit", params_.torque_limit, joints);
}

void ModelImpedance::update(const ModelImpedanceInput& input, ModelImpedanceState& state,
                            ModelImpedanceOutput& output) const noexcept {
  const bool finite = input.position.allFinite() && input.rotation.allFinite() &&
                      input.jacobian.allFinite() && input.jacobian_dot_dq.allFinite() &&
                      input.dq.allFinite() && input.position_desired.allFinite() &&
                      input.rotation_desired.allFinite() && input.twist_desired.allFinite() &&
                      input.acceleration_desired.allFinite() && input.wrench.allFinite() &&
                      input.mass.allFinite() && input.nonlinear.allFinite();
  if (!finite) {
    output.flags = output_stage_.apply(output.tau, false);
    return;
  }
  const Eigen::Index m = task_rows();
  augmentation_.update(input.jacobian.topRows(m), state.augmentation, output.augmentation);
  const Eigen::MatrixXd& jacobian = output.augmentation.jacobian;

  // a - Jdot dq, coordinate by coordinate; state.acceleration holds it.
  Eigen::VectorXd& a = state.acceleration;
  a.noalias() = -jacobian * input.dq;  // -xdot
  Eigen::Matrix<double, 6, 1> offset;  // x - x_d
  offset.head<3>() = input.position - input.position_desired;
  offset.tail<3>() =
      pinocchio::log3(Eigen::Matrix3d(input.rotation * input.rotation_desired.transpose()));
  for (Eigen::Index i = 0; i < m; ++i) {
    a[i] = input.acceleration_desired[i] - input.jacobian_dot_dq[i] +
           (params_.B[i] * (input.twist_desired[i] + a[i]) - params_.D[i] * offset[i] +
            input.wrench[i]) /
               params_.M[i];
  }
  if (augmentation_.augmented()) {
    const double rate = -a[m];
    state.augmented_position += params_.dt * rate;
    a[m] = -(params_.B[m] * rate + params_.D[m] * state.augmented_position) / params_.M[m];
  }
  state.lu.compute(jacobian);
  state.joint_acceleration = state.lu.solve(a);  // J^-1 (a - Jdot dq)
  output.tau.noalias() = input.mass * state.joint_acceleration;
  output.tau += input.nonlinear;
  output.tau.noalias() -= jacobian.topRows(m).transpose() * input.wrench.head(m);
  output.flags = output_stage_.apply(output.tau);
}

}  // namespace exoctl
