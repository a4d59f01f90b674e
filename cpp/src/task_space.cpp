#include "exoctl/task_space.hpp"

#include <cmath>

#include "exoctl/params.hpp"

namespace exoctl {

AugmentedTaskSpaceState::AugmentedTaskSpaceState(Eigen::Index task_rows, Eigen::Index /*joints*/)
    : gram(Eigen::MatrixXd::Zero(task_rows, task_rows)),
      cholesky(task_rows),
      task_of_b(Eigen::VectorXd::Zero(task_rows)) {}

AugmentedTaskSpace::AugmentedTaskSpace(Eigen::Index task_rows, Eigen::Index joints,
                                       AugmentedTaskSpaceParams params)
    : task_rows_(task_rows), joints_(joints), params_(std::move(params)) {
  params::require(task_rows > 0 && (joints == task_rows || joints == task_rows + 1),
                  "the augmented task space adds one coordinate (Eqs. 3-4): joints must be "
                  "task rows or task rows + 1, got " +
                      std::to_string(joints) + " joints for " + std::to_string(task_rows) +
                      " task rows");
  if (augmented()) {
    params::require_size("b", params_.b, joints);
    params::require(params_.b.allFinite() && params_.b.norm() > 0, "b must be finite and nonzero");
  }
  params::require_positive("manipulability_threshold", params_.manipulability_threshold);
  params::require_nonnegative("damping_max", params_.damping_max);
}

void AugmentedTaskSpace::update(const Eigen::Ref<const Eigen::MatrixXd>& jacobian_task,
                                AugmentedTaskSpaceState& state,
                                AugmentedTaskSpaceOutput& output) const noexcept {
  state.gram.noalias() = jacobian_task * jacobian_task.transpose();
  state.cholesky.compute(state.gram);
  double manipulability = 0.0;
  if (state.cholesky.info() == Eigen::Success) {
    manipulability = state.cholesky.matrixLLT().diagonal().prod();
  }
  double damping = 0.0;
  if (manipulability < params_.manipulability_threshold) {
    const double ratio = 1.0 - manipulability / params_.manipulability_threshold;
    damping = params_.damping_max * params_.damping_max * ratio * ratio;
    state.gram.diagonal().array() += damping;
    state.cholesky.compute(state.gram);
  }
  output.manipulability = manipulability;
  output.damping = damping;
  output.jacobian.topRows(task_rows_) = jacobian_task;
  if (!augmented()) {
    output.null_norm = 0.0;
    return;
  }
  state.task_of_b.noalias() = jacobian_task * params_.b;
  state.cholesky.solveInPlace(state.task_of_b);
  output.null_row = params_.b;
  output.null_row.noalias() -= jacobian_task.transpose() * state.task_of_b;
  output.jacobian.row(task_rows_) = output.null_row.transpose();
  output.null_norm = output.null_row.norm();
}

}  // namespace exoctl
