#pragma once
// The papers' controllers built from their Params and a robot model, in one place: the Python
// bindings (and through them the simulation and the device runner) and a lab's own C++ program
// (examples/device_runner, from the file `exoctl controller export` writes) build them here.
//
//   make_pipeline_controller      seed 000: TaskSpacePipeline (fusion -> admittance / impedance
//                                 filter / fixed -> task PID) on the robot's model
//   make_sliding_mode_controller  seed 003: SlidingModeForcePosition with its velocity estimate
//                                 (encoder-filter | Levant's differentiator | the model-based
//                                 observer) and its engage logic (a held torque, or a position-only
//                                 start from free space whose measured hold engages the task's law)
// Construction may allocate and throws std::invalid_argument on inconsistent parameters.

#include <Eigen/Core>
#include <pinocchio/multibody/model.hpp>
#include <string>
#include <vector>

#include "exoctl/controllers.hpp"

namespace exoctl {

/// Seed 003's controller as a scenario resolves it (exoctl.scenarios.runners, run_lexos).
struct SlidingModeSetup {
  SlidingModeParams law;  ///< the task's law; the start's is the same, position-only, no TBG
  std::string task_frame = "end_effector";     ///< the frame on the plane (Eq. 21)
  std::string sensor_frame = "handle_sensor";  ///< the force sensor's frame
  std::vector<int> actuated;                   ///< joint of each actuator, in the model
  int sensor = 0;                              ///< the force sensor's index in the Measurement
  Eigen::Vector3d plane_normal = Eigen::Vector3d::UnitZ();  ///< phi = n . p - offset, unit
  double plane_offset = 0;                                  ///< m
  Eigen::MatrixXd q_desired, dq_desired;                    ///< actuated joints x steps, rad, rad/s
  Eigen::VectorXd lambda_desired;                           ///< per step, N
  Eigen::VectorXd engage_torque;  ///< actuated joints, N m held before step 0; empty: none
  /// encoder-filter (the plant's filtered encoder difference) | differentiator | model-observer
  std::string velocity_estimate = "encoder-filter";
  LevantDifferentiatorParams differentiator;  ///< for "differentiator" (its dt is law.dt)
  double velocity_observer_hz = 20;           ///< for "model-observer", > 0
  /// The model-observer's model made wrong on purpose: link masses (and rotational inertia)
  /// times model_mass_scale, centres of mass moved by model_com_shift in each link's frame, m.
  double model_mass_scale = 1;
  Eigen::Vector3d model_com_shift = Eigen::Vector3d::Zero();
  /// The start (none when empty): actuated joints x start steps, rad, rad/s; the task's law
  /// engages from the mean applied torque of its last start_average_steps (engage_torque empty).
  Eigen::MatrixXd start_q_desired, start_dq_desired;
  Eigen::Index start_average_steps = 1;
};

/// `model` with every link's mass (and rotational inertia, as for a uniform change of density)
/// scaled by mass_scale > 0 and its centre of mass moved by com_shift in the link's frame.
pinocchio::Model with_inertia_error(pinocchio::Model model, double mass_scale,
                                    const Eigen::Vector3d& com_shift);

/// g(q) (nv) of `model` made wrong as with_inertia_error: a model-based start's gravity hold, N m.
Eigen::VectorXd model_gravity(const pinocchio::Model& model, const Eigen::VectorXd& q,
                              double mass_scale, const Eigen::Vector3d& com_shift);

PipelineController make_pipeline_controller(const pinocchio::Model& robot,
                                            TaskSpacePipelineParams params);

SlidingModeController make_sliding_mode_controller(const pinocchio::Model& robot,
                                                   const SlidingModeSetup& setup);

}  // namespace exoctl
