// SafetySupervisor: every limit and fault at its exact threshold (the limit passes, the next
// double trips), the levels and their torques, latching, bumpless switching, the fault ring, no
// allocation in update(), and a short run of the supervised-step fuzz.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <complex>
#include <functional>
#include <limits>
#include <stdexcept>
#include <string>
#include <utility>
#include <vector>

#include "exoctl/safety.hpp"
#include "fixtures.hpp"
#include "no_malloc.hpp"
#include "supervisor_fuzz.hpp"

namespace {

using exoctl::FaultKind;
using exoctl::SafetyLevel;
using exoctl::testing::kInf;
using exoctl::testing::kNaN;
using exoctl::testing::NoMallocScope;

double above(double x) { return std::nextafter(x, kInf); }

// Three joints (the last one passive), two torques, one cuff sensor; dt = 1/1024 s so that time
// stamps are exact.
exoctl::SafetyParams params() {
  exoctl::SafetyParams p;
  p.dt = 1.0 / 1024;
  p.actuated = {0, 1};
  p.torque_limit = Eigen::Vector2d(10, 5);
  p.torque_rate_limit = Eigen::Vector2d(2048, 2048);  // 2 N m per cycle
  p.velocity_limit = Eigen::Vector3d(2, 2, 4);
  p.joint_lower = Eigen::Vector3d(-1, -1, -1);
  p.joint_upper = Eigen::Vector3d(1, 1, 1);
  p.robot_lower = Eigen::Vector3d(-2, -2, -2);
  p.robot_upper = Eigen::Vector3d(2, 2, 2);
  p.encoder_jump = 0.0625;
  p.force_limit = Eigen::VectorXd::Constant(1, 30);
  p.moment_limit = Eigen::VectorXd::Constant(1, 1.5);
  p.full_scale = Eigen::MatrixXd::Constant(6, 1, 40);
  p.full_scale.block(3, 0, 3, 1).setConstant(2);
  p.bias_drift_limit = 5;
  p.bias_time_constant = 1e-9;  // alpha = 1: the low-passed force is the force itself
  p.workspace_lower = Eigen::Vector3d(-0.5, -0.5, 0);
  p.workspace_upper = Eigen::Vector3d(0.5, 0.5, 1);
  p.stale_cycles = 3;
  p.command_timeout_cycles = 2;
  p.overrun_tolerance = 0.5;
  p.overrun_limit = 2;
  p.saturation_limit = 5;
  p.hold_damping = Eigen::Vector2d(4, 8);
  p.brake_time = 8.0 / 1024;
  p.switch_time = 4.0 / 1024;  // 4 cycles
  p.fault_capacity = 4;
  return p;
}

struct Loop {
  explicit Loop(exoctl::SafetyParams p = params())
      : supervisor(std::move(p)), in(supervisor), state(supervisor), out(supervisor) {}
  // One cycle on time: new sample, new command.
  SafetyLevel cycle() { return cycle(true, true); }
  // One cycle on time, the sensor's sample or the command not renewed.
  SafetyLevel cycle_without_new_sample() { return cycle(false, true); }
  SafetyLevel cycle_without_new_command() { return cycle(true, false); }
  SafetyLevel cycle(bool new_sample, bool new_command) {
    in.time += supervisor.params().dt;
    if (new_sample) ++in.sensor_counter;
    if (new_command) ++in.command_counter;
    supervisor.update(in, state, out);
    return out.level;
  }
  bool active(FaultKind kind) const { return out.active & (1u << static_cast<int>(kind)); }
  exoctl::SafetySupervisor supervisor;
  exoctl::SafetyInput in;
  exoctl::SafetyState state;
  exoctl::SafetyOutput out;
};

// Yielding: k = 2; J columns of joints 0 and 1 chosen so that J^T w is exact in binary.
exoctl::SafetyParams yielding_params() {
  auto p = params();
  p.bias_drift_limit = 100;
  p.yield_gain = 2;
  p.rom_stiffness = Eigen::Vector2d(8, 4);
  return p;
}

void set_yield_inputs(Loop& l) {
  l.in.gravity << 3, -1;
  l.in.dq << 0.5, -0.25, 0;
  l.in.sensor_jacobian.setZero();
  l.in.sensor_jacobian.col(0) << 0, 0.125, 0, 0, 0, -1;
  l.in.sensor_jacobian.col(1) << 0, -0.0625, 0, 0, 0, 2;
  l.in.sensor_jacobian.col(2) << 1, 1, 1, 1, 1, 1;  // passive joint: not used
  l.in.force.col(0) << 0, 32, 0;
  l.in.moment.col(0) << 0, 0, 0.5;
}

// The supervisor refuses `p` with exactly `message`.
void expect_refused(const exoctl::SafetyParams& p, const std::string& message) {
  try {
    exoctl::SafetySupervisor s(p);
    FAIL() << "accepted; expected: " << message;
  } catch (const std::invalid_argument& e) {
    EXPECT_EQ(std::string(e.what()), message);
  }
}

TEST(SafetySupervisor, ValidationNamesTheFieldAndNumbers) {
  // One change each to the valid params(), and its exact refusal.
  using Change = std::function<void(exoctl::SafetyParams&)>;
  const std::vector<std::pair<Change, std::string>> cases = {
      {[](auto& p) { p.joint_upper[1] = 2.5; },
       "the patient's range of motion[1] [-1, 2.5] rad must lie within the robot's [-2, 2] rad"},
      {[](auto& p) { p.hold_damping = Eigen::Vector3d::Ones(); },
       "hold_damping must have 2 entries, got 3"},
      {[](auto& p) { p.yield_gain = -1; }, "yield_gain must be finite and >= 0, got -1"},
      {[](auto& p) { p.rom_stiffness = Eigen::Vector3d::Ones(); },
       "rom_stiffness must have 2 entries, got 3"},
      {[](auto& p) { p.brake_zone = -1; }, "brake_zone must be >= 0, got -1"},
      {[](auto& p) { p.brake_damping = Eigen::Vector2d(1, -1); },
       "brake_damping[1] must be >= 0, got -1"},
      {[](auto& p) { p.brake_damping = Eigen::Vector3d::Ones(); },
       "brake_damping must have 2 entries, got 3"},
      {[](auto& p) { p.force_limit[0] = 0; }, "force_limit[0] must be > 0, got 0"},
      {[](auto& p) { p.oscillation_limit = 0; }, "oscillation_limit must be > 0, got 0"},
      {[](auto& p) { p.oscillation_swings = 0; }, "oscillation_swings must be >= 1, got 0"},
      {[](auto& p) { p.oscillation_hold_stiffness = Eigen::Vector3d::Zero(); },
       "oscillation_hold_stiffness must have 2 entries, got 3"},
      {[](auto& p) { p.oscillation_hold_damping = Eigen::Vector2d(1, -1); },
       "oscillation_hold_damping[1] must be >= 0, got -1"},
      {[](auto& p) { p.oscillation_high_hz = 1.5; },
       "the oscillation band needs 0 < oscillation_low_hz < oscillation_high_hz < the Nyquist "
       "frequency 512 Hz, got 1.5 and 1.5"},
      {[](auto& p) { p.oscillation_high_hz = 512; },
       "the oscillation band needs 0 < oscillation_low_hz < oscillation_high_hz < the Nyquist "
       "frequency 512 Hz, got 1.5 and 512"},
  };
  for (const auto& [change, message] : cases) {
    auto p = params();
    change(p);
    expect_refused(p, message);
  }
}

TEST(SafetySupervisor, TorqueLimitClampsAtTheExactLimitThenEscalates) {
  Loop l;
  l.in.tau_command << 10, -5;
  EXPECT_EQ(l.cycle(), SafetyLevel::running);
  EXPECT_EQ(l.out.tau, Eigen::Vector2d(10, -5));
  l.in.tau_command << 10, -above(5);
  EXPECT_EQ(l.cycle(), SafetyLevel::degraded);
  EXPECT_TRUE(l.active(FaultKind::torque_limit));
  EXPECT_EQ(l.out.tau, Eigen::Vector2d(10, -5));
  // saturation_limit = 5 consecutive clamped cycles stay degraded; the 6th stops.
  for (int k = 2; k <= 5; ++k) EXPECT_EQ(l.cycle(), SafetyLevel::degraded) << k;
  EXPECT_EQ(l.cycle(), SafetyLevel::safe_stop);
}

TEST(SafetySupervisor, TorqueRateLimitedAtTheExactStep) {
  Loop l;
  l.cycle();
  l.in.tau_command << 2, 0;  // 2048 N m/s x 1/1024 s
  EXPECT_EQ(l.cycle(), SafetyLevel::running);
  l.in.tau_command << 4, above(2);
  EXPECT_EQ(l.cycle(), SafetyLevel::degraded);
  EXPECT_TRUE(l.active(FaultKind::torque_rate));
  EXPECT_EQ(l.out.tau, Eigen::Vector2d(4, 2));
}

TEST(SafetySupervisor, VelocityLimitGivesTheDampedGravityHold) {
  Loop l;
  l.in.dq << 2, -2, 4;
  l.in.gravity << 3, -1;
  l.in.tau_command << 1, 1;
  EXPECT_EQ(l.cycle(), SafetyLevel::running);
  l.in.dq << 0.5, -0.25, above(4);
  EXPECT_EQ(l.cycle(), SafetyLevel::safe_stop);
  EXPECT_TRUE(l.active(FaultKind::velocity_limit));
  // tau = g - D dq = (3 - 4 * 0.5, -1 + 8 * 0.25)
  EXPECT_EQ(l.out.tau, Eigen::Vector2d(1, 1));
  EXPECT_EQ(l.state.fault(0).index, 2);
  // Latched: clean inputs keep the hold until reset().
  l.in.dq.setZero();
  EXPECT_EQ(l.cycle(), SafetyLevel::safe_stop);
  EXPECT_EQ(l.out.tau, Eigen::Vector2d(3, -1));
}

TEST(SafetySupervisor, HoldTorqueIsClampedToTheLimit) {
  Loop l;
  l.in.gravity << 30, 0;
  l.in.q[0] = above(1);
  EXPECT_EQ(l.cycle(), SafetyLevel::safe_stop);
  EXPECT_EQ(l.out.tau, Eigen::Vector2d(10, 0));
}

TEST(SafetySupervisor, JointRangeOfMotionAndEncoderRange) {
  Loop l;
  l.in.q << 1, -1, 0;
  EXPECT_EQ(l.cycle(), SafetyLevel::running);
  l.in.q << 1, -above(1), 0;
  EXPECT_EQ(l.cycle(), SafetyLevel::safe_stop);
  EXPECT_TRUE(l.active(FaultKind::joint_range));
  EXPECT_FALSE(l.active(FaultKind::encoder_range));
  Loop r;
  r.in.q << 0, 0, 2;  // at the robot's bound: outside the patient's range only
  r.cycle();
  EXPECT_TRUE(r.active(FaultKind::joint_range));
  EXPECT_FALSE(r.active(FaultKind::encoder_range));
  Loop e;
  e.in.q << 0, 0, above(2);
  e.cycle();
  EXPECT_TRUE(e.active(FaultKind::encoder_range));
  EXPECT_EQ(e.out.level, SafetyLevel::safe_stop);
}

TEST(SafetySupervisor, EncoderJumpAtThePhysicalBound) {
  Loop l;
  l.cycle();
  l.in.q[1] = 0.0625;
  EXPECT_EQ(l.cycle(), SafetyLevel::running);
  Loop j;
  j.cycle();
  j.in.q[1] = -above(0.0625);
  EXPECT_EQ(j.cycle(), SafetyLevel::safe_stop);
  EXPECT_TRUE(j.active(FaultKind::encoder_jump));
  EXPECT_EQ(j.state.fault(0).value, above(0.0625));
}

TEST(SafetySupervisor, ForceJumpAtThePhysicalBound) {
  auto p = yielding_params();
  p.force_jump = 16;
  Loop l(p);
  l.cycle();
  l.in.force.col(0) << 0, 0, 16;
  EXPECT_EQ(l.cycle(), SafetyLevel::running);
  l.in.force.col(0) << 0, 0, above(32);  // past the force limit too, but a spike: no yield
  EXPECT_EQ(l.cycle(), SafetyLevel::safe_stop);
  EXPECT_TRUE(l.active(FaultKind::force_jump));
  EXPECT_TRUE(l.active(FaultKind::interaction_force));
  EXPECT_FALSE(l.out.yielding);
}

TEST(SafetySupervisor, InteractionForceTrips) {
  auto p = params();
  p.bias_drift_limit = 100;
  Loop l(p);
  l.in.force.col(0) << 0, 30, 0;
  EXPECT_EQ(l.cycle(), SafetyLevel::running);
  l.in.force.col(0) << 0, above(30), 0;
  EXPECT_EQ(l.cycle(), SafetyLevel::safe_stop);
  EXPECT_TRUE(l.active(FaultKind::interaction_force));
  Loop m(p);
  m.in.moment.col(0) << 0, 0, -1.5;
  EXPECT_EQ(m.cycle(), SafetyLevel::running);
  m.in.moment.col(0) << 0, 0, -above(1.5);
  EXPECT_EQ(m.cycle(), SafetyLevel::safe_stop);
  EXPECT_TRUE(m.active(FaultKind::interaction_torque));
}

TEST(SafetySupervisor, YieldingSafeStopFeedsTheCuffWrenchThrough) {
  Loop l(yielding_params());
  set_yield_inputs(l);
  EXPECT_EQ(l.cycle(), SafetyLevel::safe_stop);
  EXPECT_TRUE(l.out.yielding);
  // J^T w = (0.125 * 32 - 0.5, -0.0625 * 32 + 2 * 0.5) = (3.5, -1); hold g - D dq = (1, 1);
  // tau = hold + 2 J^T w = (8, -1).
  EXPECT_EQ(l.out.tau, Eigen::Vector2d(8, -1));
  // Latched: with the force back under its limit the robot still yields to it.
  l.in.force.col(0) << 0, 16, 0;
  EXPECT_EQ(l.cycle(), SafetyLevel::safe_stop);
  EXPECT_EQ(l.out.tau, Eigen::Vector2d(1 + 2 * 1.5, 1 + 2 * 0.0));
  // Clamped to the torque limit like any other output: hold (7, 1) + (7, -2).
  l.in.force.col(0) << 0, 32, 0;
  l.in.gravity << 9, -1;
  l.cycle();
  EXPECT_EQ(l.out.tau, Eigen::Vector2d(10, -1));
  // A reading at full scale (40 N) is no force to follow: the plain hold from then on.
  l.in.force.col(0) << 0, 40, 0;
  l.cycle();
  EXPECT_TRUE(l.active(FaultKind::sensor_saturated));
  EXPECT_FALSE(l.out.yielding);
  EXPECT_EQ(l.out.tau, Eigen::Vector2d(7, 1));
  auto p = yielding_params();
  p.yield_gain = 0;  // k = 0: the plain hold
  Loop h(p);
  set_yield_inputs(h);
  h.cycle();
  EXPECT_FALSE(h.out.yielding);
  EXPECT_EQ(h.out.tau, Eigen::Vector2d(1, 1));
}

TEST(SafetySupervisor, YieldStopsAtTheRangeOfMotion) {
  Loop l(yielding_params());
  set_yield_inputs(l);
  l.in.q << 1, 0, 0;  // at joint_upper[0]: the outward feed (+7) is cut, no spring yet
  l.cycle();
  EXPECT_EQ(l.out.tau, Eigen::Vector2d(1, -1));
  Loop b(yielding_params());
  set_yield_inputs(b);
  b.in.q << 1.25, -1.25, 0;  // beyond both bounds: both feeds point out (+7, -2) and are cut;
  b.cycle();                 // springs -8 (1.25 - 1) and -4 (-1.25 + 1) push back in
  EXPECT_TRUE(b.active(FaultKind::joint_range));
  EXPECT_TRUE(b.out.yielding);
  EXPECT_EQ(b.out.tau, Eigen::Vector2d(1 - 2, 1 + 1));
  b.in.sensor_jacobian.col(0) *= -1;  // a feed back inside (-7) is kept
  b.cycle();
  EXPECT_EQ(b.out.tau, Eigen::Vector2d(1 - 7 - 2, 1 + 1));
}

// Braking zone z = 0.5 rad before the bounds -1 and 1, B = (4, 8). With set_yield_inputs: hold
// g - D dq = (1, 1), feed-through 2 J^T w = (7, -2) (joint 0 pushed up, joint 1 down), dq = (0.5,
// -0.25) (joint 0 moving up, joint 1 down), springs (8, 4).
exoctl::SafetyParams braking_params() {
  auto p = yielding_params();
  p.brake_zone = 0.5;
  p.brake_damping = Eigen::Vector2d(4, 8);
  return p;
}

TEST(SafetySupervisor, BrakingZoneFadesTheYieldAndDampsTowardsTheBound) {
  // Outside the zones (distance 1 >= 0.5): the plain yield, hold + feed = (8, -1).
  Loop o(braking_params());
  set_yield_inputs(o);
  o.cycle();
  EXPECT_TRUE(o.out.yielding);
  EXPECT_EQ(o.out.tau, Eigen::Vector2d(8, -1));
  // Inside, moving towards the bound. Joint 0 at 0.75: d = 0.25, s = 0.5: feed 0.5 * 7 = 3.5,
  // brake -(1 - 0.5) 4 * 0.5 = -1. Joint 1 at -0.875: d = 0.125, s = 0.25: feed 0.25 * -2 = -0.5,
  // brake -(1 - 0.25) 8 * -0.25 = 1.5. tau = (1 + 3.5 - 1, 1 - 0.5 + 1.5).
  Loop z(braking_params());
  set_yield_inputs(z);
  z.in.q << 0.75, -0.875, 0;
  z.cycle();
  EXPECT_EQ(z.out.tau, Eigen::Vector2d(3.5, 2));
  // Inside, moving and pushed away from the near bound (joint 0 at 0.75, dq -0.5, feed -7): the
  // far bound is 1.75 away, s = 1: no fade, no brake; hold 3 - 4 * -0.5 = 5, tau0 = 5 - 7.
  z.in.dq[0] = -0.5;
  z.in.sensor_jacobian.col(0) *= -1;
  z.cycle();
  EXPECT_EQ(z.out.tau[0], -2);
  // At the bounds (q = 1, -1: s = 0): no feed towards them, the full brake -4 * 0.5 = -2 and
  // -8 * -0.25 = 2, no spring yet.
  Loop b(braking_params());
  set_yield_inputs(b);
  b.in.q << 1, -1, 0;
  b.cycle();
  EXPECT_EQ(b.out.tau, Eigen::Vector2d(1 - 2, 1 + 2));
  // Beyond them (1.25, -1.25): the brake and the springs -8 * 0.25 = -2, -4 * -0.25 = 1. (A fresh
  // loop each time: a step of q by more than encoder_jump would end the yield.)
  Loop c(braking_params());
  set_yield_inputs(c);
  c.in.q << 1.25, -1.25, 0;
  c.cycle();
  EXPECT_EQ(c.out.tau, Eigen::Vector2d(1 - 2 - 2, 1 + 2 + 1));
  // brake_zone = 0: the feed is cut at the bound only; the brake acts at and beyond it.
  auto p = braking_params();
  p.brake_zone = 0;
  Loop e(p);
  set_yield_inputs(e);
  e.in.q << 0.75, -0.875, 0;
  e.cycle();
  EXPECT_EQ(e.out.tau, Eigen::Vector2d(8, -1));
  Loop f(p);
  set_yield_inputs(f);
  f.in.q << 1, -1, 0;
  f.cycle();
  EXPECT_EQ(f.out.tau, Eigen::Vector2d(-1, 3));
}

TEST(SafetySupervisor, YieldEndsForGoodOnAnyFaultAgainstItsData) {
  // A velocity trip does not yield (only an interaction force or torque starts it).
  Loop v(yielding_params());
  set_yield_inputs(v);
  v.in.force.col(0) << 0, 0, 0;
  v.in.dq[2] = above(4);
  v.cycle();
  EXPECT_FALSE(v.out.yielding);
  EXPECT_EQ(v.out.tau, Eigen::Vector2d(1, 1));
  // A force-sensor fault ends the yield: the plain hold, latched after the sensor recovers.
  Loop s(yielding_params());
  set_yield_inputs(s);
  s.cycle();
  EXPECT_TRUE(s.out.yielding);
  s.in.force(0, 0) = kNaN;
  s.cycle();
  EXPECT_FALSE(s.out.yielding);
  EXPECT_EQ(s.out.tau, Eigen::Vector2d(1, 1));
  s.in.force(0, 0) = 0;
  s.cycle();
  EXPECT_FALSE(s.out.yielding);
  EXPECT_EQ(s.out.tau, Eigen::Vector2d(1, 1));
  // So does a non-finite Jacobian, and a stale sample.
  Loop j(yielding_params());
  set_yield_inputs(j);
  j.in.sensor_jacobian(1, 1) = kInf;
  j.cycle();
  EXPECT_EQ(j.out.level, SafetyLevel::safe_stop);
  EXPECT_FALSE(j.out.yielding);
  EXPECT_EQ(j.out.tau, Eigen::Vector2d(1, 1));
  Loop t(yielding_params());
  set_yield_inputs(t);
  t.cycle();
  for (int k = 0; k < 4; ++k) {
    t.in.time += t.supervisor.params().dt;
    ++t.in.command_counter;
    t.supervisor.update(t.in, t.state, t.out);
    EXPECT_EQ(t.out.yielding, k < 3) << k;  // stale_cycles = 3
  }
  // reset() unlatches; the next trip yields again.
  t.supervisor.reset(t.state);
  EXPECT_FALSE(t.state.yielding);
  t.cycle();
  EXPECT_TRUE(t.out.yielding);
}

TEST(SafetySupervisor, SaturatedReadingAtFullScale) {
  auto p = params();
  p.force_limit[0] = 100;
  p.moment_limit[0] = 100;
  p.bias_drift_limit = 100;
  Loop l(p);
  l.in.moment.col(0) << std::nextafter(2.0, 0.0), 0, 0;
  EXPECT_EQ(l.cycle(), SafetyLevel::running);
  l.in.moment.col(0) << 2, 0, 0;
  EXPECT_EQ(l.cycle(), SafetyLevel::safe_stop);
  EXPECT_TRUE(l.active(FaultKind::sensor_saturated));
  EXPECT_EQ(l.state.fault(0).index, 3);  // sensor 0, axis Tx
}

TEST(SafetySupervisor, BiasDrift) {
  Loop l;  // alpha = 1, drift limit 5 N
  l.in.force.col(0) << 3, 4, 0;
  EXPECT_EQ(l.cycle(), SafetyLevel::running);
  l.in.force.col(0) << 3, above(4), 0;
  EXPECT_EQ(l.cycle(), SafetyLevel::degraded);
  EXPECT_TRUE(l.active(FaultKind::bias_drift));
  // With a time constant the low-pass is exact: after k cycles F (1 - (1 - alpha)^k).
  auto p = params();
  p.bias_time_constant = 1.0;
  p.bias_drift_limit = 10;
  Loop slow(p);
  slow.in.force.col(0) << 0, 0, 20;
  const double alpha = 1 - std::exp(-p.dt / p.bias_time_constant);
  const int k_trip = static_cast<int>(std::ceil(std::log(0.5) / std::log(1 - alpha)));
  for (int k = 1; k < k_trip; ++k) ASSERT_EQ(slow.cycle(), SafetyLevel::running) << k;
  EXPECT_EQ(slow.cycle(), SafetyLevel::degraded);
}

TEST(SafetySupervisor, NonFiniteSensorsAndCommands) {
  Loop f;
  f.in.force(2, 0) = kNaN;
  EXPECT_EQ(f.cycle(), SafetyLevel::safe_stop);
  EXPECT_TRUE(f.active(FaultKind::sensor_non_finite));
  Loop q;
  q.in.tau_command << 1, 1;
  q.in.dq[2] = kInf;
  EXPECT_EQ(q.cycle(), SafetyLevel::emergency_stop);
  EXPECT_TRUE(q.active(FaultKind::joint_non_finite));
  EXPECT_EQ(q.out.tau, Eigen::Vector2d::Zero());
  Loop c;
  c.in.gravity << 2, 1;
  c.in.tau_command << kNaN, 1;
  EXPECT_EQ(c.cycle(), SafetyLevel::safe_stop);
  EXPECT_TRUE(c.active(FaultKind::command_non_finite));
  EXPECT_EQ(c.out.tau, Eigen::Vector2d(2, 1));
  Loop g;
  g.in.gravity << 1, -kInf;
  EXPECT_EQ(g.cycle(), SafetyLevel::emergency_stop);
  EXPECT_EQ(g.out.tau, Eigen::Vector2d::Zero());
}

TEST(SafetySupervisor, StaleSensorAfterExactlyStaleCycles) {
  Loop l;
  l.cycle();
  for (int k = 1; k <= 3; ++k) {  // stale_cycles = 3 updates without a new sample pass
    ASSERT_EQ(l.cycle_without_new_sample(), SafetyLevel::running) << k;
  }
  EXPECT_EQ(l.cycle_without_new_sample(), SafetyLevel::safe_stop);
  EXPECT_TRUE(l.active(FaultKind::sensor_stale));
  EXPECT_EQ(l.state.fault(0).value, 4);
}

TEST(SafetySupervisor, CommandLossAfterTheTimeout) {
  Loop l;
  l.cycle();
  for (int k = 1; k <= 2; ++k) ASSERT_EQ(l.cycle_without_new_command(), SafetyLevel::running) << k;
  l.in.command_counter = 0;  // out of order counts as no new command
  EXPECT_EQ(l.cycle_without_new_command(), SafetyLevel::safe_stop);
  EXPECT_TRUE(l.active(FaultKind::command_loss));
}

TEST(SafetySupervisor, WorkspaceBoundsOnTheReference) {
  Loop l;
  l.in.has_reference = true;
  l.in.x_reference << 0.5, -0.5, 1;
  EXPECT_EQ(l.cycle(), SafetyLevel::running);
  l.in.x_reference << 0.5, -0.5, above(1);
  EXPECT_EQ(l.cycle(), SafetyLevel::safe_stop);
  EXPECT_TRUE(l.active(FaultKind::workspace));
  EXPECT_EQ(l.state.fault(0).index, 2);
  Loop n;
  n.in.has_reference = true;
  n.in.x_reference << kNaN, 0, 0.5;
  EXPECT_EQ(n.cycle(), SafetyLevel::safe_stop);
}

TEST(SafetySupervisor, LoopOverrunWatchdog) {
  const double dt = params().dt;
  for (const double period : {1.5 * dt, above(1.5 * dt)}) {  // dt (1 + tolerance) is on time
    Loop l;
    l.in.time = -dt;
    l.cycle();  // at t = 0
    l.in.time = period - dt;
    l.cycle();
    EXPECT_EQ(l.out.level, period == 1.5 * dt ? SafetyLevel::running : SafetyLevel::degraded);
  }
  Loop l;
  l.cycle();
  for (int k = 1; k <= 3; ++k) {
    l.in.time += dt;  // a period of 2 dt
    l.cycle();
    EXPECT_TRUE(l.active(FaultKind::loop_overrun));
    // overrun_limit = 2 consecutive overruns are degraded, the 3rd stops.
    EXPECT_EQ(l.out.level, k <= 2 ? SafetyLevel::degraded : SafetyLevel::safe_stop) << k;
  }
  EXPECT_EQ(l.state.faults(), 2u);  // the overrun, then its escalation
  EXPECT_EQ(l.state.fault(1).action, SafetyLevel::safe_stop);
  EXPECT_EQ(l.state.fault(1).value, 2 * dt);
}

TEST(SafetySupervisor, TimeStampsMustIncrease) {
  Loop l;
  l.cycle();
  ++l.in.sensor_counter, ++l.in.command_counter;
  l.supervisor.update(l.in, l.state, l.out);  // same time stamp
  EXPECT_EQ(l.out.level, SafetyLevel::safe_stop);
  EXPECT_TRUE(l.active(FaultKind::timestamp));
  EXPECT_EQ(l.state.fault(0).value, 0);
}

TEST(SafetySupervisor, BrakeFailureEscalatesToEmergencyStop) {
  Loop l;
  l.in.dq << above(2), 0, 0;
  EXPECT_EQ(l.cycle(), SafetyLevel::safe_stop);
  for (int k = 1; k <= 8; ++k)
    ASSERT_EQ(l.cycle(), SafetyLevel::safe_stop) << k;  // brake_time = 8 cycles
  EXPECT_EQ(l.cycle(), SafetyLevel::emergency_stop);
  EXPECT_TRUE(l.active(FaultKind::brake_failure));
  EXPECT_EQ(l.out.tau, Eigen::Vector2d::Zero());
}

// escalate: while the safe stop yields the patient drives the motion, so a joint above the
// velocity limit is no brake failure; once the yield ends the hold has brake_time to brake.
TEST(SafetySupervisor, AYieldingSafeStopIsNoBrakeFailure) {
  Loop l(yielding_params());
  set_yield_inputs(l);
  l.in.dq[0] = above(2);
  EXPECT_EQ(l.cycle(), SafetyLevel::safe_stop);
  for (int k = 1; k <= 12; ++k) {
    ASSERT_EQ(l.cycle(), SafetyLevel::safe_stop) << k;  // brake_time = 8 cycles
    ASSERT_TRUE(l.out.yielding) << k;
  }
  l.in.force(0, 0) = kNaN;  // ends the yield for good: the hold begins
  EXPECT_EQ(l.cycle(), SafetyLevel::safe_stop);
  EXPECT_FALSE(l.out.yielding);
  l.in.force(0, 0) = 0;
  for (int k = 1; k <= 8; ++k) ASSERT_EQ(l.cycle(), SafetyLevel::safe_stop) << k;
  EXPECT_EQ(l.cycle(), SafetyLevel::emergency_stop);  // 9 cycles > brake_time after the hold began
  EXPECT_TRUE(l.active(FaultKind::brake_failure));
}

// escalate / patient_drives: in a safe stop that began yielding, an actuated joint above the
// velocity limit whose cuff torque pushes the way it moves (J^T w dq > 0) is the patient's motion,
// no brake failure; at J^T w dq = 0 it is. Cuff torque on joint 0: 0.125 F_y - M_z.
TEST(SafetySupervisor, APatientDrivenJointIsNoBrakeFailure) {
  Loop l(yielding_params());
  set_yield_inputs(l);  // 0.125 * 32 - 0.5 = 3.5 N m on joint 0
  l.in.dq[0] = above(2);
  EXPECT_EQ(l.cycle(), SafetyLevel::safe_stop);
  EXPECT_TRUE(l.out.yielding);
  l.in.q[0] = above(2);  // outside the robot's range: the yield ends, the damped hold begins
  EXPECT_EQ(l.cycle(), SafetyLevel::safe_stop);
  EXPECT_FALSE(l.out.yielding);
  // Just inside: 0.125 * 8 - (1 - 2^-53) = 2^-53 N m the way joint 0 moves.
  l.in.force.col(0) << 0, 8, 0;
  l.in.moment.col(0) << 0, 0, std::nextafter(1.0, 0.0);
  for (int k = 1; k <= 20; ++k) {
    ASSERT_EQ(l.cycle(), SafetyLevel::safe_stop) << k;  // well past brake_time = 8 cycles
    ASSERT_FALSE(l.active(FaultKind::brake_failure)) << k;
  }
  l.in.moment(2, 0) = 1;  // just outside: 0 N m, nobody drives the joint
  EXPECT_EQ(l.cycle(), SafetyLevel::emergency_stop);
  EXPECT_TRUE(l.active(FaultKind::brake_failure));
}

// The same push against the joint's motion (the drive pushing the patient) is a brake failure.
TEST(SafetySupervisor, AJointMovingAgainstThePatientsPushIsABrakeFailure) {
  Loop l(yielding_params());
  set_yield_inputs(l);  // 3.5 N m on joint 0
  l.in.dq[0] = -above(2);
  EXPECT_EQ(l.cycle(), SafetyLevel::safe_stop);
  l.in.q[0] = above(2);
  EXPECT_EQ(l.cycle(), SafetyLevel::safe_stop);  // the hold begins
  for (int k = 1; k <= 8; ++k) ASSERT_EQ(l.cycle(), SafetyLevel::safe_stop) << k;
  EXPECT_EQ(l.cycle(), SafetyLevel::emergency_stop);  // 9 cycles > brake_time after the hold began
  EXPECT_TRUE(l.active(FaultKind::brake_failure));
}

// Only a stop the patient's push began, and only while the force data is trusted, reads the cuff
// torque: a stop that did not yield, and one after a saturated sensor reading, keep the plain
// check.
TEST(SafetySupervisor, OnlyAStopThatYieldedWithTrustedForcesReadsWhoDrives) {
  Loop plain;               // yield_gain 0: the interaction-force trip holds without yielding
  set_yield_inputs(plain);  // 3.5 N m the way joint 0 moves
  plain.in.dq[0] = above(2);
  EXPECT_EQ(plain.cycle(), SafetyLevel::safe_stop);
  EXPECT_FALSE(plain.state.patient_stop);
  for (int k = 1; k <= 8; ++k) ASSERT_EQ(plain.cycle(), SafetyLevel::safe_stop) << k;
  EXPECT_EQ(plain.cycle(), SafetyLevel::emergency_stop);

  Loop l(yielding_params());
  set_yield_inputs(l);
  l.in.dq[0] = above(2);
  EXPECT_EQ(l.cycle(), SafetyLevel::safe_stop);
  EXPECT_TRUE(l.state.patient_stop);
  l.in.force(1, 0) = 40;  // at full scale: saturated, the yield ends and the force data is suspect
  EXPECT_EQ(l.cycle(), SafetyLevel::safe_stop);
  EXPECT_FALSE(l.state.patient_stop);
  l.in.force(1, 0) = 32;  // back in range, 3.5 N m the way joint 0 moves: no longer believed
  for (int k = 1; k <= 8; ++k) ASSERT_EQ(l.cycle(), SafetyLevel::safe_stop) << k;
  EXPECT_EQ(l.cycle(), SafetyLevel::emergency_stop);
  EXPECT_TRUE(l.active(FaultKind::brake_failure));
}

TEST(SafetySupervisor, EmergencyRequestZeroesTorqueUntilReset) {
  Loop l;
  l.in.tau_command << 4, 2;
  l.in.emergency = true;
  EXPECT_EQ(l.cycle(), SafetyLevel::emergency_stop);
  EXPECT_EQ(l.out.tau, Eigen::Vector2d::Zero());
  l.in.emergency = false;
  EXPECT_EQ(l.cycle(), SafetyLevel::emergency_stop);
  l.supervisor.reset(l.state);
  // After reset the command comes back in switch_time = 4 cycles, from zero: no torque step.
  for (int k = 1; k <= 4; ++k) {
    EXPECT_EQ(l.cycle(), SafetyLevel::running);
    EXPECT_EQ(l.out.tau, Eigen::Vector2d(k, 0.5 * k)) << k;
  }
}

// escalate / update: the emergency stop shorts the motor phases at once and engages the holding
// brakes when it has lasted holding_brake_delay (4 cycles here: engaged at exactly the delay).
TEST(SafetySupervisor, EmergencyStopShortsThePhasesThenEngagesTheBrakesAfterTheDelay) {
  auto p = params();
  p.holding_brake_delay = 4.0 / 1024;
  Loop l(p);
  EXPECT_EQ(l.cycle(), SafetyLevel::running);
  EXPECT_FALSE(l.out.phases_shorted);
  EXPECT_FALSE(l.out.holding_brake);
  l.in.emergency = true;
  EXPECT_EQ(l.cycle(), SafetyLevel::emergency_stop);
  l.in.emergency = false;
  EXPECT_TRUE(l.out.phases_shorted);
  EXPECT_FALSE(l.out.holding_brake);
  for (int k = 1; k <= 3; ++k) {
    l.cycle();
    EXPECT_TRUE(l.out.phases_shorted) << k;
    EXPECT_FALSE(l.out.holding_brake) << k;  // 1, 2, 3 cycles: below the delay
  }
  l.cycle();
  EXPECT_TRUE(l.out.holding_brake);  // 4 cycles = the delay
  EXPECT_EQ(l.out.tau, Eigen::Vector2d::Zero());
  l.supervisor.reset(l.state);
  EXPECT_EQ(l.cycle(), SafetyLevel::running);
  EXPECT_FALSE(l.out.phases_shorted);
  EXPECT_FALSE(l.out.holding_brake);
  // A safe stop is no emergency: neither.
  l.in.dq << above(2), 0, 0;
  EXPECT_EQ(l.cycle(), SafetyLevel::safe_stop);
  EXPECT_FALSE(l.out.phases_shorted);
  EXPECT_FALSE(l.out.holding_brake);
  p.holding_brake_delay = -1.0 / 1024;
  expect_refused(p, "holding_brake_delay must be finite and >= 0, got -0.000976562");
}

TEST(SafetySupervisor, BumplessSwitchBetweenControllers) {
  Loop l;
  l.in.tau_command << 1, 1;
  l.cycle();
  l.in.controller_id = 1;
  l.in.tau_command << -1, 3;  // the new controller starts 2 N m away
  const double expected[4][2] = {{0.5, 1.5}, {0, 2}, {-0.5, 2.5}, {-1, 3}};
  for (const auto& e : expected) {
    EXPECT_EQ(l.cycle(), SafetyLevel::running);
    EXPECT_EQ(l.out.tau, Eigen::Vector2d(e[0], e[1]));
  }
}

TEST(SafetySupervisor, FaultRecordsKeepTheFirstAndTheNewest) {
  Loop l;  // fault_capacity 4: the first 2 records and the newest 2
  l.in.has_reference = true;
  // Separate workspace excursions (rising edges) at z = 2 + k, each reset; the records kept after
  // each, by their values.
  const std::vector<std::vector<double>> kept{{2},          {2, 3},       {2, 3, 4},   {2, 3, 4, 5},
                                              {2, 3, 5, 6}, {2, 3, 6, 7}, {2, 3, 7, 8}};
  for (int k = 0; k < 7; ++k) {
    l.in.x_reference << 0, 0, 2 + k;
    l.cycle();
    l.supervisor.reset(l.state);
    l.in.x_reference << 0, 0, 0.5;
    l.cycle();
    EXPECT_EQ(l.state.recorded, static_cast<std::uint64_t>(k + 1));
    ASSERT_EQ(l.state.faults(), kept[static_cast<std::size_t>(k)].size());
    for (std::size_t i = 0; i < l.state.faults(); ++i) {
      const double value = kept[static_cast<std::size_t>(k)][i];
      EXPECT_EQ(l.state.fault(i).value, value) << k << " " << i;
      EXPECT_EQ(l.state.fault(i).cycle, static_cast<std::uint64_t>(1 + 2 * (value - 2)))
          << k << " " << i;
      EXPECT_EQ(l.state.fault(i).kind, FaultKind::workspace);
      EXPECT_EQ(l.state.fault(i).action, SafetyLevel::safe_stop);
    }
  }
  EXPECT_STREQ(exoctl::fault_name(FaultKind::workspace), "workspace");
}

// The oscillation monitor on: band 1.5-8 Hz, window 0.25 s.
exoctl::SafetyParams oscillation_params(double limit) {
  auto p = params();
  p.bias_drift_limit = 100;
  p.oscillation_limit = limit;
  p.oscillation_low_hz = 1.5;
  p.oscillation_high_hz = 8;
  p.oscillation_window = 0.25;
  return p;
}

// The largest band RMS a force A sin(w t) on one axis settles to, in closed form: the band's
// gain |H| = |a (1 - 1/z) / (1 - a/z)| |c / (1 - (1 - c)/z)| at z = e^{j w dt} gives the band
// force A |H| sin(.), whose square is A^2 |H|^2 / 2 (1 - cos(2 w t + phi)); the mean square's
// filter m / (1 - (1 - m)/z) passes the cos term with gain G at 2 w, so the mean square peaks at
// A^2 |H|^2 / 2 (1 + G).
double sine_peak_rms(const exoctl::SafetyParams& p, double amplitude, double hz) {
  using C = std::complex<double>;
  const double a = std::exp(-2 * M_PI * p.oscillation_low_hz * p.dt);
  const double c = 1 - std::exp(-2 * M_PI * p.oscillation_high_hz * p.dt);
  const double m = 1 - std::exp(-p.dt / p.oscillation_window);
  const C z = std::polar(1.0, 2 * M_PI * hz * p.dt), z2 = z * z;
  const double gain = std::abs(a * (1.0 - 1.0 / z) / (1.0 - a / z) * c / (1.0 - (1 - c) / z));
  const double ripple = std::abs(m / (1.0 - (1 - m) / z2));
  return amplitude * gain / std::sqrt(2.0) * std::sqrt(1 + ripple);
}

// A 10 N sine on Fy (ramped in over 3 s so that no start transient overshoots), run 7 s: the
// monitor trips with the limit 1e-4 below the closed-form peak, not 1e-4 above it.
bool sine_trips(double limit, double hz, double* peak) {
  Loop l(oscillation_params(limit));
  *peak = sine_peak_rms(l.supervisor.params(), 10, hz);
  for (int k = 1; k <= 7 * 1024; ++k) {
    const double t = k * l.supervisor.params().dt;
    l.in.force.col(0) << 0, 10 * std::min(t / 3, 1.0) * std::sin(2 * M_PI * hz * t), 0;
    l.cycle();
    if (l.active(FaultKind::interaction_oscillation)) {
      EXPECT_EQ(l.out.level, SafetyLevel::safe_stop);
      EXPECT_EQ(l.state.fault(0).kind, FaultKind::interaction_oscillation);
      EXPECT_EQ(l.state.fault(0).limit, limit);
      EXPECT_GT(l.state.fault(0).value, limit);
      return true;
    }
  }
  EXPECT_EQ(l.out.level, SafetyLevel::running);
  return false;
}

TEST(SafetySupervisor, OscillationIndexOfASineAtItsExactLimit) {
  for (double hz : {3.0, 5.0}) {
    double peak = 0;
    sine_trips(1, hz, &peak);
    EXPECT_NEAR(peak, hz == 3.0 ? 6.1979 : 5.8961, 1e-4);  // the closed form, as evaluated
    EXPECT_TRUE(sine_trips(peak * (1 - 1e-4), hz, &peak)) << hz;
    EXPECT_FALSE(sine_trips(peak * (1 + 1e-4), hz, &peak)) << hz;
  }
  EXPECT_STREQ(exoctl::fault_name(FaultKind::interaction_oscillation), "interaction_oscillation");
}

// A square force on Fy of +-10 N from rest, one entry per edge: the time it starts and the level
// it holds; the run ends at `end`. Limit 2 N, two swings needed. Returns whether it tripped.
bool square_trips(const std::vector<std::pair<double, double>>& edges, double end, Loop& l) {
  const double dt = l.supervisor.params().dt;
  for (int k = 1; k * dt <= end; ++k) {
    const double t = k * dt;
    double level = 0;
    for (const auto& [start, value] : edges)
      if (t >= start) level = value;
    l.in.force.col(0) << 0, level, 0;
    l.cycle();
    if (l.active(FaultKind::interaction_oscillation)) return true;
  }
  return false;
}

TEST(SafetySupervisor, OscillationNeedsItsSwingsInARow) {
  {  // a step: band energy well above the limit, one sign, no swing
    Loop l(oscillation_params(2));
    EXPECT_FALSE(square_trips({{0.1, 10}}, 2, l));
    EXPECT_EQ(l.state.band_swings.maxCoeff(), 0.0);
    EXPECT_EQ(l.out.level, SafetyLevel::running);
  }
  {  // up, then down: one swing
    Loop l(oscillation_params(2));
    EXPECT_FALSE(square_trips({{0.1, 10}, {0.25, -10}}, 2, l));
    EXPECT_EQ(l.state.band_swings(1, 0), 1.0);
  }
  {  // up, down, up 0.15 s apart: two swings in a row
    Loop l(oscillation_params(2));
    EXPECT_TRUE(square_trips({{0.1, 10}, {0.25, -10}, {0.4, 10}}, 2, l));
    EXPECT_EQ(l.state.band_swings(1, 0), 2.0);
    EXPECT_EQ(l.out.level, SafetyLevel::safe_stop);
    EXPECT_EQ(l.state.fault(0).kind, FaultKind::interaction_oscillation);
    l.supervisor.reset(l.state);
    EXPECT_EQ(l.state.band_power[0], 0.0);
    EXPECT_EQ(l.state.band_force.col(0).norm(), 0.0);
    EXPECT_EQ(l.state.band_swings.maxCoeff(), 0.0);
    for (int k = 0; k < 64; ++k) l.cycle();  // the held force is the band's new start
    EXPECT_EQ(l.out.level, SafetyLevel::running);
  }
  {  // the same swings 1 s apart, more than the band's longest period (1 / 1.5 Hz): not in a row
    Loop l(oscillation_params(2));
    EXPECT_FALSE(square_trips({{0.1, 10}, {0.25, -10}, {1.5, 10}}, 3, l));
    EXPECT_EQ(l.state.band_swings(1, 0), 1.0);
  }
  {  // a huge reading overflows the band; it restarts, and a later oscillation still trips
    Loop l(oscillation_params(2));
    l.in.force.col(0) << 0, 1e308, 0;
    l.cycle();
    l.in.force.col(0) << 0, -1e308, 0;
    l.cycle();
    EXPECT_EQ(l.state.band_power[0], 0.0);
    l.supervisor.reset(l.state);
    EXPECT_TRUE(square_trips({{0.1, 10}, {0.25, -10}, {0.4, 10}}, 2, l));
  }
  {  // one swing is enough when one is asked for
    auto p = oscillation_params(2);
    p.oscillation_swings = 1;
    Loop l(p);
    EXPECT_TRUE(square_trips({{0.1, 10}, {0.25, -10}}, 2, l));
  }
}

// The oscillation hold: K_o (8, 4), D_o (2, 1); tripped at q = (0.25, -0.5), it pulls back to there
// (values exact in binary); an encoder jump ends it for the plain damped hold D = (4, 8).
TEST(SafetySupervisor, OscillationHoldHoldsWhereItTripped) {
  auto p = oscillation_params(2);
  p.oscillation_hold_stiffness = Eigen::Vector2d(8, 4);
  p.oscillation_hold_damping = Eigen::Vector2d(2, 1);
  p.yield_gain = 2;  // an oscillation is not yielded to
  Loop l(p);
  l.in.q << 0.25, -0.5, 0;
  ASSERT_TRUE(square_trips({{0.1, 10}, {0.25, -10}, {0.4, 10}}, 2, l));
  EXPECT_EQ(l.out.level, SafetyLevel::safe_stop);
  EXPECT_TRUE(l.out.oscillation_hold);
  EXPECT_FALSE(l.out.yielding);
  EXPECT_EQ(l.state.q_hold, Eigen::Vector3d(0.25, -0.5, 0));
  l.in.q << 0.28125, -0.46875, 0;
  l.in.dq << 0.5, -0.25, 0;
  l.in.gravity << 3, -1;
  l.cycle();
  // g + K_o (q_hold - q) - D_o dq: 3 - 0.25 - 1 = 1.75 and -1 - 0.125 + 0.25 = -0.875.
  EXPECT_EQ(l.out.tau, Eigen::Vector2d(1.75, -0.875));
  EXPECT_TRUE(l.out.oscillation_hold);
  l.in.q[0] += 0.0625;  // at the encoder's physical bound: still held
  l.cycle();
  EXPECT_TRUE(l.out.oscillation_hold);
  EXPECT_EQ(l.out.tau[0], 3 + 8 * (0.25 - 0.34375) - 1);
  l.in.q[0] = above(l.in.q[0] + 0.0625);  // just beyond it: the plain damped hold
  l.cycle();
  EXPECT_TRUE(l.active(FaultKind::encoder_jump));
  EXPECT_FALSE(l.out.oscillation_hold);
  EXPECT_EQ(l.out.tau, Eigen::Vector2d(3 - 4 * 0.5, -1 + 8 * 0.25));
  l.cycle();
  EXPECT_FALSE(l.out.oscillation_hold);  // for good
  l.supervisor.reset(l.state);
  EXPECT_FALSE(l.state.oscillation_hold);
  Loop v(p);  // a safe stop for any other fault is the plain damped hold
  v.in.dq << 2.5, 0, 0;
  v.cycle();
  EXPECT_EQ(v.out.level, SafetyLevel::safe_stop);
  EXPECT_FALSE(v.out.oscillation_hold);
}

// The corner f_o: the impedance (D_o s + D w_o) / (s + w_o). At a constant joint speed v from the
// trip on, its torque goes from D_o v to D v as v (D + (D_o - D) exp(-w_o t)), the step response
// of that impedance, which the element's first-order hold gives exactly at t = n dt, n the cycles
// since the trip. D_o (6, 5), D (4, 8): one joint's damping falls, the other's rises.
TEST(SafetySupervisor, OscillationHoldsCornerLetsASteadyMotionThrough) {
  auto p = oscillation_params(2);
  p.oscillation_hold_damping = Eigen::Vector2d(6, 5);
  p.oscillation_hold_corner_hz = 1;
  Loop l(p);
  ASSERT_TRUE(square_trips({{0.1, 10}, {0.25, -10}, {0.4, 10}}, 2, l));
  ASSERT_TRUE(l.out.oscillation_hold);
  l.in.dq << 0.5, -0.25, 0;
  for (int n = 1; n <= 2048; ++n) {
    l.cycle();
    const double decay = std::exp(-2 * M_PI * p.oscillation_hold_corner_hz * n * p.dt);
    ASSERT_NEAR(l.out.tau[0], -0.5 * (4 + (6 - 4) * decay), 1e-12) << n;
    ASSERT_NEAR(l.out.tau[1], 0.25 * (8 + (5 - 8) * decay), 1e-12) << n;
  }
  ASSERT_TRUE(l.out.oscillation_hold);
  // Its bounds: [0, oscillation_low_hz).
  for (double corner : {0.0, std::nextafter(1.5, 0.0)}) {
    p.oscillation_hold_corner_hz = corner;
    EXPECT_NO_THROW(exoctl::SafetySupervisor{p});
  }
  p.oscillation_hold_corner_hz = 1.5;
  expect_refused(p,
                 "oscillation_hold_corner_hz must be in [0, oscillation_low_hz = 1.5) Hz, got 1.5");
  p.oscillation_hold_corner_hz = std::nextafter(0.0, -1.0);
  expect_refused(
      p,
      "oscillation_hold_corner_hz must be in [0, oscillation_low_hz = 1.5) Hz, got -4.94066e-324");
}

TEST(SafetySupervisor, UpdateAndResetDoNotAllocate) {
  Loop l;
  l.in.tau_command << 20, -1;
  l.in.has_reference = true;
  l.in.x_reference << 0, 0, 0.5;
  Loop y(braking_params());
  set_yield_inputs(y);
  y.in.q << 0.75, -0.875, 0;  // inside the braking zones
  Loop o(oscillation_params(1));
  NoMallocScope scope;
  for (int k = 0; k < 400; ++k) {  // a 4 N sine at 4 Hz: the monitor trips into safe stop
    o.in.force.col(0) << 4 * std::sin(2 * M_PI * 4 * k / 1024.0), 0, 0;
    o.cycle();
  }
  for (int k = 0; k < 20; ++k) l.cycle();  // running -> degraded -> safe stop
  l.in.force(0, 0) = kNaN;
  l.cycle();
  l.in.q[0] = kNaN;  // -> emergency stop
  l.cycle();
  l.supervisor.reset(l.state);
  for (int k = 0; k < 70; ++k) l.cycle();  // the ring wraps
  for (int k = 0; k < 5; ++k) y.cycle();   // the yielding safe stop
  EXPECT_EQ(scope.allocations(), 0u);
  EXPECT_TRUE(y.out.yielding);
  EXPECT_EQ(l.out.level, SafetyLevel::emergency_stop);
  EXPECT_TRUE(o.active(FaultKind::interaction_oscillation));
}

// The supervised-step fuzz (benchmarks/supervisor_fuzz.hpp): every guarantee holds, and at least
// a quarter of the inputs are in each of running, degraded and safe stop.
TEST(SafetySupervisor, ShortFuzzKeepsEveryGuaranteeAndReachesEveryLevel) {
  auto p = params();
  p.oscillation_limit = 3;  // the monitor on (above the benign 1.5 N motion), hostile forces too
  p.yield_gain = 2;
  p.rom_stiffness = Eigen::Vector2d(8, 4);
  const exoctl::SafetySupervisor supervisor(p);
  const auto report = exoctl::fuzz::fuzz_supervisor(supervisor, 100000, 7);
  EXPECT_EQ(report.inputs, 100000u);
  for (const exoctl::fuzz::Guarantee& g : exoctl::fuzz::kGuarantees)
    EXPECT_EQ(report.*g.violations, 0u) << g.name;
  EXPECT_EQ(std::size(exoctl::fuzz::kGuarantees), 7u);  // every counter of FuzzReport's list
  EXPECT_LE(report.max_torque_ratio, 1.0);
  for (int level = 0; level < 3; ++level) EXPECT_GE(report.per_level[level], 25000u) << level;
  EXPECT_GT(report.per_level[3], 0u);
  EXPECT_GT(report.oscillation_hold, 0u);  // the oscillation's fault class reaches the hold (960)
}

}  // namespace
