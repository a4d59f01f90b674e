#pragma once
// The loop contract: what the simulation and the device runner share, with nothing of MuJoCo.
//
//   Measurement (q, dq, per-sensor force and torque, applied torque)
//     -> Controller::compute            tau_controller, per actuated joint, N m
//     -> SafetySupervisor::update       inputs from the robot's own model at the measured q:
//                                       g(q) (Dynamics) and each sensor frame's Jacobian in its
//                                       own axes, J_i = [R_i^T J_v; R_i^T J_w] (Kinematics)
//     -> tau_command to the drives, N m
//
// One cycle is SupervisedStep::update(). The simulation calls its two halves, command() and
// supervise(), so that its injected command-path faults (a lost command, a saturated drive) act
// between them; a device cycle is exactly command() then supervise(). Both are noexcept and
// allocation-free. Without a supervisor tau_command is the controller's torque.
//
// The step declares its log channels once (q_measured, dq_measured, tau_command, controller/*,
// supervisor/*), and each writer copies what the last cycle used.

#include <Eigen/Core>
#include <cmath>
#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include "exoctl/dynamics.hpp"
#include "exoctl/kinematics.hpp"
#include "exoctl/log_layout.hpp"
#include "exoctl/safety.hpp"

namespace exoctl {

/// What a controller sees: measured, delayed, quantized (by the device or the simulated one).
struct Measurement {
  Measurement() = default;
  /// Zeros sized for `joints` joints, `sensors` force sensors and `actuators` drives.
  Measurement(Eigen::Index joints, Eigen::Index sensors, Eigen::Index actuators);
  double time = 0;                 ///< the sample's time stamp, s
  Eigen::VectorXd q, dq;           ///< robot joints, rad, rad/s
  Eigen::Matrix3Xd force, torque;  ///< per sensor, sensor frame, N and N m
  Eigen::VectorXd tau_applied;  ///< per actuator, N m: what the drives applied over the last period
};

/// Two control periods are one when they differ by less than half a nanosecond: the device
/// protocol carries the period in whole nanoseconds (protocol.hpp's Description::period_ns).
inline bool same_period(double a, double b) noexcept { return std::abs(a - b) < 0.5e-9; }

class Controller {
 public:
  virtual ~Controller() = default;
  /// The control period the controller was built for, s (its integrators' and filters' dt): a
  /// loop of another period refuses it (SupervisedStep::check).
  virtual double period() const noexcept = 0;
  /// Before the first cycle (may allocate and throw).
  virtual void reset(const Measurement& measurement) = 0;
  /// Writes the actuated joints' torques, N m; noexcept and allocation-free.
  virtual void compute(const Measurement& measurement,
                       Eigen::Ref<Eigen::VectorXd> tau) noexcept = 0;
  /// Adds the controller's internal channels, each named `prefix` + its name; the writers read
  /// what the last compute() left.
  virtual void declare_channels(LogLayout& layout, const std::string& prefix) const = 0;
};

class SupervisedStep {
 public:
  /// A step for `joints` measured joints driving `actuated` (joint index per actuator), once every
  /// `period` s (the loop's; > 0).
  SupervisedStep(Eigen::Index joints, std::vector<int> actuated, double period);

  /// Puts `supervisor` between the controller and the drives; `robot` is the robot's model (joints
  /// in measurement order) with a frame per force sensor, named in `sensor_frames` in measurement
  /// order. Throws std::invalid_argument naming what does not match (the supervisor's dt included).
  void set_supervisor(SafetySupervisor supervisor, pinocchio::Model robot,
                      std::vector<std::string> sensor_frames);

  /// Where the loop meets the controller, before its first cycle: std::invalid_argument, one line
  /// with both periods, when `controller` was built for another period than the loop's.
  void check(const Controller& controller) const;
  double period() const noexcept { return period_; }

  /// First half: the controller's torque for this measurement; counts a new command.
  void command(Controller& controller, const Measurement& measurement) noexcept;
  /// The controller's torque of the last command(), per actuator, N m (the simulation's
  /// command-path faults change it here, before supervise()).
  Eigen::VectorXd& tau_controller() noexcept { return tau_controller_; }
  /// Second half: the supervised torque for the drives. `time` is the cycle's time stamp (s) and
  /// `sensor_counter` the driver's count of new samples.
  const Eigen::VectorXd& supervise(const Measurement& measurement, double time,
                                   std::uint64_t sensor_counter) noexcept;
  /// One device cycle: command() then supervise().
  const Eigen::VectorXd& update(Controller& controller, const Measurement& measurement, double time,
                                std::uint64_t sensor_counter) noexcept;

  /// q_measured, dq_measured, tau_command, the controller's channels under controller/, and with a
  /// supervisor supervisor/level, active, yielding, tau_controller.
  void declare_channels(LogLayout& layout, const Controller& controller) const;

  const Eigen::VectorXd& tau_command() const noexcept { return tau_command_; }
  const SafetySupervisor* supervisor() const noexcept {
    return supervisor_ ? &*supervisor_ : nullptr;
  }
  /// The supervisor's state (its fault ring), nullptr without a supervisor.
  const SafetyState* safety_state() const noexcept {
    return safety_state_ ? &*safety_state_ : nullptr;
  }
  const SafetyOutput* safety_output() const noexcept {
    return safety_output_ ? &*safety_output_ : nullptr;
  }

 private:
  Eigen::Index joints_;
  std::vector<int> actuated_;
  double period_;
  Eigen::VectorXd q_measured_, dq_measured_;  // what the last supervise() saw (for the log)
  Eigen::VectorXd tau_controller_, tau_command_;
  std::uint64_t command_counter_ = 0;
  std::optional<SafetySupervisor> supervisor_;
  std::optional<SafetyInput> safety_input_;
  std::optional<SafetyState> safety_state_;
  std::optional<SafetyOutput> safety_output_;
  std::optional<Dynamics> dynamics_;
  std::optional<DynamicsState> dynamics_state_;
  std::optional<Kinematics> sensor_kinematics_;
  std::optional<KinematicsState> sensor_kinematics_state_;
};

}  // namespace exoctl
