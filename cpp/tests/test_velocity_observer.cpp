// VelocityObserver against the L-Exos model integrated independently (RK4 of pinocchio's ABA at
// a twentieth of the control period), and its error poles from the matrices of the recursion.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <limits>
#include <pinocchio/algorithm/aba.hpp>
#include <pinocchio/algorithm/frames.hpp>
#include <pinocchio/algorithm/jacobian.hpp>

#include "exoctl/kinematics.hpp"
#include "exoctl/pinocchio_ref.hpp"
#include "exoctl/velocity_observer.hpp"
#include "mjcf_model.hpp"
#include "no_malloc.hpp"

namespace {

using exoctl::kLExos;
using exoctl::testing::NoMallocScope;
constexpr double kDt = 3e-4;

// The torque the truth is driven by: a hold near gravity plus a sinusoid per joint, N m.
Eigen::VectorXd drive(double t) {
  Eigen::VectorXd tau(5);
  tau << 0.5 * std::sin(2 * M_PI * 1.3 * t), 8 + 1.5 * std::sin(2 * M_PI * 0.9 * t),
      0.4 * std::sin(2 * M_PI * 2.1 * t), 1.5 + 0.6 * std::sin(2 * M_PI * 1.7 * t), 0;
  return tau;
}

Eigen::Vector3d handle_force(double t) {
  return Eigen::Vector3d(1.0, -0.5, 2.0 + std::sin(2 * M_PI * 3 * t));
}

struct Truth {
  pinocchio::Model model;
  pinocchio::Data data;
  pinocchio::FrameIndex frame;
  Eigen::VectorXd unknown_acceleration;  // what the observer's model lacks, rad/s^2

  explicit Truth(const pinocchio::Model& m)
      : model(m),
        data(m),
        frame(m.getFrameId("handle_sensor")),
        unknown_acceleration(Eigen::VectorXd::Zero(m.nv)) {}

  Eigen::VectorXd acceleration(double t, const Eigen::VectorXd& q, const Eigen::VectorXd& v) {
    Eigen::Matrix<double, 6, Eigen::Dynamic> J =
        Eigen::Matrix<double, 6, Eigen::Dynamic>::Zero(6, model.nv);
    pinocchio::computeFrameJacobian(model, data, q, frame, pinocchio::LOCAL, J);
    const Eigen::VectorXd tau =
        drive(t) - model.damping.cwiseProduct(v) + J.topRows<3>().transpose() * handle_force(t);
    return pinocchio::aba(model, data, exoctl::as_ref(q), exoctl::as_ref(v), exoctl::as_ref(tau)) +
           unknown_acceleration;
  }

  // One control period of RK4 at dt / 20 (the torque held over it, as a device holds it).
  void advance(double t, Eigen::VectorXd& q, Eigen::VectorXd& v) {
    const double h = kDt / 20;
    for (int i = 0; i < 20; ++i) {
      const Eigen::VectorXd a1 = acceleration(t, q, v);
      const Eigen::VectorXd a2 = acceleration(t, q + h / 2 * v, v + h / 2 * a1);
      const Eigen::VectorXd a3 = acceleration(t, q + h / 2 * (v + h / 2 * a1), v + h / 2 * a2);
      const Eigen::VectorXd a4 = acceleration(t, q + h * (v + h / 2 * a2), v + h * a3);
      q += h * v + h * h / 6 * (a1 + a2 + a3);
      v += h / 6 * (a1 + 2 * a2 + 2 * a3 + a4);
    }
  }
};

struct Errors {
  double observer = 0;    // largest |v^ - v| after the first 0.5 s of 1 s, rad/s
  double difference = 0;  // the same for the backward difference (q_k - q_k-1) / dt
  double speed = 0;       // largest |v|
};

Errors run(const exoctl::VelocityObserver& observer, Truth& truth, bool tell_force) {
  exoctl::VelocityObserverState state(observer);
  Eigen::VectorXd q(5), v = Eigen::VectorXd::Zero(5), q_previous;
  q << 0.3, 0.4, 0.2, 1.2, 0.1;
  observer.reset(q, state);
  Errors errors;
  for (int k = 0; k < 3334; ++k) {
    const double t = k * kDt;
    observer.correct(q, state);
    if (t > 0.5) {
      errors.observer = std::max(errors.observer, (state.v - v).cwiseAbs().maxCoeff());
      errors.difference =
          std::max(errors.difference, ((q - q_previous) / kDt - v).cwiseAbs().maxCoeff());
      errors.speed = std::max(errors.speed, v.cwiseAbs().maxCoeff());
    }
    observer.predict(drive(t), tell_force ? handle_force(t) : Eigen::Vector3d::Zero(), state);
    q_previous = q;
    truth.advance(t, q, v);
  }
  return errors;
}

exoctl::VelocityObserver make(double bandwidth_hz, const std::string& frame = "handle_sensor") {
  return exoctl::VelocityObserver(exoctl::load_mjcf_model(kLExos), {kDt, bandwidth_hz, frame});
}

TEST(VelocityObserver, ErrorPolesAreWhereAsked) {
  const auto observer = make(10);
  const Eigen::Vector3d g = observer.gains();
  // Error e = x - x^ of (q, v, d) per joint: predict x <- A x, correct x <- (I - L C) x.
  Eigen::Matrix3d A, E;
  A << 1, kDt, kDt * kDt / 2, 0, 1, kDt, 0, 0, 1;
  const Eigen::Vector3d L(g[0], g[1] / kDt, 2 * g[2] / (kDt * kDt));
  E = (Eigen::Matrix3d::Identity() - L * Eigen::RowVector3d(1, 0, 0)) * A;
  const double p = std::exp(-2 * M_PI * 10 * kDt);
  // Characteristic polynomial z^3 - tr z^2 + m2 z - det = (z - p)^3.
  const double m2 = E(0, 0) * E(1, 1) - E(0, 1) * E(1, 0) + E(0, 0) * E(2, 2) - E(0, 2) * E(2, 0) +
                    E(1, 1) * E(2, 2) - E(1, 2) * E(2, 1);
  EXPECT_NEAR(E.trace(), 3 * p, 1e-12);
  EXPECT_NEAR(m2, 3 * p * p, 1e-12);
  EXPECT_NEAR(E.determinant(), p * p * p, 1e-12);
}

TEST(VelocityObserver, FollowsTheModelledArmWithoutLag) {
  const auto model = exoctl::load_mjcf_model(kLExos);
  Truth truth(model);
  const Errors errors = run(make(10), truth, true);
  std::printf("speed %g, observer %g, difference %g rad/s\n", errors.speed, errors.observer,
              errors.difference);
  // The backward difference lags by dt / 2 (a low-pass of it by more); the observer's residue
  // is its one-step prediction's error.
  EXPECT_GT(errors.speed, 1.0);
  EXPECT_LT(errors.observer, errors.difference / 10);
  // Not told of the handle force, the observer follows it only through d^ (at 10 Hz).
  Truth again(model);
  const Errors blind = run(make(10), again, false);
  std::printf("without the force: observer %g rad/s\n", blind.observer);
  EXPECT_GT(blind.observer, 10 * errors.observer);
}

TEST(VelocityObserver, AConstantModelErrorLeavesNoVelocityBias) {
  Truth truth(exoctl::load_mjcf_model(kLExos));
  truth.unknown_acceleration << 3, -5, 2, 4, 0.5;  // d^ takes it up
  const Errors errors = run(make(10), truth, true);
  std::printf("speed %g, observer %g, difference %g rad/s\n", errors.speed, errors.observer,
              errors.difference);
  EXPECT_LT(errors.observer, errors.difference / 10);
}

TEST(VelocityObserver, UpdatesDoNotAllocateAndSkipNonFiniteInputs) {
  const auto observer = make(10);
  exoctl::VelocityObserverState state(observer);
  Eigen::VectorXd q = Eigen::VectorXd::Constant(5, 0.3), tau = Eigen::VectorXd::Ones(5);
  observer.reset(q, state);
  NoMallocScope scope;
  observer.correct(q, state);
  observer.predict(tau, Eigen::Vector3d(1, 2, 3), state);
  EXPECT_EQ(scope.allocations(), 0u);
  const Eigen::VectorXd q_before = state.q, v_before = state.v;
  q[2] = std::numeric_limits<double>::quiet_NaN();
  observer.correct(q, state);  // a lost reading changes nothing
  EXPECT_EQ(state.q, q_before);
  EXPECT_EQ(state.v, v_before);
  tau[1] = std::numeric_limits<double>::infinity();
  observer.predict(tau, Eigen::Vector3d::Zero(), state);  // coasts on d^ alone
  EXPECT_TRUE(state.q.allFinite() && state.v.allFinite());
  EXPECT_EQ(state.v, v_before + kDt * state.disturbance);
}

TEST(VelocityObserver, RejectsBadParamsNamingThem) {
  EXPECT_THROW(
      {
        try {
          make(1 / (2 * M_PI * kDt));
        } catch (const std::invalid_argument& e) {
          EXPECT_STREQ(e.what(),
                       "bandwidth_hz must be below 1 / (2 pi dt) = 530.516 Hz, got 530.516");
          throw;
        }
      },
      std::invalid_argument);
  EXPECT_THROW(make(0), std::invalid_argument);
  EXPECT_THROW(
      {
        try {
          make(10, "no_such_site");
        } catch (const std::invalid_argument& e) {
          EXPECT_STREQ(e.what(), "force_frame: no frame 'no_such_site'");
          throw;
        }
      },
      std::invalid_argument);
}

}  // namespace
