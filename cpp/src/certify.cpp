#include "exoctl/certify.hpp"

#include <algorithm>
#include <cmath>
#include <pinocchio/algorithm/crba.hpp>
#include <pinocchio/algorithm/rnea.hpp>
#include <thread>

#include "exoctl/params.hpp"
#include "exoctl/pinocchio_ref.hpp"

namespace exoctl {

namespace {

Kinematics make_kinematics(const pinocchio::Model& model, const CertifierParams& params) {
  return Kinematics(model, KinematicsParams{{params.frame}});
}

}  // namespace

CertifierState::CertifierState(const Certifier& certifier)
    : kinematics(certifier.kinematics()),
      data(certifier.model()),
      augmentation_state(certifier.task_rows(), certifier.joints()),
      augmentation(certifier.joints()),
      q_full(certifier.params().q_fixed),
      dq_full(Eigen::VectorXd::Zero(certifier.model().nv)),
      task_jacobian(Eigen::MatrixXd::Zero(certifier.task_rows(), certifier.joints())),
      jacobian(Eigen::MatrixXd::Zero(certifier.joints(), certifier.joints())),
      jacobian_inverse(jacobian),
      mass(jacobian),
      mass_task(jacobian),
      gravity(Eigen::VectorXd::Zero(certifier.joints())),
      gravity_task(gravity),
      gravity_shifted(gravity),
      gravity_gradient(jacobian),
      jacobian_plus(jacobian),
      jacobian_minus(jacobian),
      dq(gravity),
      jdot_dq(gravity),
      coriolis(gravity),
      work(gravity),
      gram(jacobian),
      identity(Eigen::MatrixXd::Identity(certifier.joints(), certifier.joints())),
      lu(certifier.joints()),
      eigen(certifier.joints()) {}

Certifier::Certifier(pinocchio::Model model, CertifierParams params)
    : model_(std::move(model)),
      params_(std::move(params)),
      kinematics_(make_kinematics(model_, params_)) {
  const auto rows = params_.task_rows.size();
  params::require(
      rows == 2 || rows == 3 || rows == 6,
      "task_rows must list 2 (planar), 3 or 6 rows of [v; w], got " + std::to_string(rows));
  for (std::size_t i = 0; i < rows; ++i) {
    const int r = params_.task_rows[i];
    params::require(r >= 0 && r < 6, "task_rows[" + std::to_string(i) + "] must be in 0..5, got " +
                                         std::to_string(r));
    params::require(std::count(params_.task_rows.begin(), params_.task_rows.end(), r) == 1,
                    "task_rows lists row " + std::to_string(r) + " twice");
  }
  const auto n = params_.joints.size();
  params::require(n == rows || (rows != 2 && n == rows + 1),
                  "joints must number the task rows (square J) or, for 3 or 6 rows, one more "
                  "(augmented J, Eqs. 3-4): got " +
                      std::to_string(n) + " joints for " + std::to_string(rows) + " task rows");
  for (std::size_t i = 0; i < n; ++i) {
    const int v = params_.joints[i];
    params::require(v >= 0 && v < model_.nv, "joints[" + std::to_string(i) + "] must be in 0.." +
                                                 std::to_string(model_.nv - 1) + ", got " +
                                                 std::to_string(v));
    params::require(std::count(params_.joints.begin(), params_.joints.end(), v) == 1,
                    "joints lists index " + std::to_string(v) + " twice");
    // Find the joint holding velocity index v; it must have one coordinate.
    int q_index = -1;
    for (pinocchio::JointIndex j = 1; j < model_.joints.size(); ++j) {
      const auto& joint = model_.joints[j];
      if (joint.idx_v() <= v && v < joint.idx_v() + joint.nv()) {
        params::require(
            joint.nq() == 1 && joint.nv() == 1,
            "joints[" + std::to_string(i) + "] (v index " + std::to_string(v) +
                ") must be a one-coordinate joint (revolute or prismatic), its joint has "
                "nq = " +
                std::to_string(joint.nq()));
        q_index = joint.idx_q();
      }
    }
    q_index_.push_back(q_index);
  }
  params::require_size("q_fixed", params_.q_fixed, model_.nq);
  params::require(params_.q_fixed.allFinite(), "q_fixed must be finite");
  params::require_positive("fd_step", params_.fd_step);
  if (n == rows + 1) {
    augmentation_.emplace(static_cast<Eigen::Index>(rows), static_cast<Eigen::Index>(n),
                          params_.augmentation);
  }
}

void Certifier::set_joints(const Eigen::Ref<const Eigen::VectorXd>& q_joints,
                           CertifierState& state) const noexcept {
  for (std::size_t i = 0; i < q_index_.size(); ++i) state.q_full[q_index_[i]] = q_joints[i];
}

void Certifier::jacobian_at(CertifierState& state, Eigen::MatrixXd& jacobian) const noexcept {
  kinematics_.update(state.q_full, state.kinematics);
  const auto& full = state.kinematics.jacobian_base[0];
  const Eigen::Index m = task_rows();
  for (Eigen::Index r = 0; r < m; ++r) {
    for (Eigen::Index c = 0; c < joints(); ++c) {
      state.task_jacobian(r, c) = full(params_.task_rows[r], params_.joints[c]);
    }
  }
  if (augmentation_) {
    augmentation_->update(state.task_jacobian, state.augmentation_state, state.augmentation);
    jacobian = state.augmentation.jacobian;
  } else {
    jacobian = state.task_jacobian;
  }
}

void Certifier::gravity_task_at(CertifierState& state,
                                Eigen::VectorXd& gravity_task) const noexcept {
  jacobian_at(state, state.jacobian);
  pinocchio::computeGeneralizedGravity(model_, state.data, as_ref(state.q_full));
  for (Eigen::Index c = 0; c < joints(); ++c) gravity_task[c] = state.data.g[params_.joints[c]];
  // g_x = J^-T g: solve J^T g_x = g.
  state.lu.compute(state.jacobian.transpose());
  state.work = gravity_task;
  gravity_task.noalias() = state.lu.solve(state.work);
}

void Certifier::evaluate(const Eigen::Ref<const Eigen::VectorXd>& q_joints,
                         const Eigen::Ref<const Eigen::VectorXd>& direction, CertifierState& state,
                         CertifierSample& sample) const noexcept {
  const Eigen::Index n = joints();
  set_joints(q_joints, state);

  // J, J^-1, g_x at q.
  gravity_task_at(state, state.gravity_task);
  state.lu.compute(state.jacobian);
  state.jacobian_inverse.noalias() = state.lu.solve(state.identity);
  for (Eigen::Index c = 0; c < n; ++c) state.gravity[c] = state.data.g[params_.joints[c]];

  // sigma_min(J) from the eigenvalues of J^T J.
  state.gram.noalias() = state.jacobian.transpose() * state.jacobian;
  state.eigen.compute(state.gram, Eigen::EigenvaluesOnly);
  sample.sigma_min_J = std::sqrt(std::max(0.0, state.eigen.eigenvalues()[0]));

  // M_x = J^-T M J^-1 (P1, Eq. 6).
  pinocchio::crba(model_, state.data, as_ref(state.q_full), pinocchio::Convention::WORLD);
  for (Eigen::Index r = 0; r < n; ++r) {
    for (Eigen::Index c = 0; c < n; ++c) {
      const int a = std::min(params_.joints[r], params_.joints[c]);
      const int b = std::max(params_.joints[r], params_.joints[c]);
      state.mass(r, c) = state.data.M(a, b);  // crba fills the upper triangle
    }
  }
  state.jacobian_plus.noalias() = state.mass * state.jacobian_inverse;  // scratch
  state.mass_task.noalias() = state.jacobian_inverse.transpose() * state.jacobian_plus;
  state.eigen.compute(state.mass_task, Eigen::EigenvaluesOnly);
  sample.lambda_min = state.eigen.eigenvalues()[0];
  sample.lambda_max = state.eigen.eigenvalues()[n - 1];
  sample.max_abs_entry = state.mass_task.cwiseAbs().maxCoeff();

  // C_x u = J^-T (C dq dq - M J^-1 Jdot dq), dq = J^-1 u, before q_full moves (P2, Eq. 7).
  state.dq.noalias() = state.jacobian_inverse * direction;
  state.dq /= std::max(direction.norm(), 1e-300);
  state.dq_full.setZero();
  for (Eigen::Index c = 0; c < n; ++c) state.dq_full[params_.joints[c]] = state.dq[c];
  pinocchio::nonLinearEffects(model_, state.data, as_ref(state.q_full), as_ref(state.dq_full));
  for (Eigen::Index c = 0; c < n; ++c) {
    state.coriolis[c] = state.data.nle[params_.joints[c]] - state.gravity[c];
  }
  const double dq_norm = state.dq.norm();
  const double step = params_.fd_step / std::max(dq_norm, 1e-12);
  for (Eigen::Index c = 0; c < n; ++c) state.q_full[q_index_[c]] = q_joints[c] + step * state.dq[c];
  jacobian_at(state, state.jacobian_plus);
  for (Eigen::Index c = 0; c < n; ++c) state.q_full[q_index_[c]] = q_joints[c] - step * state.dq[c];
  jacobian_at(state, state.jacobian_minus);
  state.jacobian_plus -= state.jacobian_minus;
  state.jdot_dq.noalias() = state.jacobian_plus * state.dq;
  state.jdot_dq /= 2.0 * step;
  state.work.noalias() = state.jacobian_inverse * state.jdot_dq;
  state.coriolis.noalias() -= state.mass * state.work;
  state.work.noalias() = state.jacobian_inverse.transpose() * state.coriolis;
  sample.coriolis = state.work.norm();

  // dg_x/dx, column j = (g_x(q + s d_j) - g_x(q)) / s, d_j = J^-1 e_j (P3, Eq. 10).
  for (Eigen::Index j = 0; j < n; ++j) {
    const double s = params_.fd_step / std::max(state.jacobian_inverse.col(j).norm(), 1e-12);
    for (Eigen::Index c = 0; c < n; ++c) {
      state.q_full[q_index_[c]] = q_joints[c] + s * state.jacobian_inverse(c, j);
    }
    gravity_task_at(state, state.gravity_shifted);
    state.gravity_gradient.col(j) = (state.gravity_shifted - state.gravity_task) / s;
  }
  set_joints(q_joints, state);
  state.gram.noalias() = state.gravity_gradient.transpose() * state.gravity_gradient;
  state.eigen.compute(state.gram, Eigen::EigenvaluesOnly);
  sample.lipschitz_g = std::sqrt(std::max(0.0, state.eigen.eigenvalues()[n - 1]));
}

void Certifier::evaluate_batch(const Eigen::Ref<const Eigen::MatrixXd>& q,
                               const Eigen::Ref<const Eigen::MatrixXd>& directions, int threads,
                               Eigen::Ref<Eigen::MatrixXd> out) const {
  params::require(q.cols() == joints(), "q must have " + std::to_string(joints()) +
                                            " columns, got " + std::to_string(q.cols()));
  params::require(directions.rows() == q.rows() && directions.cols() == joints(),
                  "directions must have the shape of q");
  params::require(out.rows() == q.rows() && out.cols() == 6, "out must be N x 6");
  params::require(threads >= 1, "threads must be >= 1, got " + std::to_string(threads));
  const Eigen::Index total = q.rows();
  auto work = [&](Eigen::Index begin, Eigen::Index end) {
    CertifierState state(*this);
    CertifierSample sample;
    Eigen::VectorXd qi(joints()), ui(joints());
    for (Eigen::Index i = begin; i < end; ++i) {
      qi = q.row(i).transpose();
      ui = directions.row(i).transpose();
      evaluate(qi, ui, state, sample);
      out(i, 0) = sample.lambda_min;
      out(i, 1) = sample.lambda_max;
      out(i, 2) = sample.lipschitz_g;
      out(i, 3) = sample.coriolis;
      out(i, 4) = sample.max_abs_entry;
      out(i, 5) = sample.sigma_min_J;
    }
  };
  const Eigen::Index count = std::max<Eigen::Index>(1, std::min<Eigen::Index>(threads, total));
  std::vector<std::thread> pool;
  const Eigen::Index chunk = (total + count - 1) / count;
  for (Eigen::Index t = 1; t < count; ++t) {
    pool.emplace_back(work, std::min(total, t * chunk), std::min(total, (t + 1) * chunk));
  }
  work(0, std::min(total, chunk));
  for (auto& thread : pool) thread.join();
}

void Certifier::task_quantities(const Eigen::Ref<const Eigen::VectorXd>& q_joints,
                                Eigen::MatrixXd& jacobian, Eigen::MatrixXd& mass_task,
                                Eigen::VectorXd& gravity_task) const {
  params::require(q_joints.size() == joints(), "q must have " + std::to_string(joints()) +
                                                   " entries, got " +
                                                   std::to_string(q_joints.size()));
  CertifierState state(*this);
  CertifierSample sample;
  evaluate(q_joints, Eigen::VectorXd::Unit(joints(), 0), state, sample);
  jacobian_at(state, state.jacobian);  // evaluate() leaves the last finite-difference J behind
  jacobian = state.jacobian;
  mass_task = state.mass_task;
  gravity_task = state.gravity_task;
}

}  // namespace exoctl
