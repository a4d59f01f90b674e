#pragma once
// Linear PID in the (augmented) task space, seed 000, Eqs. (17)-(19), and its gravity-compensated
// variant, Eq. (25):
//
//   u_x = K_p xt + xi + K_d xt_dot [- f_h]       (17),(19)   xi_dot = K_i xt, xi(0) = 0
//   u   = J^T u_x [+ g_hat(q)]                   (18),(25)   (J^T g_hat_x = g_hat)
//
// Eq. (17)'s +f cancels the -f of the dynamics (2) and (5), where f is the force the device
// applies to its environment. The sensors, and the admittance that moves along their force, give
// the force the user applies to the device, f_h = -f: the term is -f_h.
//
// xt = x_d - x, per task coordinate:
//   position     p_d - p                           (m, base frame)
//   orientation  log(R_d R^T)                      (rad, rotation vector in the base frame; its
//                                                   rate is w_d - w, the geometric Jacobian's
//                                                   angular rows)
//   augmented    0 - x_a, x_a = integral(hdot^T dq) (Eqs. 3-4: the extra coordinate's reference is
//   0)
// xt_dot = xdot_d - J dq with J the augmented Jacobian of task_space.hpp.
// The task is "pose" (6 rows: position, orientation) or "position" (3 rows); with one joint more
// than task rows the augmented coordinate is added.
//
// |xi_i| <= integral_limit_i. Not in the paper: with anti_windup, every xi_i holds while any
// joint's torque was clamped in the previous cycle (off by default: Eq. (19) integrates always).
// Output stage (output_stage.hpp): torque saturation; non-finite input -> zero torque and fault,
// state untouched. update() is noexcept and allocation-free.
//
// Units: K_p in N/m (N m/rad), K_i in N/(m s), K_d in N s/m; wrench f in N and N m; tau in N m.

#include <Eigen/Core>

#include "exoctl/output_stage.hpp"
#include "exoctl/task_space.hpp"

namespace exoctl {

enum class TaskKind { Position = 3, Pose = 6 };

struct TaskSpacePidParams {
  double dt = 0;  ///< control period, s, > 0 (no default: the loop's)
  TaskKind task = TaskKind::Pose;
  Eigen::VectorXd Kp, Ki, Kd;      ///< diagonal gains, one per task coordinate (incl. augmented)
  Eigen::VectorXd integral_limit;  ///< bound on |xi| per coordinate, > 0 (inf for none; empty: inf)
  Eigen::VectorXd torque_limit;    ///< per joint, N m
  bool force_feedthrough = false;  ///< Eq. (17)'s f term: subtract the user's wrench f_h
  bool gravity_compensation = false;  ///< Eq. (25): add g_hat(q) given in the input
  bool anti_windup = false;           ///< not in the paper: hold xi while the torque is saturated
  AugmentedTaskSpaceParams augmentation;
};

struct TaskSpacePidInput {
  explicit TaskSpacePidInput(Eigen::Index joints);
  Eigen::Vector3d position = Eigen::Vector3d::Zero();              ///< p, base frame, m
  Eigen::Matrix3d rotation = Eigen::Matrix3d::Identity();          ///< R_base_task
  Eigen::MatrixXd jacobian;                                        ///< 6 x n, [v; w], base frame
  Eigen::VectorXd dq;                                              ///< n, rad/s
  Eigen::Vector3d position_desired = Eigen::Vector3d::Zero();      ///< p_d
  Eigen::Matrix3d rotation_desired = Eigen::Matrix3d::Identity();  ///< R_d
  Eigen::Matrix<double, 6, 1> twist_desired = Eigen::Matrix<double, 6, 1>::Zero();  ///< [v_d; w_d]
  Eigen::Matrix<double, 6, 1> wrench =
      Eigen::Matrix<double, 6, 1>::Zero();  ///< f_h = -f of Eq. (17)
  Eigen::VectorXd gravity;                  ///< g_hat(q), n, N m
};

struct TaskSpacePidState {
  TaskSpacePidState(Eigen::Index coordinates, Eigen::Index task_rows, Eigen::Index joints);
  Eigen::VectorXd integral;       ///< xi
  double augmented_position = 0;  ///< x_a
  bool saturated = false;         ///< the previous torque was clamped
  AugmentedTaskSpaceState augmentation;
};

struct TaskSpacePidOutput {
  TaskSpacePidOutput(Eigen::Index coordinates, Eigen::Index joints);
  Eigen::VectorXd tau;           ///< n, N m
  Eigen::VectorXd error;         ///< xt
  Eigen::VectorXd error_rate;    ///< xt_dot
  Eigen::VectorXd task_command;  ///< u_x
  AugmentedTaskSpaceOutput augmentation;
  TorqueFlags flags;
};

class TaskSpacePid {
 public:
  TaskSpacePid(Eigen::Index joints, TaskSpacePidParams params);
  void reset(TaskSpacePidState& state) const noexcept;
  void update(const TaskSpacePidInput& input, TaskSpacePidState& state,
              TaskSpacePidOutput& output) const noexcept;

  Eigen::Index joints() const { return joints_; }
  Eigen::Index task_rows() const { return static_cast<Eigen::Index>(params_.task); }
  Eigen::Index coordinates() const { return augmentation_.joints(); }
  TaskSpacePidState make_state() const { return {coordinates(), task_rows(), joints_}; }
  TaskSpacePidOutput make_output() const { return {coordinates(), joints_}; }
  const TaskSpacePidParams& params() const { return params_; }

 private:
  Eigen::Index joints_;
  TaskSpacePidParams params_;
  AugmentedTaskSpace augmentation_;
  TorqueOutput output_stage_;
};

}  // namespace exoctl
