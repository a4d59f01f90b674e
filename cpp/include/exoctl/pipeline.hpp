#pragma once
// The seed 000 control step for an exoskeleton with force/torque sensors, one call per period:
//
//   q, dq, F_i, Gamma_i
//     -> kinematics     p, R, J of the task frame; R_i, r_i of every sensor   (kinematics.hpp)
//     -> fusion         f_d = [f_0; tau_0], base frame                          (fusion.hpp)
//     -> reference      PID admittance, Eqs. (14)-(15), from f_d                (admittance.hpp)
//     -> controller     augmented task-space PID, Eqs. (3)-(4), (17)-(19)[, (25)] (task_pid.hpp)
//     -> output stage   saturation, non-finite -> zero torque                   (output_stage.hpp)
//
// The admittance reference is x_d = [p_d; phi_d]: p_d is the task-frame position (m, base
// frame) and phi_d a rotation vector (rad, base frame) with R_d = exp(phi_d) R_0, R_0 the task
// frame's rotation at reset(). All joints of the model are actuated here (n = nv); with
// gravity_compensation the PID adds pinocchio's g(q) (Eq. 25).
// update() is noexcept and allocation-free.

#include <Eigen/Core>

#include <string>
#include <vector>

#include "exoctl/admittance.hpp"
#include "exoctl/dynamics.hpp"
#include "exoctl/fusion.hpp"
#include "exoctl/kinematics.hpp"
#include "exoctl/task_pid.hpp"

namespace exoctl {

enum class TorqueReference { Base, TaskFrame };

struct AdmittancePipelineParams {
  std::string task_frame = "end_effector";
  std::vector<std::string> sensor_frames;
  /// Point the fused torque is taken about: the base origin (the seed's r_i) or the task frame.
  TorqueReference torque_reference = TorqueReference::Base;
  WrenchFusionParams fusion;
  PidAdmittanceParams admittance;  ///< 6 axes
  TaskSpacePidParams controller;   ///< task must be Pose
};

class AdmittancePipeline;

struct AdmittancePipelineState {
  explicit AdmittancePipelineState(const AdmittancePipeline& pipeline);
  KinematicsState kinematics;
  DynamicsState dynamics;
  PidAdmittanceState admittance;
  TaskSpacePidState controller;
  TaskSpacePidInput controller_input;
  Eigen::Matrix3Xd sensor_rotations;  ///< 3 x 3N
  Eigen::Matrix3Xd sensor_positions;  ///< 3 x N
  Eigen::Matrix3d rotation_origin = Eigen::Matrix3d::Identity();  ///< R_0
};

struct AdmittancePipelineOutput {
  explicit AdmittancePipelineOutput(const AdmittancePipeline& pipeline);
  Eigen::VectorXd tau;
  Eigen::Matrix<double, 6, 1> wrench_base = Eigen::Matrix<double, 6, 1>::Zero();
  ReferenceOutput reference;
  TaskSpacePidOutput controller;
  bool fault = false;
};

class AdmittancePipeline {
 public:
  AdmittancePipeline(const pinocchio::Model& model, AdmittancePipelineParams params);

  /// Puts the admittance reference at the current task pose and clears the integrators.
  void reset(const Eigen::Ref<const Eigen::VectorXd>& q, AdmittancePipelineState& state) const noexcept;

  /// \param q, dq joint positions and velocities (nq), rad and rad/s
  /// \param force_sensor 3 x N forces, each in its sensor frame, N (human on robot)
  /// \param torque_sensor 3 x N torques, each in its sensor frame, N m
  void update(const Eigen::Ref<const Eigen::VectorXd>& q, const Eigen::Ref<const Eigen::VectorXd>& dq,
              const Eigen::Ref<const Eigen::Matrix3Xd>& force_sensor,
              const Eigen::Ref<const Eigen::Matrix3Xd>& torque_sensor,
              AdmittancePipelineState& state, AdmittancePipelineOutput& output) const noexcept;

  const Kinematics& kinematics() const { return kinematics_; }
  const Dynamics& dynamics() const { return dynamics_; }
  const WrenchFusion& fusion() const { return fusion_; }
  const PidAdmittance& admittance() const { return admittance_; }
  const TaskSpacePid& controller() const { return controller_; }
  Eigen::Index sensor_count() const { return fusion_.sensor_count(); }
  const AdmittancePipelineParams& params() const { return params_; }

 private:
  AdmittancePipelineParams params_;
  Kinematics kinematics_;
  Dynamics dynamics_;
  WrenchFusion fusion_;
  PidAdmittance admittance_;
  TaskSpacePid controller_;
};

}  // namespace exoctl
