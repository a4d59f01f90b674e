#include "exoctl/step.hpp"

#include <cstdio>
#include <string>

#include "exoctl/params.hpp"

namespace exoctl {

Measurement::Measurement(Eigen::Index joints, Eigen::Index sensors, Eigen::Index actuators)
    : q(Eigen::VectorXd::Zero(joints)),
      dq(Eigen::VectorXd::Zero(joints)),
      force(Eigen::Matrix3Xd::Zero(3, sensors)),
      torque(Eigen::Matrix3Xd::Zero(3, sensors)),
      tau_applied(Eigen::VectorXd::Zero(actuators)) {}

namespace {

// A period to the nanosecond and below (%g's six digits would print two periods 1 ns apart as one).
std::string period_text(double seconds) {
  char buffer[32];
  std::snprintf(buffer, sizeof buffer, "%.12g", seconds);
  return buffer;
}

}  // namespace

SupervisedStep::SupervisedStep(Eigen::Index joints, std::vector<int> actuated, double period)
    : joints_(joints),
      actuated_(std::move(actuated)),
      period_(period),
      q_measured_(Eigen::VectorXd::Zero(joints)),
      dq_measured_(Eigen::VectorXd::Zero(joints)),
      tau_controller_(Eigen::VectorXd::Zero(static_cast<Eigen::Index>(actuated_.size()))),
      tau_command_(Eigen::VectorXd::Zero(static_cast<Eigen::Index>(actuated_.size()))) {
  params::require(joints_ > 0, "the step needs at least one joint");
  params::require_positive("the loop's period", period_);
  for (int joint : actuated_) {
    params::require(joint >= 0 && joint < joints_, "actuated joint " + std::to_string(joint) +
                                                       " out of range [0, " +
                                                       std::to_string(joints_) + ")");
  }
}

void SupervisedStep::check(const Controller& controller) const {
  params::require(same_period(controller.period(), period_),
                  "the controller was built for a period of " + period_text(controller.period()) +
                      " s, the loop runs every " + period_text(period_) + " s");
}

void SupervisedStep::set_supervisor(SafetySupervisor supervisor, pinocchio::Model robot,
                                    std::vector<std::string> sensor_frames) {
  const auto na = static_cast<Eigen::Index>(actuated_.size());
  params::require(supervisor.joints() == joints_,
                  "the supervisor must watch the " + std::to_string(joints_) +
                      " robot joints, got " + std::to_string(supervisor.joints()));
  params::require(supervisor.actuated() == na, "the supervisor must limit the " +
                                                   std::to_string(na) + " actuators, got " +
                                                   std::to_string(supervisor.actuated()));
  params::require(supervisor.sensors() == static_cast<Eigen::Index>(sensor_frames.size()),
                  "the supervisor must watch the " + std::to_string(sensor_frames.size()) +
                      " force sensors, got " + std::to_string(supervisor.sensors()));
  for (std::size_t a = 0; a < actuated_.size(); ++a) {
    params::require(supervisor.params().actuated[a] == actuated_[a],
                    "the supervisor's actuated joints differ from the plant's");
  }
  params::require(same_period(supervisor.params().dt, period_),
                  "the supervisor was built for a period of " +
                      period_text(supervisor.params().dt) + " s, the loop runs every " +
                      period_text(period_) + " s");
  params::require(robot.nv == joints_, "the robot model must have " + std::to_string(joints_) +
                                           " dofs, got " + std::to_string(robot.nv));
  sensor_kinematics_.emplace(robot, KinematicsParams{std::move(sensor_frames)});
  sensor_kinematics_state_.emplace(*sensor_kinematics_);
  supervisor_.emplace(std::move(supervisor));
  safety_input_.emplace(*supervisor_);
  safety_state_.emplace(*supervisor_);
  safety_output_.emplace(*supervisor_);
  dynamics_.emplace(std::move(robot));
  dynamics_state_.emplace(*dynamics_);
}

void SupervisedStep::command(Controller& controller, const Measurement& measurement) noexcept {
  controller.compute(measurement, tau_controller_);
  ++command_counter_;
}

const Eigen::VectorXd& SupervisedStep::supervise(const Measurement& measurement, double time,
                                                 std::uint64_t sensor_counter) noexcept {
  q_measured_ = measurement.q;
  dq_measured_ = measurement.dq;
  tau_command_ = tau_controller_;
  if (!supervisor_) return tau_command_;
  SafetyInput& in = *safety_input_;
  in.time = time;
  in.sensor_counter = sensor_counter;
  in.command_counter = command_counter_;
  in.q = measurement.q;
  in.dq = measurement.dq;
  in.force = measurement.force;
  in.moment = measurement.torque;
  in.tau_command = tau_controller_;
  dynamics_->gravity(measurement.q, *dynamics_state_);
  for (std::size_t a = 0; a < actuated_.size(); ++a) {
    in.gravity[static_cast<Eigen::Index>(a)] = dynamics_state_->gravity[actuated_[a]];
  }
  // J_i in sensor i's axes: the base-axes Jacobian rotated by R_base_sensor^T. Only the yield
  // and the brake-failure check of a stop that yielded read it, and both need a yield gain.
  if (supervisor_->params().yield_gain > 0) {
    sensor_kinematics_->update(measurement.q, *sensor_kinematics_state_);
    for (std::size_t i = 0; i < sensor_kinematics_state_->rotation_base.size(); ++i) {
      const Eigen::Matrix3d& R = sensor_kinematics_state_->rotation_base[i];
      const auto& J = sensor_kinematics_state_->jacobian_base[i];
      const auto r = static_cast<Eigen::Index>(6 * i);
      in.sensor_jacobian.middleRows<3>(r).noalias() = R.transpose() * J.topRows<3>();
      in.sensor_jacobian.middleRows<3>(r + 3).noalias() = R.transpose() * J.bottomRows<3>();
    }
  }
  supervisor_->update(in, *safety_state_, *safety_output_);
  tau_command_ = safety_output_->tau;
  return tau_command_;
}

const Eigen::VectorXd& SupervisedStep::update(Controller& controller,
                                              const Measurement& measurement, double time,
                                              std::uint64_t sensor_counter) noexcept {
  command(controller, measurement);
  return supervise(measurement, time, sensor_counter);
}

void SupervisedStep::declare_channels(LogLayout& layout, const Controller& controller) const {
  const int nr = static_cast<int>(joints_), na = static_cast<int>(actuated_.size());
  auto vector = [](const Eigen::VectorXd& source) {
    return [&source](double* out) { Eigen::Map<Eigen::VectorXd>(out, source.size()) = source; };
  };
  layout.add("q_measured", nr, "rad", "joint", vector(q_measured_));
  layout.add("dq_measured", nr, "rad/s", "joint", vector(dq_measured_));
  layout.add("tau_command", na, "N m", "actuated joint", vector(tau_command_));
  controller.declare_channels(layout, "controller/");
  if (!supervisor_) return;
  const SafetyOutput& out = *safety_output_;
  layout.add("supervisor/level", 1, "0 running, 1 degraded, 2 safe stop, 3 emergency stop", "",
             [&out](double* v) { *v = static_cast<double>(out.level); });
  layout.add("supervisor/active", 1, "bit mask of FaultKind", "",
             [&out](double* v) { *v = out.active; });
  layout.add("supervisor/yielding", 1, "1 while the safe stop yields", "",
             [&out](double* v) { *v = out.yielding ? 1.0 : 0.0; });
  layout.add("supervisor/oscillation_hold", 1, "1 while the safe stop holds against an oscillation",
             "", [&out](double* v) { *v = out.oscillation_hold ? 1.0 : 0.0; });
  layout.add("supervisor/tau_controller", na, "N m", "actuated joint", vector(tau_controller_));
}

}  // namespace exoctl
