#include "exoctl/task_pid.hpp"

#include <limits>
#include <pinocchio/spatial/explog.hpp>

#include "exoctl/params.hpp"

namespace exoctl {

TaskSpacePidInput::TaskSpacePidInput(Eigen::Index joints)
    : jacobian(Eigen::MatrixXd::Zero(6, joints)),
      dq(Eigen::VectorXd::Zero(joints)),
      gravity(Eigen::VectorXd::Zero(joints)) {}

TaskSpacePidState::TaskSpacePidState(Eigen::Index coordinates, Eigen::Index task_rows,
                                     Eigen::Index joints)
    : integral(Eigen::VectorXd::Zero(coordinates)), augmentation(task_rows, joints) {}

TaskSpacePidOutput::TaskSpacePidOutput(Eigen::Index coordinates, Eigen::Index joints)
    : tau(Eigen::VectorXd::Zero(joints)),
      error(Eigen::VectorXd::Zero(coordinates)),
      error_rate(Eigen::VectorXd::Zero(coordinates)),
      task_command(Eigen::VectorXd::Zero(coordinates)),
      augmentation(joints) {}

namespace {
Eigen::Index checked_task_rows(TaskKind task) {
  params::require(task == TaskKind::Pose || task == TaskKind::Position,
                  "task must be pose (6 rows) or position (3 rows)");
  return static_cast<Eigen::Index>(task);
}
}  // namespace

TaskSpacePid::TaskSpacePid(Eigen::Index joints, TaskSpacePidParams params)
    : joints_(joints),
      params_(std::move(params)),
      augmentation_(checked_task_rows(params_.task), joints, params_.augmentation),
      output_stage_(params_.torque_limit) {
  const Eigen::Index n = coordinates();
  params::fill_if_empty(params_.integral_limit, n, std::numeric_limits<double>::infinity());
  params::require_positive("dt", params_.dt);
  params::require_gains(n, {{"Kp", params_.Kp}, {"Ki", params_.Ki, true}, {"Kd", params_.Kd}});
  params::require_size("integral_limit", params_.integral_limit, n);
  params::require_size("torque_limit", params_.torque_limit, joints);
  params::require_bound("integral_limit", params_.integral_limit);
}

void TaskSpacePid::reset(TaskSpacePidState& state) const noexcept {
  state.integral.setZero();
  state.augmented_position = 0;
  state.saturated = false;
}

void TaskSpacePid::update(const TaskSpacePidInput& input, TaskSpacePidState& state,
                          TaskSpacePidOutput& output) const noexcept {
  const bool finite = input.position.allFinite() && input.rotation.allFinite() &&
                      input.jacobian.allFinite() && input.dq.allFinite() &&
                      input.position_desired.allFinite() && input.rotation_desired.allFinite() &&
                      input.twist_desired.allFinite() && input.wrench.allFinite() &&
                      (!params_.gravity_compensation || input.gravity.allFinite());
  if (!finite) {
    output.flags = output_stage_.apply(output.tau, false);
    return;
  }
  const Eigen::Index m = task_rows();
  augmentation_.update(input.jacobian.topRows(m), state.augmentation, output.augmentation);
  const Eigen::MatrixXd& jacobian = output.augmentation.jacobian;

  output.error.head<3>() = input.position_desired - input.position;
  if (params_.task == TaskKind::Pose) {
    const Eigen::Matrix3d rotation_error = input.rotation_desired * input.rotation.transpose();
    output.error.segment<3>(3) = pinocchio::log3(rotation_error);
  }
  output.error_rate.noalias() = -jacobian * input.dq;
  output.error_rate.head(m) += input.twist_desired.head(m);
  if (augmentation_.augmented()) {
    state.augmented_position += params_.dt * output.augmentation.null_row.dot(input.dq);
    output.error[m] = -state.augmented_position;
  }

  if (!(params_.anti_windup && state.saturated)) {
    state.integral += params_.dt * params_.Ki.cwiseProduct(output.error);
    state.integral =
        state.integral.cwiseMax(-params_.integral_limit).cwiseMin(params_.integral_limit);
  }
  output.task_command = params_.Kp.cwiseProduct(output.error) + state.integral +
                        params_.Kd.cwiseProduct(output.error_rate);
  if (params_.force_feedthrough) output.task_command.head(m) -= input.wrench.head(m);  // +f = -f_h
  output.tau.noalias() = jacobian.transpose() * output.task_command;
  if (params_.gravity_compensation) output.tau += input.gravity;
  output.flags = output_stage_.apply(output.tau);
  state.saturated = output.flags.saturated;
}

}  // namespace exoctl
