#include <gtest/gtest.h>

#include <cstdlib>
#include <new>
#include <random>
#include <stdexcept>

#include "exoctl/kinematics.hpp"
#include "mjcf_model.hpp"
#include "no_malloc.hpp"

namespace {

using exoctl::kExoUl7;
using exoctl::kLExos;

Eigen::VectorXd random_configuration(const pinocchio::Model& model, std::mt19937& rng) {
  Eigen::VectorXd q(model.nq);
  for (int i = 0; i < model.nq; ++i) {
    std::uniform_real_distribution<double> u(model.lowerPositionLimit[i],
                                             model.upperPositionLimit[i]);
    q[i] = u(rng);
  }
  return q;
}

exoctl::Kinematics exo_kinematics() {
  return exoctl::Kinematics(
      exoctl::load_mjcf_model(kExoUl7),
      {{"end_effector", "upper_arm_sensor", "forearm_sensor", "handle_sensor"}});
}

// The guard itself must see an allocation, or a passing UpdateDoesNotAllocate proves nothing.
TEST(NoMallocScope, CountsAnAllocation) {
  exoctl::testing::NoMallocScope scope;
  void* volatile block = std::malloc(64);
  std::free(block);
  EXPECT_EQ(scope.allocations(), 1u);
}

// Each way to the heap counts once, with or without AddressSanitizer (which replaces the counter).
TEST(NoMallocScope, CountsCallocReallocAndNew) {
  exoctl::testing::NoMallocScope scope;
  void* volatile block = std::calloc(8, 8);
  EXPECT_EQ(scope.allocations(), 1u);
  block = std::realloc(block, 4096);
  EXPECT_EQ(scope.allocations(), 2u);
  std::free(block);
  void* volatile object = ::operator new(64);
  ::operator delete(object);
  EXPECT_EQ(scope.allocations(), 3u);
}

TEST(Kinematics, UpdateDoesNotAllocate) {
  const auto kinematics = exo_kinematics();
  exoctl::KinematicsState state(kinematics);
  std::mt19937 rng(1);
  const Eigen::VectorXd q = random_configuration(kinematics.model(), rng);
  kinematics.update(q, state);  // warm-up: nothing may be allocated lazily either
  exoctl::testing::NoMallocScope scope;
  for (int k = 0; k < 10; ++k) kinematics.update(q, state);
  EXPECT_EQ(scope.allocations(), 0u);
}

// Central differences of the forward kinematics against the geometric Jacobian, for the
// linear part (d p / dq) and the angular part (vee(dR R^T) / dq).
void expect_jacobian_matches_finite_differences(const std::string& path) {
  const auto model = exoctl::load_mjcf_model(path);
  const exoctl::Kinematics kinematics(model, {{"end_effector"}});
  exoctl::KinematicsState state(kinematics), plus(kinematics), minus(kinematics);
  std::mt19937 rng(7);
  const double h = 1e-6;
  for (int trial = 0; trial < 20; ++trial) {
    const Eigen::VectorXd q = random_configuration(model, rng);
    kinematics.update(q, state);
    for (int j = 0; j < model.nv; ++j) {
      Eigen::VectorXd qp = q, qm = q;
      qp[j] += h;
      qm[j] -= h;
      kinematics.update(qp, plus);
      kinematics.update(qm, minus);
      const Eigen::Vector3d dp = (plus.position_base[0] - minus.position_base[0]) / (2 * h);
      const Eigen::Matrix3d dR = (plus.rotation_base[0] - minus.rotation_base[0]) / (2 * h);
      const Eigen::Matrix3d w_hat = dR * state.rotation_base[0].transpose();
      const Eigen::Vector3d w(w_hat(2, 1), w_hat(0, 2), w_hat(1, 0));
      for (int r = 0; r < 3; ++r) {
        EXPECT_NEAR(state.jacobian_base[0](r, j), dp[r], 1e-8) << path << " column " << j;
        EXPECT_NEAR(state.jacobian_base[0](3 + r, j), w[r], 1e-8) << path << " column " << j;
      }
    }
  }
}

TEST(Kinematics, JacobianMatchesFiniteDifferencesExoUl7) {
  expect_jacobian_matches_finite_differences(kExoUl7);
}

TEST(Kinematics, JacobianMatchesFiniteDifferencesLExos) {
  expect_jacobian_matches_finite_differences(kLExos);
}

// Zero configuration of the EXO-UL7: arm hanging straight down from the shoulder centre,
// 0.28 + 0.27 + 0.09 m to the grip; the upper-arm sensor sits 0.05 m lateral (-y) and 0.16 m
// below the shoulder, its z axis pointing medially (+y).
TEST(Kinematics, ExoUl7ZeroConfigurationByHand) {
  const auto kinematics = exo_kinematics();
  exoctl::KinematicsState state(kinematics);
  kinematics.update(Eigen::VectorXd::Zero(7), state);
  EXPECT_LT((state.position_base[0] - Eigen::Vector3d(0, 0, -0.64)).norm(), 1e-12);
  EXPECT_LT((state.position_base[1] - Eigen::Vector3d(0, -0.05, -0.16)).norm(), 1e-12);
  EXPECT_LT((state.rotation_base[1].col(2) - Eigen::Vector3d(0, 1, 0)).norm(), 1e-12);
  // Elbow flexion (J4, axis -y at the elbow) moves the grip forward (+x) by 0.36 m per rad.
  EXPECT_NEAR(state.jacobian_base[0](0, 3), 0.36, 1e-12);
}

TEST(Kinematics, RejectsUnknownFrameNamingIt) {
  try {
    exoctl::Kinematics(exoctl::load_mjcf_model(kExoUl7), {{"no_such_site"}});
    FAIL() << "no exception";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("unknown frame 'no_such_site'"), std::string::npos);
  }
}

TEST(Kinematics, RejectsMissingFile) {
  EXPECT_THROW(exoctl::load_mjcf_model("/nonexistent/robot.xml"), std::invalid_argument);
}

}  // namespace
