// The loop contract: the log layout's declarations, the supervised step's inputs from the robot's
// own model (checked against pinocchio directly), and an allocation-free cycle with the seed-003
// controller on the L-Exos.
#include <gtest/gtest.h>

#include <array>
#include <optional>
#include <pinocchio/algorithm/frames.hpp>
#include <pinocchio/algorithm/jacobian.hpp>
#include <pinocchio/algorithm/rnea.hpp>
#include <stdexcept>
#include <string>
#include <utility>

#include "exoctl/controllers.hpp"
#include "exoctl/kinematics.hpp"
#include "exoctl/log_layout.hpp"
#include "exoctl/params.hpp"
#include "exoctl/pinocchio_ref.hpp"
#include "exoctl/step.hpp"
#include "fixtures.hpp"
#include "mjcf_model.hpp"
#include "no_malloc.hpp"

namespace {

using exoctl::kExoUl7;
using exoctl::kLExos;
using exoctl::testing::NoMallocScope;

void expect_layout_refused(exoctl::LogLayout& layout, const std::string& name, int width,
                           bool writer, const std::string& message) {
  try {
    layout.add(name, width, "", "",
               writer ? exoctl::LogLayout::Writer([](double*) {}) : exoctl::LogLayout::Writer());
    FAIL() << "accepted " << name;
  } catch (const std::invalid_argument& e) {
    EXPECT_EQ(std::string(e.what()), message);
  }
}

TEST(LogLayout, OffsetsFollowTheDeclarationsAndWritersFillTheirColumns) {
  exoctl::LogLayout layout;
  layout.add("a", 1, "s", "", [](double* v) { v[0] = 1.5; });
  layout.add("b", 3, "m", "base", [](double* v) { v[0] = 2, v[1] = 3, v[2] = 4; });
  layout.add("c", 2, "N", "sensor", [](double* v) { v[0] = -1, v[1] = -2; });
  ASSERT_EQ(layout.channels().size(), 3u);
  EXPECT_EQ(layout.width(), 6);
  EXPECT_EQ(layout.channels()[1].offset, 1);
  EXPECT_EQ(layout.channels()[2].offset, 4);
  EXPECT_EQ(layout.channels()[1].frame, "base");
  double row[6] = {0, 0, 0, 0, 0, 0};
  layout.write(row);
  const double expected[6] = {1.5, 2, 3, 4, -1, -2};
  for (int i = 0; i < 6; ++i) EXPECT_EQ(row[i], expected[i]) << i;
  expect_layout_refused(layout, "b", 1, true, "log channel b is declared twice");
  expect_layout_refused(layout, "", 1, true, "a log channel needs a name");
  expect_layout_refused(layout, "d", 0, true, "log channel d: width must be >= 1, got 0");
  expect_layout_refused(layout, "d", 1, false, "log channel d needs a writer");
  layout.add("d", 1, "", "", [](double* v) { *v = 0; });  // width 1 is the smallest accepted
  EXPECT_EQ(layout.width(), 7);
}

// A controller with a fixed torque and one internal channel.
constexpr double kStepPeriod = 1.0 / 1024;  // lexos_safety()'s dt: exact time stamps

class FixedTorque final : public exoctl::Controller {
 public:
  explicit FixedTorque(Eigen::VectorXd tau, double period = kStepPeriod)
      : tau_(std::move(tau)), period_(period) {}
  double period() const noexcept override { return period_; }
  void reset(const exoctl::Measurement&) override { calls_ = 0; }
  void compute(const exoctl::Measurement&, Eigen::Ref<Eigen::VectorXd> tau) noexcept override {
    tau = tau_;
    ++calls_;
  }
  void declare_channels(exoctl::LogLayout& layout, const std::string& prefix) const override {
    layout.add(prefix + "calls", 1, "", "", [this](double* v) { *v = calls_; });
  }

 private:
  Eigen::VectorXd tau_;
  double period_;
  double calls_ = 0;
};

// L-Exos: 5 joints, the first 4 driven, one 3-axis sensor at the handle.
exoctl::SafetyParams lexos_safety() {
  exoctl::SafetyParams p;
  p.dt = 1.0 / 1024;
  p.actuated = {0, 1, 2, 3};
  p.torque_limit = Eigen::VectorXd::Constant(4, 100);
  p.torque_rate_limit = Eigen::VectorXd::Constant(4, INFINITY);
  p.velocity_limit = Eigen::VectorXd::Constant(5, 5);
  p.joint_lower = Eigen::VectorXd::Constant(5, -1.5);
  p.joint_upper = Eigen::VectorXd::Constant(5, 1.5);
  p.joint_lower[3] = 0;
  p.joint_upper[3] = 2.2;
  p.robot_lower = p.joint_lower.array() - 0.05;
  p.robot_upper = p.joint_upper.array() + 0.05;
  p.force_limit = Eigen::VectorXd::Constant(1, 30);
  p.moment_limit = Eigen::VectorXd::Constant(1, INFINITY);
  p.full_scale = Eigen::MatrixXd::Constant(6, 1, 200);
  p.force_jump = INFINITY;
  p.hold_damping = Eigen::VectorXd::Constant(4, 2);
  p.yield_gain = 0.5;
  return p;
}

exoctl::Measurement lexos_measurement() {
  exoctl::Measurement m(5, 1, 4);
  m.q << 0.1, -0.2, 0.3, 1.0, 0.2;
  m.force.col(0) << 3, -2, 5;
  return m;
}

TEST(SupervisedStep, WithoutSupervisorTheCommandIsTheControllersTorque) {
  exoctl::SupervisedStep step(5, {0, 1, 2, 3}, kStepPeriod);
  FixedTorque controller(Eigen::Vector4d(1, -2, 3, -4));
  exoctl::Measurement m = lexos_measurement();
  exoctl::LogLayout layout;
  step.declare_channels(layout, controller);
  ASSERT_EQ(layout.width(), 5 + 5 + 4 + 1);
  EXPECT_EQ(layout.channels()[3].name, "controller/calls");
  std::vector<double> row(static_cast<std::size_t>(layout.width()));
  step.update(controller, m, 0, 1);
  layout.write(row.data());
  EXPECT_EQ(step.tau_command(), Eigen::Vector4d(1, -2, 3, -4));
  EXPECT_EQ(Eigen::Map<Eigen::VectorXd>(row.data(), 5), m.q);
  EXPECT_EQ(Eigen::Map<Eigen::VectorXd>(row.data() + 10, 4), Eigen::Vector4d(1, -2, 3, -4));
  EXPECT_EQ(row[14], 1.0);
}

// The loop meets the controller in check(): the same period passes, any other is refused, one
// line naming both; the supervisor's dt likewise. Equal means within half a nanosecond (the
// device protocol's whole nanoseconds).
TEST(SupervisedStep, RefusesAControllerOrSupervisorBuiltForAnotherPeriod) {
  exoctl::SupervisedStep step(5, {0, 1, 2, 3}, 1e-3);
  EXPECT_NO_THROW(step.check(FixedTorque(Eigen::Vector4d::Zero(), 1e-3)));
  EXPECT_NO_THROW(step.check(FixedTorque(Eigen::Vector4d::Zero(), 1e-3 + 0.49e-9)));
  const std::pair<double, const char*> others[] = {{1e-3 + 0.51e-9, "0.00100000051"},
                                                   {1e-3 - 0.51e-9, "0.00099999949"},
                                                   {5e-4, "0.0005"},
                                                   {3e-4, "0.0003"}};
  for (const auto& [other, text] : others) {
    try {
      step.check(FixedTorque(Eigen::Vector4d::Zero(), other));
      ADD_FAILURE() << "a controller of " << other << " s passed a loop of 1 ms";
    } catch (const std::invalid_argument& e) {
      EXPECT_EQ(std::string(e.what()), std::string("the controller was built for a period of ") +
                                           text + " s, the loop runs every 0.001 s");
    }
  }
  const pinocchio::Model model = exoctl::load_mjcf_model(kLExos);
  exoctl::SafetyParams safety = lexos_safety();
  safety.dt = 1e-3 + 0.51e-9;
  EXPECT_THROW(step.set_supervisor(exoctl::SafetySupervisor(safety), model, {"handle_sensor"}),
               std::invalid_argument);
  safety.dt = 1e-3;
  EXPECT_NO_THROW(step.set_supervisor(exoctl::SafetySupervisor(safety), model, {"handle_sensor"}));
  EXPECT_THROW(exoctl::SupervisedStep(5, {0, 1, 2, 3}, 0.0), std::invalid_argument);
}

// Entering the yielding safe stop on an interaction force at rest: tau = g(q) + k J^T [F; 0] on the
// driven joints, with g and the handle frame's LOCAL Jacobian computed here by pinocchio directly.
TEST(SupervisedStep, SupervisorInputsComeFromTheRobotsModel) {
  pinocchio::Model model = exoctl::load_mjcf_model(kLExos);
  exoctl::SupervisedStep step(5, {0, 1, 2, 3}, kStepPeriod);
  step.set_supervisor(exoctl::SafetySupervisor(lexos_safety()), model, {"handle_sensor"});
  FixedTorque controller(Eigen::Vector4d(1, -2, 3, -4));
  exoctl::Measurement m = lexos_measurement();
  step.update(controller, m, 1.0 / 1024, 1);
  EXPECT_EQ(step.safety_output()->level, exoctl::SafetyLevel::running);
  EXPECT_EQ(step.tau_command(), Eigen::Vector4d(1, -2, 3, -4));
  m.force.col(0) << 30, 0, 1;  // |F| just above 30 N
  step.update(controller, m, 2.0 / 1024, 2);
  ASSERT_EQ(step.safety_output()->level, exoctl::SafetyLevel::safe_stop);
  ASSERT_TRUE(step.safety_output()->yielding);

  pinocchio::Data data(model);
  const Eigen::VectorXd g = pinocchio::computeGeneralizedGravity(model, data, exoctl::as_ref(m.q));
  Eigen::Matrix<double, 6, Eigen::Dynamic> J =
      Eigen::Matrix<double, 6, Eigen::Dynamic>::Zero(6, model.nv);
  pinocchio::computeFrameJacobian(model, data, m.q, model.getFrameId("handle_sensor"),
                                  pinocchio::LOCAL, J);
  Eigen::Matrix<double, 6, 1> wrench;
  wrench << m.force.col(0), Eigen::Vector3d::Zero();
  const Eigen::VectorXd expected = (g + 0.5 * J.transpose() * wrench).head(4);
  EXPECT_LT((step.tau_command() - expected).norm(), 1e-12) << step.tau_command().transpose();
  // The sign matters: the feed-through pushes the way the patient pushes.
  EXPECT_GT((step.tau_command() - g.head(4)).dot((J.transpose() * wrench).head(4)), 0);
}

TEST(SupervisedStep, SeedThreeCycleDoesNotAllocate) {
  pinocchio::Model model = exoctl::load_mjcf_model(kLExos);
  const exoctl::SlidingModeParams gains = exoctl::testing::lexos_gains(4);
  exoctl::SlidingModeController::Reference reference{
      Eigen::MatrixXd::Constant(4, 20, 0.3), Eigen::MatrixXd::Zero(4, 20),
      Eigen::VectorXd::Constant(20, 5), Eigen::VectorXd()};
  exoctl::SlidingModeController controller(
      exoctl::SlidingModeForcePosition(4, gains),
      exoctl::Kinematics(model, {{"end_effector"}, {"handle_sensor"}}), {0, 1, 2, 3}, 0,
      exoctl::PlaneConstraint{Eigen::Vector3d::UnitZ(), 0.0}, reference,
      exoctl::VelocityObserver(model, exoctl::VelocityObserverParams{3e-4, 10.0, "handle_sensor"}));
  exoctl::SupervisedStep step(5, {0, 1, 2, 3}, 3e-4);
  exoctl::SafetyParams safety = lexos_safety();
  safety.dt = 3e-4;
  step.set_supervisor(exoctl::SafetySupervisor(safety), model, {"handle_sensor"});
  exoctl::LogLayout layout;
  step.declare_channels(layout, controller);
  std::vector<double> row(static_cast<std::size_t>(layout.width()));
  exoctl::Measurement m = lexos_measurement();
  controller.reset(m);
  NoMallocScope scope;
  for (int k = 1; k <= 10; ++k) {
    m.time = k * 3e-4;
    m.q[0] += 1e-4;
    step.update(controller, m, m.time, static_cast<std::uint64_t>(k));
    layout.write(row.data());
  }
  EXPECT_EQ(scope.allocations(), 0u);
  EXPECT_EQ(step.safety_output()->level, exoctl::SafetyLevel::running);
  EXPECT_TRUE(step.tau_command().allFinite());
}

// The start of SlidingModeController: the law position-only along the start's reference, then the
// task's law engaged from the mean applied torque the measurements reported over the start's end.
TEST(SlidingModeController, StartIsPositionOnlyThenEngagesFromTheMeasuredTorque) {
  pinocchio::Model model = exoctl::load_mjcf_model(kLExos);
  const exoctl::SlidingModeParams gains = exoctl::testing::lexos_gains(4);
  exoctl::SlidingModeParams start_gains = gains;
  start_gains.force_control = false;
  const double lambda_d = 2.5;
  exoctl::Measurement m = lexos_measurement();
  m.dq.setZero();
  const Eigen::Vector4d q_task = m.q.head<4>();
  exoctl::SlidingModeController::Reference reference{
      q_task.replicate(1, 5), Eigen::MatrixXd::Zero(4, 5), Eigen::VectorXd::Constant(5, lambda_d),
      Eigen::VectorXd()};
  // Three start steps regulating 0.01 rad away from the task's start; the mean of the last two
  // counts.
  const exoctl::SlidingModeController::Start start{
      exoctl::SlidingModeForcePosition(4, start_gains),
      (q_task + Eigen::Vector4d::Constant(0.01)).replicate(1, 3), Eigen::MatrixXd::Zero(4, 3), 2};
  auto make = [&](std::optional<exoctl::SlidingModeController::Start> with) {
    return exoctl::SlidingModeController(
        exoctl::SlidingModeForcePosition(4, gains),
        exoctl::Kinematics(model, {{"end_effector"}, {"handle_sensor"}}), {0, 1, 2, 3}, 0,
        exoctl::PlaneConstraint{Eigen::Vector3d::UnitZ(), 0.0}, reference, std::nullopt,
        std::nullopt, std::move(with));
  };
  exoctl::SlidingModeController controller = make(start);
  exoctl::SlidingModeController same_without_force = make(start);
  // The measured force: lambda = lambda_d along the normal in the base frame, so the task's force
  // integrals stay 0 at its t0 and its first command is the engaged hold exactly.
  pinocchio::Data data(model);
  pinocchio::framesForwardKinematics(model, data, m.q);
  m.force.col(0) = data.oMf[model.getFrameId("handle_sensor")].rotation().transpose() *
                   Eigen::Vector3d(0, 0, lambda_d);
  exoctl::Measurement no_force = m;
  no_force.force.setZero();
  controller.reset(m);
  same_without_force.reset(no_force);
  const std::array<Eigen::Vector4d, 3> applied = {Eigen::Vector4d(9, 9, 9, 9),
                                                  Eigen::Vector4d(-4.0, 11.0, -2.0, 0.5),
                                                  Eigen::Vector4d(-6.0, 12.0, -1.0, 0.1)};
  // The same law alone, fed the start's reference: what the start must command.
  const exoctl::SlidingModeForcePosition start_law(4, start_gains);
  exoctl::SlidingModeState start_state(4);
  exoctl::SlidingModeInput start_input(4);
  exoctl::SlidingModeOutput start_output(4);
  start_law.reset(start_state);
  start_input.q = q_task;
  start_input.q_desired = start.q_desired.col(0);
  std::array<Eigen::VectorXd, 3> tau_start, tau_start_without_force;
  for (std::size_t k = 0; k < 3; ++k) {
    tau_start[k].setZero(4);
    tau_start_without_force[k].setZero(4);
  }
  Eigen::VectorXd tau(4);
  {
    NoMallocScope scope;
    for (std::size_t k = 0; k < 3; ++k) {
      m.time = no_force.time = static_cast<double>(k) * 3e-4;
      m.tau_applied = no_force.tau_applied = applied[k];
      controller.compute(m, tau_start[k]);
      same_without_force.compute(no_force, tau_start_without_force[k]);
    }
    m.time = 3 * 3e-4;
    controller.compute(m, tau);
    EXPECT_EQ(scope.allocations(), 0u);
  }
  for (std::size_t k = 0; k < 3; ++k) {
    start_input.time = static_cast<double>(k) * 3e-4;
    start_law.update(start_input, start_state, start_output);
    // Position-only, on the start's reference: the force reading changes nothing.
    EXPECT_EQ(tau_start[k], tau_start_without_force[k]) << k;
    EXPECT_LT((tau_start[k] - start_output.tau).norm(), 1e-12)
        << k << ": " << tau_start[k].transpose();
  }
  EXPECT_GT(tau_start[2].norm(), 0.1);  // the 0.01 rad error acts once S_dp has decayed a little
  Eigen::Matrix<double, 6, Eigen::Dynamic> J =
      Eigen::Matrix<double, 6, Eigen::Dynamic>::Zero(6, model.nv);
  pinocchio::computeFrameJacobian(model, data, m.q, model.getFrameId("end_effector"),
                                  pinocchio::LOCAL_WORLD_ALIGNED, J);
  const Eigen::Vector4d j_phi = J.row(2).head<4>().transpose();
  const Eigen::Vector4d expected = (applied[1] + applied[2]) / 2 - j_phi * lambda_d;
  EXPECT_LT((tau - expected).norm(), 1e-3) << tau.transpose() << " / " << expected.transpose();
}

TEST(SlidingModeController, StartRejectsAForceControlledLawAndAGivenHold) {
  pinocchio::Model model = exoctl::load_mjcf_model(kLExos);
  const exoctl::SlidingModeParams gains = exoctl::testing::lexos_gains(4);
  exoctl::SlidingModeParams start_gains = gains;
  start_gains.force_control = false;
  auto make = [&](const exoctl::SlidingModeParams& start_law, Eigen::VectorXd hold,
                  Eigen::Index average_steps) {
    return exoctl::SlidingModeController(
        exoctl::SlidingModeForcePosition(4, gains),
        exoctl::Kinematics(model, {{"end_effector"}, {"handle_sensor"}}), {0, 1, 2, 3}, 0,
        exoctl::PlaneConstraint{},
        {Eigen::MatrixXd::Zero(4, 2), Eigen::MatrixXd::Zero(4, 2), Eigen::VectorXd::Zero(2),
         std::move(hold)},
        std::nullopt, std::nullopt,
        exoctl::SlidingModeController::Start{exoctl::SlidingModeForcePosition(4, start_law),
                                             Eigen::MatrixXd::Zero(4, 3),
                                             Eigen::MatrixXd::Zero(4, 3), average_steps});
  };
  EXPECT_NO_THROW(make(start_gains, Eigen::VectorXd(), 3));
  EXPECT_NO_THROW(make(start_gains, Eigen::VectorXd(), 1));
  EXPECT_THROW(make(start_gains, Eigen::VectorXd(), 4), std::invalid_argument);
  EXPECT_THROW(make(start_gains, Eigen::VectorXd(), 0), std::invalid_argument);
  EXPECT_THROW(make(gains, Eigen::VectorXd(), 3), std::invalid_argument);
  EXPECT_THROW(make(start_gains, Eigen::VectorXd::Zero(4), 3), std::invalid_argument);
}

// A cycle that repeats the last measurement (the device runner's hold when no state came) gives
// the differentiator nothing new: its estimate holds, and the run after it is the run without the
// repeat. A measurement at least half a period newer is a new reading.
TEST(SlidingModeController, ARepeatedMeasurementLeavesTheVelocityEstimateAsItWas) {
  const pinocchio::Model model = exoctl::load_mjcf_model(kLExos);
  const double dt = 3e-4;
  auto make = [&] {
    exoctl::SlidingModeController::Reference reference{
        Eigen::MatrixXd::Constant(4, 20, 0.3), Eigen::MatrixXd::Zero(4, 20),
        Eigen::VectorXd::Constant(20, 5), Eigen::VectorXd()};
    return exoctl::SlidingModeController(
        exoctl::SlidingModeForcePosition(4, exoctl::testing::lexos_gains(4)),
        exoctl::Kinematics(model, {{"end_effector"}, {"handle_sensor"}}), {0, 1, 2, 3}, 0,
        exoctl::PlaneConstraint{Eigen::Vector3d::UnitZ(), 0.0}, reference, std::nullopt,
        exoctl::LevantDifferentiator(5, exoctl::LevantDifferentiatorParams{dt, 2, 1000.0}));
  };
  // The velocity estimate after readings 0..101 of a ramp (1e-3 rad a period on joint 0), with
  // reading 100 given a second time `repeat_after` s later (< 0: not repeated).
  auto estimate = [&](double repeat_after) {
    exoctl::SlidingModeController controller = make();
    exoctl::LogLayout layout;
    controller.declare_channels(layout, "");
    std::vector<double> row(static_cast<std::size_t>(layout.width()));
    int dq_column = -1;
    for (const auto& channel : layout.channels()) {
      if (channel.name == "dq") dq_column = channel.offset;
    }
    exoctl::Measurement m = lexos_measurement();
    Eigen::Vector4d tau;
    controller.reset(m);
    for (int k = 0; k <= 101; ++k) {
      m.time = k * dt;
      m.q[0] = 0.1 + 1e-3 * k;
      controller.compute(m, tau);
      if (k == 100 && repeat_after >= 0) {
        m.time += repeat_after;
        controller.compute(m, tau);
      }
    }
    layout.write(row.data());
    return row[static_cast<std::size_t>(dq_column)];
  };
  const double once = estimate(-1);
  EXPECT_GT(once, 1.0);  // on its way to the ramp's 3.33 rad/s
  EXPECT_EQ(estimate(0.0), once);
  EXPECT_EQ(estimate(0.49 * dt), once);  // just under half a period: the same reading
  EXPECT_GT(std::abs(estimate(0.51 * dt) - once), 1e-5);  // just over: a new one (a stale value)
}

// Seed 000 through the same step (no supervisor here: the supervisor's part is the test above).
TEST(SupervisedStep, SeedZeroCycleDoesNotAllocate) {
  const pinocchio::Model model = exoctl::load_mjcf_model(kExoUl7);
  exoctl::PipelineController controller(
      exoctl::TaskSpacePipeline(model, exoctl::testing::exo_pipeline_params(true)));
  exoctl::SupervisedStep step(7, {0, 1, 2, 3, 4, 5, 6}, 1e-3);
  exoctl::LogLayout layout;
  step.declare_channels(layout, controller);
  std::vector<double> row(static_cast<std::size_t>(layout.width()));
  exoctl::Measurement m(7, 3, 7);
  m.q.setConstant(0.4);
  m.force.setOnes();
  controller.reset(m);
  NoMallocScope scope;
  for (int k = 1; k <= 10; ++k) {
    m.time = k * 1e-3;
    step.update(controller, m, m.time, static_cast<std::uint64_t>(k));
    layout.write(row.data());
  }
  EXPECT_EQ(scope.allocations(), 0u);
  EXPECT_TRUE(step.tau_command().allFinite());
  EXPECT_GT(step.tau_command().norm(), 0);  // gravity compensation at least
}

}  // namespace
