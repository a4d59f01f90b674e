// Exact values by hand and allocation-free updates for every controller component.
#include <gtest/gtest.h>

#include <cmath>
#include <limits>

#include "exoctl/admittance.hpp"
#include "exoctl/baselines.hpp"
#include "exoctl/dynamics.hpp"
#include "exoctl/fusion.hpp"
#include "exoctl/kinematics.hpp"
#include "exoctl/pipeline.hpp"
#include "exoctl/sliding_mode.hpp"
#include "exoctl/task_pid.hpp"
#include "exoctl/time_base_generator.hpp"
#include "fixtures.hpp"
#include "mjcf_model.hpp"
#include "no_malloc.hpp"

namespace {

using exoctl::kExoUl7;
using exoctl::testing::exo_pipeline_params;
using exoctl::testing::kInf;
using exoctl::testing::kNaN;
using exoctl::testing::lexos_gains;
using exoctl::testing::no_bounds;
using exoctl::testing::NoMallocScope;

// Two sensors: one at (0, 0.1, 0) rotated 90 deg about z with a moment arm, one at the origin.
TEST(WrenchFusion, HandBuiltExample) {
  exoctl::WrenchFusion fusion(
      {Eigen::Vector2d(0.5, 2.0), Eigen::Vector2d(1.0, 3.0), {true, false}});
  Eigen::Matrix3Xd rotations(3, 6), positions(3, 2), forces(3, 2), torques(3, 2);
  rotations.leftCols<3>() << 0, -1, 0, 1, 0, 0, 0, 0, 1;  // Rz(90): x -> y
  rotations.rightCols<3>().setIdentity();
  positions << 0, 0, 0.1, 0, 0, 0;
  forces << 2, 0, 0, 1, 0, 0;  // sensor 1: 2 N along its x (base y); sensor 2: 1 N along base y
  torques << 0, 0, 0, 0, 0.5, 0.2;  // sensor 1 none; sensor 2 (0, 0.5, 0.2)... column-wise below
  torques.col(0) << 0.1, 0, 0;      // sensor 1: 0.1 N m about its x (base y)
  torques.col(1) << 0, 0, 0.2;
  Eigen::Matrix<double, 6, 1> wrench;
  NoMallocScope scope;
  fusion.update(rotations, positions, forces, torques, Eigen::Vector3d::Zero(), wrench);
  EXPECT_EQ(scope.allocations(), 0u);
  // f_0 = 0.5 (0, 2, 0) + 2 (0, 1, 0) = (0, 3, 0).
  // tau_1 = R (0.1, 0, 0) + (0, 0.1, 0) x (0, 2, 0) = (0, 0.1, 0); tau_2 = (0, 0, 0.2).
  // tau_0 = 1 (0, 0.1, 0) + 3 (0, 0, 0.2) = (0, 0.1, 0.6).
  Eigen::Matrix<double, 6, 1> expected;
  expected << 0, 3, 0, 0, 0.1, 0.6;
  EXPECT_LT((wrench - expected).norm(), 1e-15);
  // About the point (0, 0.1, 0) sensor 1's moment arm vanishes and sensor 2 is not affected.
  fusion.update(rotations, positions, forces, torques, Eigen::Vector3d(0, 0.1, 0), wrench);
  expected << 0, 3, 0, 0, 0.1, 0.6;
  EXPECT_LT((wrench - expected).norm(), 1e-15);
  positions.col(0) << 0.2, 0, 0;  // arm (0.2, 0, 0) x (0, 2, 0) = (0, 0, 0.4) -> tau_0 z += 0.4
  fusion.update(rotations, positions, forces, torques, Eigen::Vector3d::Zero(), wrench);
  expected << 0, 3, 0, 0, 0.1, 1.0;
  EXPECT_LT((wrench - expected).norm(), 1e-15);
}

TEST(WrenchFusion, RejectsMismatchedWeights) {
  EXPECT_THROW(
      exoctl::WrenchFusion({Eigen::Vector2d(1, 1), Eigen::Vector3d(1, 1, 1), {true, true}}),
      std::invalid_argument);
}

// One axis, f = 2 constant, B = 1, D = 0.5, M = 0: Tustin of B/s + D/s^2 on a step sampled at
// t = 0, dt, 2 dt ... with f(-dt) = 0 gives x_k = B f (k + 1/2) dt + D f ((k + 1/2) dt)^2 / 2
// + D f dt^2 / 8, the closed form shifted by half a sample (trapezoid of the step's first edge).
TEST(PidAdmittance, StepResponseByHand) {
  const double dt = 1e-3, f = 2.0;
  exoctl::PidAdmittance admittance({dt, Eigen::VectorXd::Constant(1, 1.0),
                                    Eigen::VectorXd::Constant(1, 0.5), Eigen::VectorXd::Zero(1), 20,
                                    no_bounds(1)});
  exoctl::PidAdmittanceState state(1);
  exoctl::ReferenceOutput output(1);
  admittance.reset(Eigen::VectorXd::Zero(1), state);
  const Eigen::VectorXd force = Eigen::VectorXd::Constant(1, f);
  NoMallocScope scope;
  for (int k = 0; k < 1000; ++k) {
    admittance.update(force, state, output);
    const double t = (k + 0.5) * dt;
    const double expected = 1.0 * f * t + 0.5 * f * t * t / 2 + 0.5 * f * dt * dt / 8;
    ASSERT_NEAR(output.x_desired[0], expected, 1e-12) << k;
  }
  EXPECT_EQ(scope.allocations(), 0u);
}

TEST(PidAdmittance, BoundsAndDeadband) {
  const double dt = 1e-3;
  exoctl::ReferenceBounds bounds{
      Eigen::VectorXd::Constant(1, 0.5), Eigen::VectorXd::Constant(1, 0.1),
      Eigen::VectorXd::Constant(1, -1.0), Eigen::VectorXd::Constant(1, 0.05)};
  exoctl::PidAdmittance admittance({dt, Eigen::VectorXd::Constant(1, 1.0),
                                    Eigen::VectorXd::Constant(1, 1.0), Eigen::VectorXd::Zero(1), 20,
                                    bounds});
  exoctl::PidAdmittanceState state(1);
  exoctl::ReferenceOutput output(1);
  admittance.reset(Eigen::VectorXd::Zero(1), state);
  // Inside the deadband nothing moves.
  admittance.update(Eigen::VectorXd::Constant(1, 0.4), state, output);
  EXPECT_EQ(output.x_desired[0], 0.0);
  EXPECT_EQ(output.xdot_desired[0], 0.0);
  // A large force: the velocity saturates at 0.1 m/s ...
  admittance.update(Eigen::VectorXd::Constant(1, 10.5), state, output);
  EXPECT_EQ(output.xdot_desired[0], 0.1);
  EXPECT_TRUE(output.at_bound);
  // ... and the reference stops at the workspace bound with the integrator held.
  for (int k = 0; k < 2000; ++k)
    admittance.update(Eigen::VectorXd::Constant(1, 10.5), state, output);
  EXPECT_EQ(output.x_desired[0], 0.05);
  EXPECT_EQ(output.xdot_desired[0], 0.0);
  const double held = state.force_integral[0];
  admittance.update(Eigen::VectorXd::Constant(1, 10.5), state, output);
  EXPECT_EQ(state.force_integral[0], held);
}

// A non-finite force, and (found by fuzzing, benchmarks/fuzz/regressions/pid_admittance) a finite
// force so large that the filtered derivative overflows (1e308 N: gain ~250 /s), which gave a NaN
// reference for good, are faults that leave the state untouched.
TEST(PidAdmittance, AForceTooLargeToIntegrateIsAFault) {
  for (const Eigen::Vector2d& bad : {Eigen::Vector2d(kNaN, 1), Eigen::Vector2d(1, 1e308)}) {
    SCOPED_TRACE(bad.transpose());
    exoctl::PidAdmittance admittance({1e-3, Eigen::VectorXd::Ones(2), Eigen::VectorXd::Ones(2),
                                      Eigen::VectorXd::Ones(2), 20, no_bounds(2)});
    exoctl::PidAdmittanceState state(2);
    exoctl::ReferenceOutput output(2);
    admittance.reset(Eigen::Vector2d(0.3, 0.4), state);
    admittance.update(Eigen::Vector2d(1, 1), state, output);
    const Eigen::VectorXd before = state.x_desired, integral = state.force_integral;
    admittance.update(bad, state, output);
    EXPECT_TRUE(output.fault);
    EXPECT_EQ(state.x_desired, before);
    EXPECT_EQ(state.force_integral, integral);
    EXPECT_EQ(output.xdot_desired, Eigen::Vector2d::Zero());
    admittance.update(Eigen::Vector2d(1, 1e300), state, output);  // derivative 2.5e302: finite
    EXPECT_FALSE(output.fault);
    EXPECT_TRUE(output.x_desired.allFinite());
  }
}

void expect_admittance_refused(const exoctl::PidAdmittanceParams& p, const std::string& message) {
  try {
    exoctl::PidAdmittance{p};
    FAIL() << "accepted; expected: " << message;
  } catch (const std::invalid_argument& e) {
    EXPECT_EQ(std::string(e.what()), message);
  }
}

TEST(PidAdmittance, RejectsBadParamsNamingThem) {
  expect_admittance_refused({1e-3, Eigen::VectorXd::Ones(6), Eigen::VectorXd::Ones(5),
                             Eigen::VectorXd::Ones(6), 20, no_bounds(6)},
                            "D must have 6 entries, got 5");
  expect_admittance_refused(
      {1e-3, Eigen::VectorXd::Ones(1), Eigen::VectorXd::Ones(1), Eigen::VectorXd::Ones(1), 600,
       no_bounds(1)},
      "derivative_cutoff_hz must be below the Nyquist frequency 500 Hz, got 600");
}

// Found by fuzzing (benchmarks/fuzz/regressions/impedance_filter): two samples of 1e308 N sum to
// an infinite drive, which gave a NaN reference for good.
TEST(ImpedanceFilter, AForceTooLargeToIntegrateIsAFault) {
  exoctl::ImpedanceFilter filter({1e-3, Eigen::VectorXd::Constant(1, 1.0),
                                  Eigen::VectorXd::Constant(1, 20.0),
                                  Eigen::VectorXd::Constant(1, 100.0), no_bounds(1)});
  exoctl::ImpedanceFilterState state(1);
  exoctl::ReferenceOutput output(1);
  filter.reset(Eigen::VectorXd::Constant(1, 0.2), state);
  filter.update(Eigen::VectorXd::Constant(1, 1e308), state, output);
  EXPECT_FALSE(output.fault);
  EXPECT_TRUE(output.x_desired.allFinite());
  const Eigen::VectorXd offset = state.offset, velocity = state.velocity;
  filter.update(Eigen::VectorXd::Constant(1, 1e308), state, output);
  EXPECT_TRUE(output.fault);
  EXPECT_EQ(state.offset, offset);
  EXPECT_EQ(state.velocity, velocity);
}

TEST(ImpedanceFilter, StaticGainAndNoAllocation) {
  // A constant force settles at f / D_i.
  exoctl::ImpedanceFilter filter({1e-3, Eigen::VectorXd::Constant(1, 1.0),
                                  Eigen::VectorXd::Constant(1, 20.0),
                                  Eigen::VectorXd::Constant(1, 100.0), no_bounds(1)});
  exoctl::ImpedanceFilterState state(1);
  exoctl::ReferenceOutput output(1);
  filter.reset(Eigen::VectorXd::Constant(1, 0.2), state);
  const Eigen::VectorXd force = Eigen::VectorXd::Constant(1, 5.0);
  NoMallocScope scope;
  for (int k = 0; k < 5000; ++k) filter.update(force, state, output);
  EXPECT_EQ(scope.allocations(), 0u);
  EXPECT_NEAR(output.x_desired[0], 0.2 + 5.0 / 100.0, 1e-12);
  EXPECT_NEAR(output.xdot_desired[0], 0.0, 1e-12);
}

TEST(TimeBaseGenerator, ErrorAtConvergenceTime) {
  exoctl::TimeBaseGenerator tbg({0.8, 1.5, 0.01});
  EXPECT_DOUBLE_EQ(tbg.xi(0.8), 1.0);
  EXPECT_DOUBLE_EQ(tbg.xi(0.4), 0.5);  // 10/8 - 15/16 + 6/32
  EXPECT_NEAR(tbg.error_ratio(0.8), std::pow(0.01 / 1.01, 1.5), 1e-15);
  // Integrate edot = -alpha(t) e with RK4 and compare with the closed form at t_b.
  double e = 1.0;
  const double h = 1e-5;
  for (int k = 0; k < 80000; ++k) {
    const double t = k * h;
    const double k1 = -tbg.alpha(t) * e;
    const double k2 = -tbg.alpha(t + h / 2) * (e + h / 2 * k1);
    const double k3 = -tbg.alpha(t + h / 2) * (e + h / 2 * k2);
    const double k4 = -tbg.alpha(t + h) * (e + h * k3);
    e += h / 6 * (k1 + 2 * k2 + 2 * k3 + k4);
  }
  EXPECT_NEAR(e, std::pow(0.01 / 1.01, 1.5), 1e-9);
}

// Pose task on a 7-joint arm: u = J^T (Kp xt + xi + Kd xt_dot) by hand with J = identity-like.
TEST(TaskSpacePid, OutputByHandAndAntiWindup) {
  exoctl::TaskSpacePidParams p;
  p.dt = 0.01;
  p.task = exoctl::TaskKind::Position;  // 3 rows, 3 joints: no augmentation
  p.Kp = Eigen::Vector3d(100, 200, 300);
  p.Ki = Eigen::Vector3d(10, 10, 10);
  p.Kd = Eigen::Vector3d(1, 2, 3);
  p.integral_limit = Eigen::Vector3d(kInf, kInf, 0.015);
  p.torque_limit = Eigen::Vector3d(50, 50, 50);
  exoctl::TaskSpacePid pid(3, p);
  auto state = pid.make_state();
  auto output = pid.make_output();
  exoctl::TaskSpacePidInput in(3);
  in.jacobian.topRows<3>() << 2, 0, 0, 0, 1, 0, 0, 0, 1;
  in.position << 0.1, 0.2, 0.3;
  in.position_desired << 0.11, 0.19, 0.32;
  in.dq << 0.5, 0, -1;
  in.twist_desired << 0.2, 0, 0, 0, 0, 0;
  NoMallocScope scope;
  pid.update(in, state, output);
  EXPECT_EQ(scope.allocations(), 0u);
  // xt = (0.01, -0.01, 0.02); xt_dot = v_d - J dq = (0.2 - 1, 0, 1);
  // xi = dt Ki xt = (0.001, -0.001, 0.002), the last clamped to 0.015 -> unchanged;
  // u_x = (1 + 0.001 - 0.8, -2 - 0.001, 6 + 0.002 + 3); tau = J^T u_x = (2 u_x0, u_x1, u_x2).
  EXPECT_NEAR(output.tau[0], 2 * (1.0 + 0.001 - 0.8), 1e-12);
  EXPECT_NEAR(output.tau[1], -2.0 - 0.001, 1e-12);
  EXPECT_NEAR(output.tau[2], 9.0 + 0.002, 1e-12);
  for (int k = 0; k < 100; ++k) pid.update(in, state, output);
  EXPECT_DOUBLE_EQ(state.integral[2], 0.015);
  // Saturation: a huge error clamps tau at 50. Eq. (19) (the default) keeps integrating; the
  // labelled anti-windup option freezes every integral while the last torque was clamped.
  in.position_desired << 10, 0.19, 0.32;
  auto windup_state = state;
  pid.update(in, state, output);
  EXPECT_TRUE(output.flags.saturated);
  EXPECT_EQ(output.tau[0], 50.0);
  const double before = state.integral[0];
  pid.update(in, state, output);
  EXPECT_NEAR(state.integral[0] - before, 0.01 * 10 * (10 - 0.1), 1e-12);
  p.anti_windup = true;
  exoctl::TaskSpacePid frozen(3, p);
  frozen.update(in, windup_state, output);
  EXPECT_TRUE(output.flags.saturated);
  const double held = windup_state.integral[0];
  frozen.update(in, windup_state, output);
  EXPECT_EQ(windup_state.integral[0], held);
}

TEST(TaskSpacePid, NonFiniteInputGivesZeroTorque) {
  exoctl::TaskSpacePidParams p;
  p.dt = 1e-3;
  p.Kp = p.Kd = p.Ki = Eigen::VectorXd::Ones(7);
  p.integral_limit = Eigen::VectorXd::Constant(7, kInf);
  p.torque_limit = Eigen::VectorXd::Constant(7, 10);
  p.augmentation.b = Eigen::VectorXd::Unit(7, 6);
  exoctl::TaskSpacePid pid(7, p);
  auto state = pid.make_state();
  auto output = pid.make_output();
  exoctl::TaskSpacePidInput in(7);
  in.jacobian.setRandom();
  in.dq.setOnes();
  pid.update(in, state, output);
  const Eigen::VectorXd integral = state.integral;
  in.wrench[4] = kInf;
  pid.update(in, state, output);
  EXPECT_TRUE(output.flags.fault);
  EXPECT_EQ(output.tau, Eigen::VectorXd::Zero(7));
  EXPECT_EQ(state.integral, integral);
}

TEST(AugmentedTaskSpace, NullRowIsOrthogonalAndDampedNearSingularity) {
  const auto model = exoctl::load_mjcf_model(kExoUl7);
  exoctl::Kinematics kinematics(model, {{"end_effector"}});
  exoctl::KinematicsState ks(kinematics);
  Eigen::VectorXd q(7);
  q << 0.3, 0.5, 0.2, 1.2, 0.1, 0.2, -0.1;
  kinematics.update(q, ks);
  exoctl::AugmentedTaskSpace augmented(6, 7, {Eigen::VectorXd::Ones(7), 1e-3, 0.05});
  exoctl::AugmentedTaskSpaceState state(6, 7);
  exoctl::AugmentedTaskSpaceOutput output(7);
  NoMallocScope scope;
  augmented.update(ks.jacobian_base[0], state, output);
  EXPECT_EQ(scope.allocations(), 0u);
  EXPECT_LT((ks.jacobian_base[0] * output.null_row).norm(), 1e-12);
  EXPECT_EQ(output.damping, 0.0);
  EXPECT_GT(std::abs(output.jacobian.determinant()), 1e-6);
  // Elbow straight: J_1 loses rank, w = 0, the inverse is damped by lambda_max^2.
  q[3] = 0.0;
  kinematics.update(q, ks);
  augmented.update(ks.jacobian_base[0], state, output);
  EXPECT_LT(output.manipulability, 1e-9);
  const double ratio = 1 - output.manipulability / 1e-3;
  EXPECT_NEAR(output.damping, 0.05 * 0.05 * ratio * ratio, 1e-18);
  EXPECT_TRUE(output.jacobian.allFinite());
}

TEST(SlidingMode, FirstStepByHand) {
  exoctl::SlidingModeForcePosition smc(2, lexos_gains(2));
  exoctl::SlidingModeState state(2);
  exoctl::SlidingModeOutput output(2);
  exoctl::SlidingModeInput in(2);
  in.q << 0.1, -0.2;
  in.dq << 0.5, 0.0;
  in.q_desired << 0.0, 0.0;
  in.lambda = 3.0;
  in.lambda_desired = 2.5;
  in.constraint_jacobian << 0.6, 0.8;  // |J_phi| = 1
  NoMallocScope scope;
  smc.update(in, state, output);
  EXPECT_EQ(scope.allocations(), 0u);
  // t = t0: S_dp = S_p, S_qp = 0, sgn(0) = 0. Delta_F = dt * 0.5, Delta_F2 = dt * Delta_F, and
  // S_dF = S_F(t0) = Delta_F + alpha_2 Delta_F2 (15), so S_qF = 0, sgn(0) = 0 and S_vF = 0.
  const double dt = 3e-4, dF = dt * 0.5, dF2 = dt * dF;
  const double S_F0 = dF + 4 * dF2;
  EXPECT_DOUBLE_EQ(output.S_F, S_F0);
  EXPECT_DOUBLE_EQ(output.S_dF, S_F0);
  EXPECT_EQ(output.S_qF, 0.0);
  EXPECT_EQ(output.S_vF, 0.0);
  // qdot_r = Q (-alpha1 dq_err + S_p) + beta J_phi^T S_vF with S_p = dq + alpha1 dq_err:
  // Q dq, dq = (0.5, 0): J_phi dq = 0.3 -> Q dq = (0.5, 0) - 0.3 (0.6, 0.8) = (0.32, -0.24).
  EXPECT_LT((output.qdot_r - Eigen::Vector2d(0.32, -0.24)).norm(), 1e-14);
  // (9): S_r = Q S_vp - beta J_phi^T S_vF = 0 at t0; it leaves out J_phi dq = 0.3.
  EXPECT_LT(output.S_r.norm(), 1e-15);
  const double command = -2.5 + 3.1 * (dF + 4 * dF2);
  EXPECT_LT((output.tau - Eigen::Vector2d(0.6, 0.8) * command).norm(), 1e-12);

  // One sample later, rho_1 acts: S_dF = S_F(t0) exp(-rho_1 dt), and S_qF > 0 with it.
  in.time = dt;
  smc.update(in, state, output);
  const double dF_1 = 2 * dF, dF2_1 = dF2 + dt * dF_1;
  const double S_qF_1 = dF_1 + 4 * dF2_1 - S_F0 * std::exp(-200 * dt);
  EXPECT_DOUBLE_EQ(output.S_dF, S_F0 * std::exp(-200 * dt));
  EXPECT_NEAR(output.S_qF, S_qF_1, 1e-18);
  EXPECT_NEAR(output.S_vF, S_qF_1 + 0.01 * dt, 1e-18);  // sgn(S_qF) = 1
  exoctl::SlidingModeParams slow = lexos_gains(2);
  slow.rho_force = 1;
  exoctl::SlidingModeForcePosition smc_slow(2, slow);
  exoctl::SlidingModeState state_slow(2);
  exoctl::SlidingModeOutput output_slow(2);
  in.time = 0;
  smc_slow.update(in, state_slow, output_slow);
  in.time = dt;
  smc_slow.update(in, state_slow, output_slow);
  EXPECT_NEAR(output_slow.S_qF, dF_1 + 4 * dF2_1 - S_F0 * std::exp(-dt), 1e-18);
  EXPECT_GT((output_slow.tau - output.tau).norm(), 1e-4);
}

TEST(SlidingMode, EngageStartsFromTheGivenTorque) {
  exoctl::SlidingModeParams p = lexos_gains(2);
  p.gamma1 << 0.5, 0.25;
  p.gamma2 = 0.5;
  exoctl::SlidingModeForcePosition smc(2, p);
  exoctl::SlidingModeState state(2);
  exoctl::SlidingModeOutput output(2);
  exoctl::SlidingModeInput in(2);
  in.q << 0.1, -0.2;
  in.dq << 0.5, 0.0;
  in.lambda = 2.5;
  in.lambda_desired = 2.5;
  in.constraint_jacobian << 0.6, 0.8;     // |J_phi| = 1: the J_phi part of a torque is its force
  const Eigen::Vector2d hold(4.0, -3.0);  // J.hold = 0: all of it along the surface
  NoMallocScope scope;
  smc.engage(hold, in.constraint_jacobian, 2.5, state);
  smc.update(in, state, output);
  EXPECT_EQ(scope.allocations(), 0u);
  // At t0 every surface is zero and lambda = lambda_d: the command is the given torque.
  EXPECT_LT((output.tau - hold).norm(), 1e-12);
  // By hand (|J_phi| = 1, K_d = 10): -K_d w + I v = hold + 2.5 J_phi with J.w = 0, so
  // I = J.(hold + 2.5 J) / K_d / (gamma_2 (beta + eta / K_d)) = 0.25 / (0.5 * 1.11) and
  // w = (I v - hold - 2.5 J) / K_d with v = gamma_2 (beta K_d + eta) J = 0.5 * 11.1 J.
  const double I = 0.25 / (0.5 * 1.11);
  EXPECT_NEAR(state.sign_integral_force, I, 1e-14);
  const Eigen::Vector2d J(0.6, 0.8);
  const Eigen::Vector2d w = (I * 0.5 * 11.1 * J - hold - 2.5 * J) / 10;
  EXPECT_NEAR(J.dot(w), 0.0, 1e-14);
  EXPECT_NEAR(0.5 * state.sign_integral_position[0], w[0], 1e-14);
  EXPECT_NEAR(0.25 * state.sign_integral_position[1], w[1], 1e-14);
}

TEST(SlidingMode, NonFiniteOrOutOfOrderTimeGivesZeroTorque) {
  exoctl::SlidingModeForcePosition smc(2, lexos_gains(2));
  exoctl::SlidingModeState state(2);
  exoctl::SlidingModeOutput output(2);
  exoctl::SlidingModeInput in(2);
  in.time = 1.0;
  in.q << 0.1, 0.1;
  in.constraint_jacobian << 1, 0;
  smc.update(in, state, output);
  in.q[1] = kNaN;
  smc.update(in, state, output);
  EXPECT_TRUE(output.flags.fault);
  EXPECT_EQ(output.tau, Eigen::Vector2d::Zero());
  in.q[1] = 0.1;
  in.time = 0.5;  // before t0
  smc.update(in, state, output);
  EXPECT_TRUE(output.flags.fault);
}

TEST(Baselines, JointPdGravityByHand) {
  exoctl::JointPdGravity pd(
      {Eigen::Vector2d(100, 50), Eigen::Vector2d(10, 5), Eigen::Vector2d(20, 3)});
  exoctl::JointPdGravityInput in(2);
  exoctl::JointPdGravityOutput out(2);
  in.q << 0.1, 0.2;
  in.q_desired << 0.2, 0.1;
  in.dq << 1, 0;
  in.gravity << 1.5, -0.5;
  NoMallocScope scope;
  pd.update(in, out);
  EXPECT_EQ(scope.allocations(), 0u);
  EXPECT_NEAR(out.tau[0], 100 * 0.1 - 10 + 1.5, 1e-12);
  EXPECT_EQ(out.tau[1], -3.0);  // 50 * -0.1 - 0.5 = -5.5, saturated at 3
  EXPECT_TRUE(out.flags.saturated);
}

TEST(Dynamics, UpdatesDoNotAllocate) {
  exoctl::Dynamics dynamics(exoctl::load_mjcf_model(kExoUl7));
  exoctl::DynamicsState state(dynamics);
  const Eigen::VectorXd q = Eigen::VectorXd::Constant(7, 0.3), dq = Eigen::VectorXd::Ones(7);
  dynamics.gravity(q, state);
  NoMallocScope scope;
  dynamics.gravity(q, state);
  dynamics.mass_matrix(q, state);
  dynamics.nonlinear(q, dq, state);
  EXPECT_EQ(scope.allocations(), 0u);
  EXPECT_LT((state.mass - state.mass.transpose()).norm(), 1e-15);
}

TEST(ModelImpedance, UpdateDoesNotAllocate) {
  const auto model = exoctl::load_mjcf_model(kExoUl7);
  exoctl::ModelImpedanceParams p;
  p.dt = 1e-3;
  p.M = Eigen::VectorXd::Ones(7);
  p.B = Eigen::VectorXd::Constant(7, 20);
  p.D = Eigen::VectorXd::Constant(7, 100);
  p.torque_limit = Eigen::VectorXd::Constant(7, 40);
  p.augmentation.b = Eigen::VectorXd::Unit(7, 6);
  exoctl::ModelImpedance impedance(7, p);
  exoctl::ModelImpedanceState state(6, 7);
  exoctl::ModelImpedanceOutput output(7);
  exoctl::ModelImpedanceInput in(7);
  exoctl::Kinematics kinematics(model, {{"end_effector"}});
  exoctl::KinematicsState ks(kinematics);
  const Eigen::VectorXd q = Eigen::VectorXd::Constant(7, 0.4);
  kinematics.update(q, ks);
  in.jacobian = ks.jacobian_base[0];
  in.position = ks.position_base[0];
  in.rotation = ks.rotation_base[0];
  in.position_desired = in.position + Eigen::Vector3d(0.01, 0, 0);
  in.rotation_desired = in.rotation;
  NoMallocScope scope;
  impedance.update(in, state, output);
  EXPECT_EQ(scope.allocations(), 0u);
  EXPECT_FALSE(output.flags.fault);
  EXPECT_TRUE(output.tau.allFinite());
}

TEST(TaskSpacePipeline, UpdateDoesNotAllocateAndFailsSafe) {
  const auto model = exoctl::load_mjcf_model(kExoUl7);
  exoctl::TaskSpacePipeline pipeline(model, exo_pipeline_params(true));
  exoctl::TaskSpacePipelineState state(pipeline);
  exoctl::TaskSpacePipelineOutput output(pipeline);
  const Eigen::VectorXd q = Eigen::VectorXd::Constant(7, 0.4), dq = Eigen::VectorXd::Zero(7);
  Eigen::Matrix3Xd forces = Eigen::Matrix3Xd::Ones(3, 3), torques = Eigen::Matrix3Xd::Zero(3, 3);
  pipeline.reset(q, state);
  pipeline.update(q, dq, forces, torques, state, output);
  {
    NoMallocScope scope;
    for (int k = 0; k < 10; ++k) pipeline.update(q, dq, forces, torques, state, output);
    EXPECT_EQ(scope.allocations(), 0u);
  }
  EXPECT_FALSE(output.fault);
  forces(1, 2) = kNaN;
  pipeline.update(q, dq, forces, torques, state, output);
  EXPECT_TRUE(output.fault);
  EXPECT_EQ(output.tau, Eigen::VectorXd::Zero(7));
}

}  // namespace
