#pragma once
// Parameters shared by several test files: the exo-UL7 task-space pipeline and the L-Exos
// sliding-mode gains of the seeds' scenarios, unbounded reference limits, and NaN and infinity.
#include <Eigen/Core>
#include <limits>

#include "exoctl/admittance.hpp"
#include "exoctl/pipeline.hpp"
#include "exoctl/sliding_mode.hpp"

namespace exoctl::testing {

constexpr double kUnbounded = std::numeric_limits<double>::infinity();
// Bad inputs.
constexpr double kInf = std::numeric_limits<double>::infinity();
constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

inline exoctl::ReferenceBounds no_bounds(Eigen::Index n) {
  return {Eigen::VectorXd::Zero(n), Eigen::VectorXd::Constant(n, kUnbounded),
          Eigen::VectorXd::Constant(n, -kUnbounded), Eigen::VectorXd::Constant(n, kUnbounded)};
}

inline exoctl::SlidingModeParams lexos_gains(Eigen::Index n) {
  exoctl::SlidingModeParams p;
  p.dt = 3e-4;
  p.Kd = Eigen::VectorXd::Constant(n, 10);
  p.alpha1 = Eigen::VectorXd::Constant(n, 25);
  p.gamma1 = Eigen::VectorXd::Constant(n, 0.5);
  p.alpha2 = 4;
  p.gamma2 = 0.01;
  p.rho_position = p.rho_force = 200;
  p.eta = 3.1;
  p.beta = 0.8;
  p.mu = 10;
  p.torque_limit = Eigen::VectorXd::Constant(n, 30);
  return p;
}

inline exoctl::TaskSpacePipelineParams exo_pipeline_params(bool gravity) {
  exoctl::TaskSpacePipelineParams p;
  p.sensor_frames = {"upper_arm_sensor", "forearm_sensor", "handle_sensor"};
  p.fusion = {Eigen::Vector3d::Ones(), Eigen::Vector3d::Ones(), {true, true, false}};
  p.admittance = {1e-3,
                  Eigen::VectorXd::Constant(6, 0.01),
                  Eigen::VectorXd::Constant(6, 0.001),
                  Eigen::VectorXd::Constant(6, 1e-4),
                  20,
                  no_bounds(6)};
  p.controller.dt = 1e-3;  // the admittance's
  p.controller.Kp = Eigen::VectorXd::Constant(7, 500);
  p.controller.Ki = Eigen::VectorXd::Constant(7, 10);
  p.controller.Kd = Eigen::VectorXd::Constant(7, 20);
  p.controller.integral_limit = Eigen::VectorXd::Constant(7, kUnbounded);
  p.controller.torque_limit = Eigen::VectorXd::Constant(7, 40);
  p.controller.gravity_compensation = gravity;
  p.controller.augmentation.b = Eigen::VectorXd::Unit(7, 6);
  return p;
}

}  // namespace exoctl::testing
