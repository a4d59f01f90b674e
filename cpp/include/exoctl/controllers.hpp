#pragma once
// The seed pipelines as Controllers of the loop contract (step.hpp). They see only the
// Measurement (what a device gives them) and keep their own state; the simulation and the device
// runner drive the same objects.

#include <Eigen/Core>
#include <optional>
#include <string>
#include <utility>
#include <vector>

#include "exoctl/kinematics.hpp"
#include "exoctl/levant_differentiator.hpp"
#include "exoctl/pipeline.hpp"
#include "exoctl/sliding_mode.hpp"
#include "exoctl/step.hpp"
#include "exoctl/velocity_observer.hpp"

namespace exoctl {

/// Seed 000: TaskSpacePipeline (fusion -> admittance / impedance filter / fixed -> task PID).
class PipelineController final : public Controller {
 public:
  explicit PipelineController(TaskSpacePipeline pipeline);
  double period() const noexcept override { return pipeline_.params().controller.dt; }
  void reset(const Measurement& measurement) override;
  void compute(const Measurement& measurement, Eigen::Ref<Eigen::VectorXd> tau) noexcept override;
  void declare_channels(LogLayout& layout, const std::string& prefix) const override;
  /// For a fixed reference: the pose to regulate to (applied at reset, and at once if running).
  void set_target(const Eigen::Vector3d& position, const Eigen::Matrix3d& rotation);

 private:
  TaskSpacePipeline pipeline_;
  TaskSpacePipelineState state_;
  TaskSpacePipelineOutput output_;
  std::optional<std::pair<Eigen::Vector3d, Eigen::Matrix3d>> target_;
};

/// Seed 003: SlidingModeForcePosition on the actuated joints, with the joint reference from
/// offline IK, the constraint force lambda = n . (R_s F_s) from a force sensor and
/// J_phi = n^T J_p(q) (Eq. 21) from the kinematics of the task frame. The joint velocity is one
/// of: the measurement's; a LevantDifferentiator's estimate from the encoder positions alone (no
/// dynamic model); a VelocityObserver's estimate from the encoder positions, the torque the drives
/// applied and the sensor's force (the robot's dynamic model).
/// An optional start runs before the task: the same law, position-only (Sec. VI-A), from a pose in
/// free space onto the constraint along its own reference; the task's law then engages
/// (SlidingModeForcePosition::engage) from the mean applied torque the measurements reported over
/// the start's last average_steps: a measured hold, no gravity model.
class SlidingModeController final : public Controller {
 public:
  struct Start {
    SlidingModeForcePosition
        controller;  ///< position-only (force_control false), same joints and dt
    Eigen::MatrixXd q_desired, dq_desired;  ///< actuated joints x start steps, rad, rad/s
    Eigen::Index average_steps = 1;         ///< 1 .. start steps
  };
  struct Reference {
    Eigen::MatrixXd q_desired, dq_desired;  ///< actuated joints x steps, rad, rad/s
    Eigen::VectorXd lambda_desired;         ///< per step, N (ignored without force control)
    Eigen::VectorXd engage_torque;          ///< actuated joints, N m: the torque before the first
                                    ///< step (SlidingModeForcePosition::engage); empty: none
                                    ///< (must be empty with a Start: it measures the hold)
  };
  SlidingModeController(SlidingModeForcePosition controller, Kinematics kinematics,
                        std::vector<int> actuated, int sensor, PlaneConstraint plane,
                        Reference reference,
                        std::optional<VelocityObserver> observer = std::nullopt,
                        std::optional<LevantDifferentiator> differentiator = std::nullopt,
                        std::optional<Start> start = std::nullopt);
  double period() const noexcept override { return controller_.params().dt; }
  void reset(const Measurement& measurement) override;
  void compute(const Measurement& measurement, Eigen::Ref<Eigen::VectorXd> tau) noexcept override;
  void declare_channels(LogLayout& layout, const std::string& prefix) const override;

 private:
  SlidingModeForcePosition controller_;
  Kinematics kinematics_;
  KinematicsState kinematics_state_;
  std::vector<int> actuated_;
  int sensor_;
  PlaneConstraint plane_;
  Reference reference_;
  std::optional<VelocityObserver> observer_;
  std::optional<VelocityObserverState> observer_state_;
  Eigen::VectorXd observer_torque_;
  std::optional<LevantDifferentiator> differentiator_;
  std::optional<LevantDifferentiatorState> differentiator_state_;
  Eigen::Vector3d force_previous_ = Eigen::Vector3d::Zero();
  double observed_time_ = 0;    // time of the last reading an estimator took, s
  bool reading_taken_ = false;  // the estimators took a reading since reset()
  SlidingModeState state_;
  SlidingModeOutput output_;
  SlidingModeInput input_;
  Eigen::MatrixXd position_jacobian_;
  Eigen::VectorXd engage_command_;
  std::optional<Start> start_;
  SlidingModeState start_state_;
  Eigen::VectorXd measured_torque_sum_;  // applied torque summed over the start's last
                                         // average_steps, N m s/step
  double phi_ = 0;                       // plane value at the task frame, m (logged)
  std::size_t step_ = 0;
  double start_time_ = 0;
};

}  // namespace exoctl
