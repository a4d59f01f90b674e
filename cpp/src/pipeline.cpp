#include "exoctl/pipeline.hpp"

#include <pinocchio/spatial/explog.hpp>

#include "exoctl/controller_factories.hpp"
#include "exoctl/params.hpp"

namespace exoctl {

namespace {
KinematicsParams kinematics_params(const TaskSpacePipelineParams& params) {
  return {{params.task_frame}, params.sensor_frames};
}
}  // namespace

TaskSpacePipeline::TaskSpacePipeline(const pinocchio::Model& model, TaskSpacePipelineParams params)
    : params_(std::move(params)),
      kinematics_(model, kinematics_params(params_)),
      dynamics_(with_inertia_error(model, params_.gravity_mass_scale, Eigen::Vector3d::Zero())),
      fusion_(params_.fusion),
      controller_(model.nv, params_.controller) {
  if (params_.reference == ReferenceKind::PidAdmittance) admittance_.emplace(params_.admittance);
  if (params_.reference == ReferenceKind::ImpedanceFilter) {
    impedance_filter_.emplace(params_.impedance_filter);
  }
  const double reference_dt =
      params_.reference == ReferenceKind::PidAdmittance     ? params_.admittance.dt
      : params_.reference == ReferenceKind::ImpedanceFilter ? params_.impedance_filter.dt
                                                            : params_.controller.dt;
  const Eigen::Index axes = params_.reference == ReferenceKind::PidAdmittance ? admittance_->axes()
                            : params_.reference == ReferenceKind::ImpedanceFilter
                                ? impedance_filter_->axes()
                                : 6;
  params::require(static_cast<Eigen::Index>(params_.sensor_frames.size()) == fusion_.sensor_count(),
                  "sensor_frames must have " + std::to_string(fusion_.sensor_count()) +
                      " entries (one per fusion weight), got " +
                      std::to_string(params_.sensor_frames.size()));
  params::require(axes == 6,
                  "the reference generator must have 6 axes (position and "
                  "orientation), got " +
                      std::to_string(axes));
  params::require(params_.controller.task == TaskKind::Pose, "the controller task must be pose");
  params::require(
      !params_.controller.force_feedthrough ||
          (params_.contact_sensor >= 0 && params_.contact_sensor < fusion_.sensor_count()),
      "force_feedthrough needs contact_sensor, the index of the end effector's sensor "
      "(0 to " +
          std::to_string(fusion_.sensor_count() - 1) + "), got " +
          std::to_string(params_.contact_sensor));
  params::require(model.nq == model.nv, "the model must have only hinge or slide joints");
  params::require(reference_dt == params_.controller.dt,
                  "reference dt and controller dt must be equal, got " +
                      params::number(reference_dt) + " and " +
                      params::number(params_.controller.dt));
}

TaskSpacePipelineState::TaskSpacePipelineState(const TaskSpacePipeline& pipeline)
    : kinematics(pipeline.kinematics()),
      dynamics(pipeline.dynamics()),
      admittance(6),
      impedance_filter(6),
      controller(pipeline.controller().make_state()),
      controller_input(pipeline.controller().joints()),
      sensor_rotations(Eigen::Matrix3Xd::Zero(3, 3 * pipeline.sensor_count())),
      sensor_positions(Eigen::Matrix3Xd::Zero(3, pipeline.sensor_count())) {}

TaskSpacePipelineOutput::TaskSpacePipelineOutput(const TaskSpacePipeline& pipeline)
    : tau(Eigen::VectorXd::Zero(pipeline.controller().joints())),
      reference(6),
      controller(pipeline.controller().make_output()) {}

void TaskSpacePipeline::reset(const Eigen::Ref<const Eigen::VectorXd>& q,
                              TaskSpacePipelineState& state) const noexcept {
  kinematics_.update(q, state.kinematics);
  state.rotation_origin = state.kinematics.rotation_base[0];
  Eigen::Matrix<double, 6, 1> x0 = Eigen::Matrix<double, 6, 1>::Zero();
  x0.head<3>() = state.kinematics.position_base[0];
  if (admittance_) admittance_->reset(x0, state.admittance);
  if (impedance_filter_) impedance_filter_->reset(x0, state.impedance_filter);
  state.fixed_reference = x0;
  controller_.reset(state.controller);
}

void TaskSpacePipeline::set_target(const Eigen::Vector3d& position_desired,
                                   const Eigen::Matrix3d& rotation_desired,
                                   TaskSpacePipelineState& state) const noexcept {
  state.fixed_reference.head<3>() = position_desired;
  state.fixed_reference.tail<3>() =
      pinocchio::log3(Eigen::Matrix3d(rotation_desired * state.rotation_origin.transpose()));
}

void TaskSpacePipeline::update(const Eigen::Ref<const Eigen::VectorXd>& q,
                               const Eigen::Ref<const Eigen::VectorXd>& dq,
                               const Eigen::Ref<const Eigen::Matrix3Xd>& force_sensor,
                               const Eigen::Ref<const Eigen::Matrix3Xd>& torque_sensor,
                               TaskSpacePipelineState& state,
                               TaskSpacePipelineOutput& output) const noexcept {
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
  switch (params_.reference) {
    case ReferenceKind::PidAdmittance:
      admittance_->update(output.wrench_base, state.admittance, output.reference);
      break;
    case ReferenceKind::ImpedanceFilter:
      impedance_filter_->update(output.wrench_base, state.impedance_filter, output.reference);
      break;
    case ReferenceKind::Fixed:
      output.reference.fault = !output.wrench_base.allFinite();
      output.reference.at_bound = false;
      output.reference.x_desired = state.fixed_reference;
      output.reference.xdot_desired.setZero();
      break;
  }

  TaskSpacePidInput& in = state.controller_input;
  in.position = state.kinematics.position_base[0];
  in.rotation = state.kinematics.rotation_base[0];
  in.jacobian = state.kinematics.jacobian_base[0];
  in.dq = dq;
  in.position_desired = output.reference.x_desired.head<3>();
  in.rotation_desired = pinocchio::exp3(Eigen::Vector3d(output.reference.x_desired.tail<3>())) *
                        state.rotation_origin;
  in.twist_desired = output.reference.xdot_desired;
  if (params_.controller.force_feedthrough) {
    // Eq. (17)'s f is Eq. (2)'s, the end effector's contact wrench (about the task frame); the
    // cuffs' forces act on their own links, which J_1^T does not map them to.
    const Eigen::Index c = params_.contact_sensor;
    const Eigen::Matrix3d& rotation = state.kinematics.rotation_base[1 + c];
    const Eigen::Vector3d force = rotation * force_sensor.col(c);
    in.wrench.head<3>() = force;
    in.wrench.tail<3>() =
        rotation * torque_sensor.col(c) +
        (state.kinematics.position_base[1 + c] - state.kinematics.position_base[0]).cross(force);
  }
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
