#include "exoctl/pipeline.hpp"

#include <pinocchio/spatial/explog.hpp>

#include "exoctl/params.hpp"

namespace exoctl {

namespace {
KinematicsParams kinematics_params(const AdmittancePipelineParams& params) {
  return {{params.task_frame}, params.sensor_frames};
}
}  // namespace

AdmittancePipeline::AdmittancePipeline(const pinocchio::Model& model, AdmittancePipelineParams params)
    : params_(std::move(params)),
      kinematics_(model, kinematics_params(params_)),
      dynamics_(model),
      fusion_(params_.fusion),
      admittance_(params_.admittance),
      controller_(model.nv, params_.controller) {
  params::require(static_cast<Eigen::Index>(params_.sensor_frames.size()) == fusion_.sensor_count(),
                  "sensor_frames must have " + std::to_string(fusion_.sensor_count()) +
                      " entries (one per fusion weight), got " +
                      std::to_string(params_.sensor_frames.size()));
  params::require(admittance_.axes() == 6, "the admittance must have 6 axes (position and "
                                           "orientation), got " + std::to_string(admittance_.axes()));
  params::require(params_.controller.task == TaskKind::Pose, "the controller task must be pose");
  params::require(model.nq == model.nv, "the model must have only hinge or slide joints");
  params::require(params_.admittance.dt == params_.controller.dt,
                  "admittance dt and controller dt must be equal, got " +
                      params::number(params_.admittance.dt) + " and " +
                      params::number(params_.controller.dt));
}

AdmittancePipelineState::AdmittancePipelineState(const AdmittancePipeline& pipeline)
    : kinematics(pipeline.kinematics()),
      dynamics(pipeline.dynamics()),
      admittance(6),
      controller(pipeline.controller().make_state()),
      controller_input(pipeline.controller().joints()),
      sensor_rotations(Eigen::Matrix3Xd::Zero(3, 3 * pipeline.sensor_count())),
      sensor_positions(Eigen::Matrix3Xd::Zero(3, pipeline.sensor_count())) {}

AdmittancePipelineOutput::AdmittancePipelineOutput(const AdmittancePipeline& pipeline)
    : tau(Eigen::VectorXd::Zero(pipeline.controller().joints())),
      reference(6),
      controller(pipeline.controller().make_output()) {}

void AdmittancePipeline::reset(const Eigen::Ref<const Eigen::VectorXd>& q,
                               AdmittancePipelineState& state) const noexcept {
  kinematics_.update(q, state.kinematics);
  state.rotation_origin = state.kinematics.rotation_base[0];
  Eigen::Matrix<double, 6, 1> x0 = Eigen::Matrix<double, 6, 1>::Zero();
  x0.head<3>() = state.kinematics.position_base[0];
  admittance_.reset(x0, state.admittance);
  controller_.reset(state.controller);
}

void AdmittancePipeline::update(const Eigen::Ref<const Eigen::VectorXd>& q,
                                const Eigen::Ref<const Eigen::VectorXd>& dq,
                                const Eigen::Ref<const Eigen::Matrix3Xd>& force_sensor,
                                const Eigen::Ref<const Eigen::Matrix3Xd>& torque_sensor,
                                AdmittancePipelineState& state,
                                AdmittancePipelineOutput& output) const noexcept {
  const Eigen::Index n_sensors = sensor_count();
  if (q.size() != kinematics_.model().nq || dq.size() != kinematics_.model().nv ||
      force_sensor.cols() != n_sensors || torque_sensor.cols() != n_sensors || !q.allFinite()) {
    // Kinematics on a non-finite q would poison nothing but is pointless: fail safe at once.
    output.fault = true;
    output.tau.setZero();
    return;
  }
  kinematics_.update(q, state.kinematics);
  for (Eigen::Index i = 0; i < n_sensors; ++i) {
    state.sensor_rotations.middleCols<3>(3 * i) = state.kinematics.rotation_base[1 + i];
    state.sensor_positions.col(i) = state.kinematics.position_base[1 + i];
  }
  const Eigen::Vector3d reference = params_.torque_reference == TorqueReference::Base
                                        ? Eigen::Vector3d::Zero()
                                        : state.kinematics.position_base[0];
  fusion_.update(state.sensor_rotations, state.sensor_positions, force_sensor, torque_sensor,
                 reference, output.wrench_base);
  admittance_.update(output.wrench_base, state.admittance, output.reference);

  TaskSpacePidInput& in = state.controller_input;
  in.position = state.kinematics.position_base[0];
  in.rotation = state.kinematics.rotation_base[0];
  in.jacobian = state.kinematics.jacobian_base[0];
  in.dq = dq;
  in.position_desired = output.reference.x_desired.head<3>();
  in.rotation_desired =
      pinocchio::exp3(Eigen::Vector3d(output.reference.x_desired.tail<3>())) * state.rotation_origin;
  in.twist_desired = output.reference.xdot_desired;
  in.wrench = output.wrench_base;
  if (params_.controller.gravity_compensation) {
    dynamics_.gravity(q, state.dynamics);
    in.gravity = state.dynamics.gravity;
  }
  controller_.update(in, state.controller, output.controller);
  output.tau = output.controller.tau;
  output.fault = output.reference.fault || output.controller.flags.fault;
  if (output.reference.fault) output.tau.setZero();
}

}  // namespace exoctl
