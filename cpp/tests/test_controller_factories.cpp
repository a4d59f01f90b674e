// The factories (controller_factories.hpp) against the controllers put together by hand as the
// Python bindings did before them: the same torques for the same measurements, bit for bit, with
// each velocity estimate and with a start; and a bad setup refused naming the field.
#include <gtest/gtest.h>

#include <stdexcept>
#include <string>

#include "exoctl/controller_factories.hpp"
#include "fixtures.hpp"
#include "mjcf_model.hpp"

namespace {

using namespace exoctl;
using exoctl::testing::lexos_gains;

constexpr Eigen::Index kSteps = 40;

SlidingModeSetup lexos_setup() {
  SlidingModeSetup s;
  s.law = lexos_gains(4);
  s.actuated = {0, 1, 2, 3};
  s.plane_normal = Eigen::Vector3d(0, 0.6, 0.8);
  s.plane_offset = 0.1;
  s.q_desired = Eigen::MatrixXd::Constant(4, kSteps, 0.2);
  s.dq_desired = Eigen::MatrixXd::Zero(4, kSteps);
  s.lambda_desired = Eigen::VectorXd::Constant(kSteps, 2.5);
  return s;
}

// The controller as the bindings assembled it from the same setup, each piece by hand.
SlidingModeController by_hand(const pinocchio::Model& model, const SlidingModeSetup& s) {
  std::optional<VelocityObserver> observer;
  if (s.velocity_estimate == "model-observer") {
    observer.emplace(with_inertia_error(model, s.model_mass_scale, s.model_com_shift),
                     VelocityObserverParams{s.law.dt, s.velocity_observer_hz, s.sensor_frame});
  }
  std::optional<LevantDifferentiator> levant;
  if (s.velocity_estimate == "differentiator") {
    levant.emplace(model.nv, LevantDifferentiatorParams{s.law.dt, s.differentiator.order,
                                                        s.differentiator.lipschitz});
  }
  std::optional<SlidingModeController::Start> start;
  if (s.start_q_desired.size() > 0) {
    SlidingModeParams p = s.law;
    p.force_control = false;
    p.use_time_base_generator = false;
    start.emplace(SlidingModeController::Start{SlidingModeForcePosition(4, p), s.start_q_desired,
                                               s.start_dq_desired, s.start_average_steps});
  }
  return SlidingModeController(SlidingModeForcePosition(4, s.law),
                               Kinematics(model, {{s.task_frame}, {s.sensor_frame}}), s.actuated,
                               s.sensor, PlaneConstraint{s.plane_normal, s.plane_offset},
                               {s.q_desired, s.dq_desired, s.lambda_desired, s.engage_torque},
                               std::move(observer), std::move(levant), std::move(start));
}

// Both controllers over the same measurements: q moving, a force on the handle.
void expect_same_torques(const SlidingModeSetup& setup) {
  const pinocchio::Model model = load_mjcf_model(kLExos);
  SlidingModeController built = make_sliding_mode_controller(model, setup);
  SlidingModeController hand = by_hand(model, setup);
  Measurement m(model.nq, 1, 4);
  built.reset(m);
  hand.reset(m);
  Eigen::VectorXd a(4), b(4);
  double largest = 0;
  for (Eigen::Index k = 0; k < kSteps; ++k) {
    m.time = static_cast<double>(k) * setup.law.dt;
    m.q.setConstant(0.01 * static_cast<double>(k));
    m.dq.setConstant(0.1);
    m.force.col(0) << 0.5, 1.0, 2.0 + 0.01 * static_cast<double>(k);
    m.tau_applied.setConstant(1.0);
    built.compute(m, a);
    hand.compute(m, b);
    EXPECT_EQ(a, b) << "step " << k;
    largest = std::max(largest, a.cwiseAbs().maxCoeff());
  }
  EXPECT_GT(largest, 0.1);  // the law acts: the comparison is not of zeros
}

TEST(ControllerFactories, TheMeasuredVelocityControllerIsTheOneBuiltByHand) {
  expect_same_torques(lexos_setup());
}

TEST(ControllerFactories, TheDifferentiatorRunsAtTheLawsPeriodWhateverItsOwnSays) {
  SlidingModeSetup s = lexos_setup();
  s.velocity_estimate = "differentiator";
  s.differentiator.dt = 1.0;  // the law's period is the one
  s.differentiator.lipschitz = 3.0;
  expect_same_torques(s);
}

TEST(ControllerFactories, TheObserverAndAStartAreTheOnesBuiltByHand) {
  SlidingModeSetup s = lexos_setup();
  s.velocity_estimate = "model-observer";
  s.model_mass_scale = 1.2;
  s.start_q_desired = Eigen::MatrixXd::Constant(4, 10, 0.1);
  s.start_dq_desired = Eigen::MatrixXd::Zero(4, 10);
  s.start_average_steps = 5;
  expect_same_torques(s);
}

TEST(ControllerFactories, AnUnknownVelocityEstimateIsRefusedByName) {
  SlidingModeSetup s = lexos_setup();
  s.velocity_estimate = "observer";
  try {
    make_sliding_mode_controller(load_mjcf_model(kLExos), s);
    FAIL() << "accepted";
  } catch (const std::invalid_argument& e) {
    EXPECT_STREQ(e.what(),
                 "velocity_estimate must be encoder-filter, differentiator or model-observer, got "
                 "'observer'");
  }
}

}  // namespace
