#pragma once
// Baseline controllers, for comparison in experiments.
//
// JointPdGravity: joint-space PD with gravity compensation
//   tau = K_p (q_d - q) + K_d (dq_d - dq) + g(q)
//
// ModelImpedance: the model-based impedance control written at the start of seed 000, Sec. III
//   u = M(q) J^-1 (a - Jdot dq) + C(q, dq) dq + g(q) - J^T f
//   a = xddot_d + M_i^-1 ( B_i (xdot_d - xdot) + D_i (x_d - x) + f )
// so that M_i (xddot - xddot_d) + B_i (xdot - xdot_d) + D_i (x - x_d) = f: the robot yields to the
// wrench f that the human exerts on it (base frame; the seed's f_e, the wrench the robot exerts,
// is -f, which fixes the signs above). J is the augmented Jacobian of task_space.hpp (square); the
// augmented coordinate x_a is regulated to 0 with the last entries of M_i, B_i, D_i, and its
// Jdot dq term is neglected (it is second order in the self-motion). x - x_d for orientation is
// the rotation vector log(R R_d^T) (base frame). M(q), C dq + g come from dynamics.hpp.
//
// Both end in the output stage (saturation; non-finite input -> zero torque and fault).
// update() is noexcept and allocation-free.

#include <Eigen/Core>
#include <Eigen/LU>

#include "exoctl/output_stage.hpp"
#include "exoctl/task_pid.hpp"
#include "exoctl/task_space.hpp"

namespace exoctl {

struct JointPdGravityParams {
  Eigen::VectorXd Kp, Kd;        ///< N m/rad, N m s/rad, > 0
  Eigen::VectorXd torque_limit;  ///< N m
};

struct JointPdGravityInput {
  explicit JointPdGravityInput(Eigen::Index joints);
  Eigen::VectorXd q, dq, q_desired, dq_desired;
  Eigen::VectorXd gravity;  ///< g(q), N m
};

struct JointPdGravityOutput {
  explicit JointPdGravityOutput(Eigen::Index joints) : tau(Eigen::VectorXd::Zero(joints)) {}
  Eigen::VectorXd tau;
  TorqueFlags flags;
};

class JointPdGravity {
 public:
  explicit JointPdGravity(JointPdGravityParams params);
  void update(const JointPdGravityInput& input, JointPdGravityOutput& output) const noexcept;
  Eigen::Index joints() const { return params_.Kp.size(); }
  const JointPdGravityParams& params() const { return params_; }

 private:
  JointPdGravityParams params_;
  TorqueOutput output_stage_;
};

struct ModelImpedanceParams {
  double dt = 0;  ///< control period, s, > 0 (integrates x_a; no default: the loop's)
  TaskKind task = TaskKind::Pose;
  Eigen::VectorXd M, B, D;  ///< target impedance M_i > 0, B_i >= 0, D_i >= 0 per coordinate
  Eigen::VectorXd torque_limit;
  AugmentedTaskSpaceParams augmentation;
};

struct ModelImpedanceInput {
  explicit ModelImpedanceInput(Eigen::Index joints);
  Eigen::Vector3d position = Eigen::Vector3d::Zero();
  Eigen::Matrix3d rotation = Eigen::Matrix3d::Identity();
  Eigen::MatrixXd jacobian;  ///< 6 x n, [v; w] base frame
  Eigen::Matrix<double, 6, 1> jacobian_dot_dq = Eigen::Matrix<double, 6, 1>::Zero();  ///< Jdot dq
  Eigen::VectorXd dq;
  Eigen::Vector3d position_desired = Eigen::Vector3d::Zero();
  Eigen::Matrix3d rotation_desired = Eigen::Matrix3d::Identity();
  Eigen::Matrix<double, 6, 1> twist_desired = Eigen::Matrix<double, 6, 1>::Zero();
  Eigen::Matrix<double, 6, 1> acceleration_desired = Eigen::Matrix<double, 6, 1>::Zero();
  Eigen::Matrix<double, 6, 1> wrench = Eigen::Matrix<double, 6, 1>::Zero();  ///< human on robot
  Eigen::MatrixXd mass;                                                      ///< M(q), n x n
  Eigen::VectorXd nonlinear;  ///< C(q, dq) dq + g(q), n
};

struct ModelImpedanceState {
  ModelImpedanceState(Eigen::Index task_rows, Eigen::Index joints);
  double augmented_position = 0;
  AugmentedTaskSpaceState augmentation;
  Eigen::PartialPivLU<Eigen::MatrixXd> lu;
  Eigen::VectorXd acceleration;        ///< a - Jdot dq, task coordinates
  Eigen::VectorXd joint_acceleration;  ///< J^-1 (a - Jdot dq)
};

struct ModelImpedanceOutput {
  explicit ModelImpedanceOutput(Eigen::Index joints)
      : tau(Eigen::VectorXd::Zero(joints)), augmentation(joints) {}
  Eigen::VectorXd tau;
  AugmentedTaskSpaceOutput augmentation;
  TorqueFlags flags;
};

class ModelImpedance {
 public:
  ModelImpedance(Eigen::Index joints, ModelImpedanceParams params);
  void reset(ModelImpedanceState& state) const noexcept { state.augmented_position = 0; }
  void update(const ModelImpedanceInput& input, ModelImpedanceState& state,
              ModelImpedanceOutput& output) const noexcept;
  Eigen::Index joints() const { return joints_; }
  Eigen::Index task_rows() const { return static_cast<Eigen::Index>(params_.task); }
  const ModelImpedanceParams& params() const { return params_; }

 private:
  Eigen::Index joints_;
  ModelImpedanceParams params_;
  AugmentedTaskSpace augmentation_;
  TorqueOutput output_stage_;
};

}  // namespace exoctl
