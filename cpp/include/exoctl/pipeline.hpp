#pragma once
// The seed 000 control step for an exoskeleton with force/torque sensors, one call per period:
//
//   q, dq, F_i, Gamma_i
//     -> kinematics     p, R, J of the task frame; R_i, r_i of every sensor   (kinematics.hpp)
//     -> fusion         f_d = [f_0; tau_0], base frame                          (fusion.hpp)
//     -> reference      from f_d: PID admittance, Eqs. (14)-(15), or the        (admittance.hpp)
//                       impedance filter, Eq. (13); or a fixed pose (position hold, regulation)
//     -> controller     augmented task-space PID, Eqs. (3)-(4), (17)-(19)[, (25)] (task_pid.hpp);
//                       Eq. (17)'s f: the end effector's sensor's wrench (contact_sensor)
//     -> output stage   saturation, non-finite -> zero torque                   (output_stage.hpp)
//
// The reference is x_d = [p_d; phi_d]: p_d is the task-frame position (m, base frame) and phi_d
// a rotation vector (rad, base frame) with R_d = exp(phi_d) R_0. reset() puts p_d and R_0 at
// the task frame's current pose (phi_d = 0); set_target() moves a fixed reference elsewhere.
// All joints of the model are actuated here (n = nv); with gravity_compensation the PID adds
// pinocchio's g(q) (Eq. 25). update() is noexcept and allocation-free.

#include <Eigen/Core>
#include <optional>
#include <string>
#include <vector>

#include "exoctl/admittance.hpp"
#include "exoctl/dynamics.hpp"
#include "exoctl/fusion.hpp"
#include "exoctl/kinematics.hpp"
#include "exoctl/task_pid.hpp"

namespace exoctl {

enum class TorqueReference { Base, TaskFrame };
enum class ReferenceKind { PidAdmittance, ImpedanceFilter, Fixed };

struct TaskSpacePipelineParams {
  std::string task_frame = "end_effector";
  std::vector<std::string> sensor_frames;
  /// Eq. (17)'s f (controller.force_feedthrough): the index into sensor_frames of the sensor at
  /// the end effector, its wrench taken about the task frame. Eqs. (2), (5) and (17) have one f,
  /// "the contact force and torque in the end-effector", which J_1^T maps to the joints; the fused
  /// f_d of all the sensors (Sec. III) is the reference generator's input, not (17)'s f. -1: none
  /// (refused with force_feedthrough).
  int contact_sensor = -1;
  /// Point the fused torque is taken about: the base origin (the seed's r_i) or the task frame.
  TorqueReference torque_reference = TorqueReference::Base;
  WrenchFusionParams fusion;
  ReferenceKind reference = ReferenceKind::PidAdmittance;
  PidAdmittanceParams admittance;          ///< 6 axes; used with ReferenceKind::PidAdmittance
  ImpedanceFilterParams impedance_filter;  ///< 6 axes; used with ReferenceKind::ImpedanceFilter
  TaskSpacePidParams controller;           ///< task must be Pose
  /// Remark 2's approximate gravity g_hat (with controller.gravity_compensation): g of the model
  /// with every link's mass times this (1: the model's own g, Eq. (25) with g_hat = g).
  double gravity_mass_scale = 1;
};

class TaskSpacePipeline;

struct TaskSpacePipelineState {
  explicit TaskSpacePipelineState(const TaskSpacePipeline& pipeline);
  KinematicsState kinematics;
  DynamicsState dynamics;
  PidAdmittanceState admittance;
  ImpedanceFilterState impedance_filter;
  TaskSpacePidState controller;
  TaskSpacePidInput controller_input;
  Eigen::Matrix3Xd sensor_rotations;                                                  ///< 3 x 3N
  Eigen::Matrix3Xd sensor_positions;                                                  ///< 3 x N
  Eigen::Matrix3d rotation_origin = Eigen::Matrix3d::Identity();                      ///< R_0
  Eigen::Matrix<double, 6, 1> fixed_reference = Eigen::Matrix<double, 6, 1>::Zero();  ///< Fixed x_d
};

struct TaskSpacePipelineOutput {
  explicit TaskSpacePipelineOutput(const TaskSpacePipeline& pipeline);
  Eigen::VectorXd tau;
  Eigen::Matrix<double, 6, 1> wrench_base = Eigen::Matrix<double, 6, 1>::Zero();
  ReferenceOutput reference;
  TaskSpacePidOutput controller;
  bool fault = false;
};

class TaskSpacePipeline {
 public:
  TaskSpacePipeline(const pinocchio::Model& model, TaskSpacePipelineParams params);

  /// Puts the reference at the current task pose and clears the integrators.
  void reset(const Eigen::Ref<const Eigen::VectorXd>& q,
             TaskSpacePipelineState& state) const noexcept;
  /// Moves a fixed reference (ReferenceKind::Fixed) to position p_d (m) and rotation R_d.
  void set_target(const Eigen::Vector3d& position_desired, const Eigen::Matrix3d& rotation_desired,
                  TaskSpacePipelineState& state) const noexcept;

  /// \param q, dq joint positions and velocities (nq), rad and rad/s
  /// \param force_sensor 3 x N forces, each in its sensor frame, N (human on robot)
  /// \param torque_sensor 3 x N torques, each in its sensor frame, N m
  void update(const Eigen::Ref<const Eigen::VectorXd>& q,
              const Eigen::Ref<const Eigen::VectorXd>& dq,
              const Eigen::Ref<const Eigen::Matrix3Xd>& force_sensor,
              const Eigen::Ref<const Eigen::Matrix3Xd>& torque_sensor,
              TaskSpacePipelineState& state, TaskSpacePipelineOutput& output) const noexcept;

  const Kinematics& kinematics() const { return kinematics_; }
  const Dynamics& dynamics() const { return dynamics_; }
  const WrenchFusion& fusion() const { return fusion_; }
  /// The PID admittance (ReferenceKind::PidAdmittance only).
  const PidAdmittance& admittance() const { return *admittance_; }
  const TaskSpacePid& controller() const { return controller_; }
  Eigen::Index sensor_count() const { return fusion_.sensor_count(); }
  const TaskSpacePipelineParams& params() const { return params_; }

 private:
  TaskSpacePipelineParams params_;
  Kinematics kinematics_;
  Dynamics dynamics_;
  WrenchFusion fusion_;
  std::optional<PidAdmittance> admittance_;
  std::optional<ImpedanceFilter> impedance_filter_;
  TaskSpacePid controller_;
};

}  // namespace exoctl
