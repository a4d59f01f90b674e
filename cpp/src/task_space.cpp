#include "exoctl/task_space.hpp"

#include <cmath>

#include "exoctl/params.hpp"

namespace exoctl {

AugmentedTaskSpace::AugmentedTaskSpace(Eigen::Index task_rows, Eigen::Index joints,
                                       AugmentedTaskSpaceParams params)
    : task_rows_(task_rows), joints_(joints), params_(std::move(params)) {
  params::require(task_rows == 3 || task_rows == 6,
                  "task_rows must be 3 (position) or 6 (pose), got " + std::to_string(task_rows));
  params::require(joints == task_rows || joints == task_rows + 1,
                  "the augmented task space adds one coordinate (Eqs. 3-4): joints must be "
                  "task rows or task rows + 1, got " +
                      std::to_string(joints) + " joints for " + std::to_string(task_rows) +
                      " task rows");
  if (augmented()) {
    // Empty b: a unit vector along the last joint, a choice that only fixes the sign and scale
    // of the self-motion coordinate.
    if (params_.b.size() == 0) params_.b = Eigen::VectorXd::Unit(joints, joints - 1);
    params::require_size("b", params_.b, joints);
    params::require(params_.b.allFinite() && params_.b.norm() > 0, "b must be finite and nonzero");
  }
  params::require_positive("manipulability_threshold", params_.manipulability_threshold);
  params::require_nonnegative("damping_max", params_.damping_max);
}

void AugmentedTaskSpace::update(const Eigen::Ref<const Eigen::MatrixXd>& jacobian_task,
                                AugmentedTaskSpaceState& /*state*/,
                                AugmentedTaskSpaceOutput& output) const noexcept {
  if (task_rows_ == 6) {
    update_fixed<6>(jacobian_task, output);
  } else {
    update_fixed<3>(jacobian_task, output);
  }
}

// Fixed-size Gram matrix and Cholesky factor: unrolled, on the stack, no heap.
template <int Rows>
void AugmentedTaskSpace::update_fixed(const Eigen::Ref<const Eigen::MatrixXd>& jacobian_task,
                                      AugmentedTaskSpaceOutput& output) const noexcept {
  using Square = Eigen::Matrix<double, Rows, Rows>;
  Square gram;
  gram.noalias() = jacobian_task * jacobian_task.transpose();
  Eigen::LLT<Square> cholesky(gram);
  double manipulability = 0.0;
  if (cholesky.info() == Eigen::Success) {
    manipulability = cholesky.matrixLLT().diagonal().prod();
  }
  double damping = 0.0;
  if (manipulability < params_.manipulability_threshold) {
    const double ratio = 1.0 - manipulability / params_.manipulability_threshold;
    damping = params_.damping_max * params_.damping_max * ratio * ratio;
    gram.diagonal().array() += damping;
    cholesky.compute(gram);
  }
  output.manipulability = manipulability;
  output.damping = damping;
  output.jacobian.topRows(Rows) = jacobian_task;
  if (!augmented()) {
    output.null_norm = 0.0;
    return;
  }
  Eigen::Matrix<double, Rows, 1> task_of_b;
  task_of_b.noalias() = jacobian_task * params_.b;
  cholesky.solveInPlace(task_of_b);
  output.null_row = params_.b;
  output.null_row.noalias() -= jacobian_task.transpose() * task_of_b;
  output.jacobian.row(Rows) = output.null_row.transpose();
  output.null_norm = output.null_row.norm();
}

}  // namespace exoctl
