// Certifier (certify.hpp): allocation-free evaluate(), and M_x, g_x, k_g against independent
// computations from pinocchio's crba / gravity and the augmented Jacobian of task_space.hpp.
#include <gtest/gtest.h>

#include <Eigen/Dense>
#include <pinocchio/algorithm/crba.hpp>
#include <pinocchio/algorithm/rnea.hpp>

#include "exoctl/certify.hpp"
#include "exoctl/kinematics.hpp"
#include "exoctl/pinocchio_ref.hpp"
#include "exoctl/task_space.hpp"
#include "mjcf_model.hpp"
#include "no_malloc.hpp"

namespace {

using exoctl::kExoUl7;

exoctl::CertifierParams exo_params(const pinocchio::Model& model) {
  Eigen::VectorXd b(7);
  b << 0.66, -0.07, 0.1, 0.0, -0.59, -0.45, 0.0;
  return {"end_effector",        {0, 1, 2, 3, 4, 5},
          {0, 1, 2, 3, 4, 5, 6}, Eigen::VectorXd::Zero(model.nq),
          {b, 1e-3, 0.05},       1e-6};
}

// J (7 x 7), M_x and g_x at q from Kinematics + AugmentedTaskSpace + pinocchio, by dense inverse.
void reference(const pinocchio::Model& model, const exoctl::CertifierParams& p,
               const Eigen::VectorXd& q, Eigen::MatrixXd& J, Eigen::MatrixXd& Mx,
               Eigen::VectorXd& gx) {
  exoctl::Kinematics kinematics(model, {{p.frame}});
  exoctl::KinematicsState ks(kinematics);
  kinematics.update(q, ks);
  exoctl::AugmentedTaskSpace aug(6, 7, p.augmentation);
  exoctl::AugmentedTaskSpaceState as(6, 7);
  exoctl::AugmentedTaskSpaceOutput ao(7);
  aug.update(ks.jacobian_base[0], as, ao);
  J = ao.jacobian;
  pinocchio::Data data(model);
  pinocchio::crba(model, data, exoctl::as_ref(q), pinocchio::Convention::WORLD);
  Eigen::MatrixXd M = data.M.selfadjointView<Eigen::Upper>();
  const Eigen::MatrixXd Jinv = J.inverse();
  Mx = Jinv.transpose() * M * Jinv;
  gx = Jinv.transpose() * pinocchio::computeGeneralizedGravity(model, data, exoctl::as_ref(q));
}

TEST(Certifier, MatchesDenseComputationAndAllocatesNothing) {
  const pinocchio::Model model = exoctl::load_mjcf_model(kExoUl7);
  const auto params = exo_params(model);
  exoctl::Certifier certifier(model, params);
  exoctl::CertifierState state(certifier);
  exoctl::CertifierSample sample;
  Eigen::VectorXd q(7), u(7);
  q << 0.3, 0.8, -0.2, 1.2, 0.4, 0.3, -0.1;
  u << 1, -2, 0.5, 0.3, -1, 0.7, 0.2;
  u.normalize();
  certifier.evaluate(q, u, state, sample);
  {
    exoctl::testing::NoMallocScope scope;
    certifier.evaluate(q, u, state, sample);
    EXPECT_EQ(scope.allocations(), 0u);
  }
  Eigen::MatrixXd J, Mx;
  Eigen::VectorXd gx;
  reference(model, params, q, J, Mx, gx);
  Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd> eig(Mx);
  EXPECT_NEAR(sample.lambda_min, eig.eigenvalues()[0], 1e-9 * eig.eigenvalues()[0]);
  EXPECT_NEAR(sample.lambda_max, eig.eigenvalues()[6], 1e-9 * eig.eigenvalues()[6]);
  EXPECT_NEAR(sample.max_abs_entry, Mx.cwiseAbs().maxCoeff(), 1e-9 * Mx.cwiseAbs().maxCoeff());
  Eigen::JacobiSVD<Eigen::MatrixXd> svd(J);
  EXPECT_NEAR(sample.sigma_min_J, svd.singularValues()[6], 1e-9);

  // k_g: spectral norm of (dg_x/dq) J^-1 by central differences of the dense g_x.
  Eigen::MatrixXd G(7, 7);
  const double h = 1e-5;
  const Eigen::MatrixXd Jinv = J.inverse();
  for (int j = 0; j < 7; ++j) {
    Eigen::MatrixXd Jp, Mp, Jm, Mm;
    Eigen::VectorXd gp, gm;
    reference(model, params, q + h * Jinv.col(j), Jp, Mp, gp);
    reference(model, params, q - h * Jinv.col(j), Jm, Mm, gm);
    G.col(j) = (gp - gm) / (2 * h);
  }
  const double kg = Eigen::JacobiSVD<Eigen::MatrixXd>(G).singularValues()[0];
  EXPECT_NEAR(sample.lipschitz_g, kg, 1e-4 * kg);
}

TEST(Certifier, RejectsBadParameters) {
  const pinocchio::Model model = exoctl::load_mjcf_model(kExoUl7);
  auto params = exo_params(model);
  params.joints = {0, 1, 2, 3, 4};
  EXPECT_THROW(exoctl::Certifier(model, params), std::invalid_argument);
  params = exo_params(model);
  params.task_rows = {0, 1, 7};
  EXPECT_THROW(exoctl::Certifier(model, params), std::invalid_argument);
  params = exo_params(model);
  params.q_fixed = Eigen::VectorXd::Zero(3);
  EXPECT_THROW(exoctl::Certifier(model, params), std::invalid_argument);
}

}  // namespace
