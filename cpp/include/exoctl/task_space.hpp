#pragma once
// Augmented task space (seed 000, Eqs. 3-4) for an arm with one redundant joint:
//
//   J = [ J_1 ; hdot^T ],   hdot^T = [I - J_1^T (J_1 J_1^T)^-1 J_1] b          (n x n, J_1: (n-1) x
//   n)
//
// hdot spans the null space of J_1 (self motion); the extra coordinate x_a has xdot_a = hdot^T dq
// and reference 0. With n = m no row is added (J = J_1).
//
// Near singularities (J_1 J_1^T ill-conditioned) the inverse is damped (Nakamura/Chiaverini):
//   (J_1 J_1^T + lambda^2 I)^-1,   lambda^2 = lambda_max^2 (1 - w / w_0)^2  when w < w_0, else 0,
// with w = sqrt(det(J_1 J_1^T)) the manipulability (Yoshikawa). Documented threshold w_0 =
// manipulability_threshold. Output carries w, lambda^2 and |hdot| (which goes to 0 when b falls
// in the row space of J_1, the other way J loses rank) as conditioning measures.
// update() is noexcept and allocation-free.

#include <Eigen/Cholesky>
#include <Eigen/Core>

namespace exoctl {

struct AugmentedTaskSpaceParams {
  Eigen::VectorXd b;                       ///< n, the "small vector" of Eq. (4); |b| > 0 (empty:
                                           ///< the unit vector along the last joint)
  double manipulability_threshold = 1e-3;  ///< w_0, units of det(J_1 J_1^T)^(1/2)
  double damping_max = 0.05;               ///< lambda_max
};

/// Kept for the Params/Controller/State shape: the factorizations are fixed-size locals.
struct AugmentedTaskSpaceState {
  AugmentedTaskSpaceState(Eigen::Index /*task_rows*/, Eigen::Index /*joints*/) {}
};

struct AugmentedTaskSpaceOutput {
  explicit AugmentedTaskSpaceOutput(Eigen::Index joints)
      : jacobian(Eigen::MatrixXd::Zero(joints, joints)), null_row(Eigen::VectorXd::Zero(joints)) {}
  Eigen::MatrixXd jacobian;   ///< J, n x n
  Eigen::VectorXd null_row;   ///< hdot (zero size-n vector when n = m)
  double manipulability = 0;  ///< w = sqrt(det(J_1 J_1^T))
  double damping = 0;         ///< lambda^2 used
  double null_norm = 0;       ///< |hdot|
};

class AugmentedTaskSpace {
 public:
  /// \param task_rows m, rows of J_1: 3 (position task) or 6 (pose task); joints n; n - m must
  /// be 0 or 1.
  AugmentedTaskSpace(Eigen::Index task_rows, Eigen::Index joints, AugmentedTaskSpaceParams params);
  void update(const Eigen::Ref<const Eigen::MatrixXd>& jacobian_task,
              AugmentedTaskSpaceState& state, AugmentedTaskSpaceOutput& output) const noexcept;
  Eigen::Index task_rows() const { return task_rows_; }
  Eigen::Index joints() const { return joints_; }
  bool augmented() const { return joints_ > task_rows_; }
  const AugmentedTaskSpaceParams& params() const { return params_; }

 private:
  template <int Rows>
  void update_fixed(const Eigen::Ref<const Eigen::MatrixXd>& jacobian_task,
                    AugmentedTaskSpaceOutput& output) const noexcept;
  Eigen::Index task_rows_, joints_;
  AugmentedTaskSpaceParams params_;
};

}  // namespace exoctl
