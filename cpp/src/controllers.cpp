#include "exoctl/controllers.hpp"

#include <algorithm>
#include <cmath>

#include "exoctl/params.hpp"

namespace exoctl {

PipelineController::PipelineController(TaskSpacePipeline pipeline)
    : pipeline_(std::move(pipeline)), state_(pipeline_), output_(pipeline_) {}

void PipelineController::reset(const Measurement& measurement) {
  pipeline_.reset(measurement.q, state_);
  if (target_) pipeline_.set_target(target_->first, target_->second, state_);
}

void PipelineController::set_target(const Eigen::Vector3d& position,
                                    const Eigen::Matrix3d& rotation) {
  target_ = std::make_pair(position, rotation);
}

void PipelineController::compute(const Measurement& measurement,
                                 Eigen::Ref<Eigen::VectorXd> tau) noexcept {
  pipeline_.update(measurement.q, measurement.dq, measurement.force, measurement.torque, state_,
                   output_);
  tau = output_.tau;
}

namespace {

// A writer copying `source` (its size fixed before the loop) into the row.
template <typename Vector>
LogLayout::Writer copy_of(const Vector& source) {
  return [&source](double* out) { Eigen::Map<Eigen::VectorXd>(out, source.size()) = source; };
}

LogLayout::Writer value_of(const double& source) {
  return [&source](double* out) { *out = source; };
}

LogLayout::Writer flag_of(const bool& source) {
  return [&source](double* out) { *out = source ? 1.0 : 0.0; };
}

}  // namespace

void PipelineController::declare_channels(LogLayout& layout, const std::string& prefix) const {
  const int n = static_cast<int>(pipeline_.controller().coordinates());
  layout.add(prefix + "wrench_base", 6, "N, N m", "", copy_of(output_.wrench_base));
  layout.add(prefix + "x_desired", 6, "m, rad", "", copy_of(output_.reference.x_desired));
  layout.add(prefix + "task_error", n, "m, rad", "", copy_of(output_.controller.error));
  layout.add(prefix + "integral", n, "N, N m", "", copy_of(state_.controller.integral));
  layout.add(prefix + "manipulability", 1, "", "",
             value_of(output_.controller.augmentation.manipulability));
  layout.add(prefix + "fault", 1, "", "", flag_of(output_.fault));
  layout.add(prefix + "saturated", 1, "", "", flag_of(output_.controller.flags.saturated));
}

SlidingModeController::SlidingModeController(SlidingModeForcePosition controller,
                                             Kinematics kinematics, std::vector<int> actuated,
                                             int sensor, PlaneConstraint plane, Reference reference,
                                             std::optional<VelocityObserver> observer,
                                             std::optional<LevantDifferentiator> differentiator,
                                             std::optional<Start> start)
    : controller_(std::move(controller)),
      kinematics_(std::move(kinematics)),
      kinematics_state_(kinematics_),
      actuated_(std::move(actuated)),
      sensor_(sensor),
      plane_(plane),
      reference_(std::move(reference)),
      observer_(std::move(observer)),
      differentiator_(std::move(differentiator)),
      state_(controller_.joints()),
      output_(controller_.joints()),
      input_(controller_.joints()),
      position_jacobian_(Eigen::MatrixXd::Zero(3, controller_.joints())),
      engage_command_(Eigen::VectorXd::Zero(controller_.joints())),
      start_(std::move(start)),
      start_state_(controller_.joints()),
      measured_torque_sum_(Eigen::VectorXd::Zero(controller_.joints())) {
  const auto n = controller_.joints();
  params::require(static_cast<Eigen::Index>(actuated_.size()) == n,
                  "actuated must list " + std::to_string(n) + " joints, got " +
                      std::to_string(actuated_.size()));
  params::require(reference_.q_desired.rows() == n && reference_.dq_desired.rows() == n &&
                      reference_.q_desired.cols() > 0 &&
                      reference_.dq_desired.cols() == reference_.q_desired.cols(),
                  "q_desired and dq_desired must be (actuated joints, steps)");
  params::require(reference_.engage_torque.size() == 0 || reference_.engage_torque.size() == n,
                  "engage_torque must be empty or list " + std::to_string(n) + " joints");
  params::require(
      kinematics_.frame_names().size() == 2 && kinematics_.jacobian_count() == 1,
      "kinematics must have the task frame (with Jacobian) and the sensor frame (pose)");
  if (start_) {
    params::require(start_->controller.joints() == n &&
                        !start_->controller.params().force_control &&
                        start_->controller.params().dt == controller_.params().dt,
                    "the start's controller must be position-only, with " + std::to_string(n) +
                        " joints and dt " + params::number(controller_.params().dt) + " s");
    params::require(start_->q_desired.rows() == n && start_->dq_desired.rows() == n &&
                        start_->q_desired.cols() > 0 &&
                        start_->dq_desired.cols() == start_->q_desired.cols(),
                    "the start's q_desired and dq_desired must be (actuated joints, steps)");
    params::require(start_->average_steps >= 1 && start_->average_steps <= start_->q_desired.cols(),
                    "the start's average_steps must be in [1, " +
                        std::to_string(start_->q_desired.cols()) + "], got " +
                        std::to_string(start_->average_steps));
    params::require(reference_.engage_torque.size() == 0,
                    "engage_torque must be empty with a start: the start measures the hold");
  }
  if (observer_) {
    params::require(observer_->model().nv == kinematics_.model().nv,
                    "the velocity observer's model must have the kinematics' " +
                        std::to_string(kinematics_.model().nv) + " joints, got " +
                        std::to_string(observer_->model().nv));
    params::require(observer_->params().dt == controller_.params().dt,
                    "the velocity observer's dt must be the controller's " +
                        params::number(controller_.params().dt) + " s, got " +
                        params::number(observer_->params().dt));
    observer_state_.emplace(*observer_);
    observer_torque_ = Eigen::VectorXd::Zero(observer_->model().nv);
  }
  if (differentiator_) {
    params::require(!observer_,
                    "one velocity estimate: a velocity observer or a differentiator, not both");
    params::require(differentiator_->signals() == kinematics_.model().nv,
                    "the differentiator must take the kinematics' " +
                        std::to_string(kinematics_.model().nv) + " joints, got " +
                        std::to_string(differentiator_->signals()));
    params::require(differentiator_->params().dt == controller_.params().dt,
                    "the differentiator's dt must be the controller's " +
                        params::number(controller_.params().dt) + " s, got " +
                        params::number(differentiator_->params().dt));
    differentiator_state_.emplace(*differentiator_);
  }
}

void SlidingModeController::reset(const Measurement& measurement) {
  controller_.reset(state_);
  if (start_) {
    params::require(measurement.tau_applied.size() == controller_.joints(),
                    "the start needs the applied torque of the " +
                        std::to_string(controller_.joints()) +
                        " actuated joints, the measurement has " +
                        std::to_string(measurement.tau_applied.size()));
    start_->controller.reset(start_state_);
  }
  measured_torque_sum_.setZero();
  if (observer_) {
    params::require(measurement.tau_applied.size() == controller_.joints(),
                    "the velocity observer needs the applied torque of the " +
                        std::to_string(controller_.joints()) +
                        " actuated joints, the measurement has " +
                        std::to_string(measurement.tau_applied.size()));
    observer_->reset(measurement.q, *observer_state_);
    force_previous_ = measurement.force.col(sensor_);
  }
  if (differentiator_) differentiator_->reset(measurement.q, *differentiator_state_);
  observed_time_ = measurement.time;
  reading_taken_ = false;
  step_ = 0;
  start_time_ = measurement.time;
}

void SlidingModeController::compute(const Measurement& measurement,
                                    Eigen::Ref<Eigen::VectorXd> tau) noexcept {
  const Eigen::Index n = controller_.joints();
  const auto start_steps = static_cast<std::size_t>(start_ ? start_->q_desired.cols() : 0);
  const bool starting = step_ < start_steps;
  const Eigen::Index column =
      std::min<Eigen::Index>(static_cast<Eigen::Index>(step_ - (starting ? 0 : start_steps)),
                             reference_.q_desired.cols() - 1);
  kinematics_.update(measurement.q, kinematics_state_);
  // A cycle without a new state (the device runner holds the last measurement) gives the
  // estimators nothing new: they hold their estimate rather than take the same reading again as
  // if it came a period later. A non-finite time counts as new (counted on from the last good one).
  const bool new_reading =
      !reading_taken_ || !(measurement.time - observed_time_ < 0.5 * controller_.params().dt);
  reading_taken_ = true;
  if (observer_ && new_reading) {
    // Over the periods since the last reading (more than one when commands were lost): the
    // torque the drives applied (the supervisor's, when it acts) and the force read at their
    // start; then the new encoder reading.
    const double periods = std::round((measurement.time - observed_time_) / observer_->params().dt);
    for (Eigen::Index j = 0; j < n; ++j)
      observer_torque_[actuated_[static_cast<std::size_t>(j)]] = measurement.tau_applied[j];
    for (int i = 0; i < std::min(periods, 1000.0); ++i)
      observer_->predict(observer_torque_, force_previous_, *observer_state_);
    observer_->correct(measurement.q, *observer_state_);
    force_previous_ = measurement.force.col(sensor_);
    if (std::isfinite(measurement.time))
      observed_time_ = measurement.time;  // else count on from the last good one
  }
  if (differentiator_ && new_reading) {
    // Predicted over the periods without a reading (lost commands), then the new one.
    const double periods =
        std::round((measurement.time - observed_time_) / differentiator_->params().dt);
    for (int i = 1; i < std::min(periods, 1000.0); ++i)
      differentiator_->predict(*differentiator_state_);
    differentiator_->update(measurement.q, *differentiator_state_);
    if (std::isfinite(measurement.time)) observed_time_ = measurement.time;
  }
  const Eigen::Ref<const Eigen::VectorXd> dq =
      observer_         ? Eigen::Ref<const Eigen::VectorXd>(observer_state_->v)
      : differentiator_ ? differentiator_->derivative(1, *differentiator_state_)
                        : Eigen::Ref<const Eigen::VectorXd>(measurement.dq);
  for (Eigen::Index j = 0; j < n; ++j) {
    const int joint = actuated_[static_cast<std::size_t>(j)];
    input_.q[j] = measurement.q[joint];
    input_.dq[j] = dq[joint];
    position_jacobian_.col(j) = kinematics_state_.jacobian_base[0].block<3, 1>(0, joint);
  }
  input_.time = measurement.time - start_time_;
  plane_.jacobian(position_jacobian_, input_.constraint_jacobian);
  const Eigen::Vector3d force_base =
      kinematics_state_.rotation_base[1] * measurement.force.col(sensor_);
  input_.lambda = plane_.normal.dot(force_base);
  if (starting) {
    input_.q_desired = start_->q_desired.col(static_cast<Eigen::Index>(step_));
    input_.dq_desired = start_->dq_desired.col(static_cast<Eigen::Index>(step_));
    input_.lambda_desired = 0.0;
    // The hold the start ends in, as the drives report it (a non-finite reading counts as 0).
    if (step_ + static_cast<std::size_t>(start_->average_steps) >= start_steps &&
        measurement.tau_applied.allFinite()) {
      measured_torque_sum_ += measurement.tau_applied;
    }
    start_->controller.update(input_, start_state_, output_);
  } else {
    input_.q_desired = reference_.q_desired.col(column);
    input_.dq_desired = reference_.dq_desired.col(column);
    input_.lambda_desired = reference_.lambda_desired.size() > 0
                                ? reference_.lambda_desired[std::min<Eigen::Index>(
                                      column, reference_.lambda_desired.size() - 1)]
                                : 0.0;
    if (step_ == start_steps && (start_ || reference_.engage_torque.size() > 0)) {
      // The hold the device was in (given, or measured over the start's end), plus pressing with
      // lambda_d(t0) along the surface normal.
      if (start_) {
        engage_command_ = measured_torque_sum_ / static_cast<double>(start_->average_steps);
      } else {
        engage_command_ = reference_.engage_torque;
      }
      if (controller_.params().force_control)
        engage_command_ -= input_.constraint_jacobian * input_.lambda_desired;
      controller_.engage(engage_command_, input_.constraint_jacobian, input_.lambda_desired,
                         state_);
    }
    controller_.update(input_, state_, output_);
  }
  tau = output_.tau;
  phi_ = plane_.value(kinematics_state_.position_base[0]);
  ++step_;
}

void SlidingModeController::declare_channels(LogLayout& layout, const std::string& prefix) const {
  const int n = static_cast<int>(controller_.joints());
  layout.add(prefix + "S_p", n, "rad/s", "", copy_of(output_.S_p));
  layout.add(prefix + "S_qp", n, "rad/s", "", copy_of(output_.S_qp));
  layout.add(prefix + "S_vp", n, "rad/s", "", copy_of(output_.S_vp));
  layout.add(prefix + "S_r", n, "rad/s", "", copy_of(output_.S_r));
  layout.add(prefix + "q_desired", n, "rad", "", copy_of(input_.q_desired));
  layout.add(prefix + "dq", n, "rad/s", "", copy_of(input_.dq));
  layout.add(prefix + "S_F", 1, "N s", "", value_of(output_.S_F));
  layout.add(prefix + "S_qF", 1, "N s", "", value_of(output_.S_qF));
  layout.add(prefix + "S_vF", 1, "N s", "", value_of(output_.S_vF));
  layout.add(prefix + "lambda", 1, "N", "", value_of(input_.lambda));
  layout.add(prefix + "lambda_desired", 1, "N", "", value_of(input_.lambda_desired));
  layout.add(prefix + "phi", 1, "m", "", value_of(phi_));
  layout.add(prefix + "fault", 1, "", "", flag_of(output_.flags.fault));
  layout.add(prefix + "saturated", 1, "", "", flag_of(output_.flags.saturated));
}

}  // namespace exoctl
