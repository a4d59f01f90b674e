#include "exoctl/sliding_mode.hpp"

#include <cmath>

#include "exoctl/params.hpp"

namespace exoctl {

namespace {
double sign(double x) { return x > 0 ? 1.0 : (x < 0 ? -1.0 : 0.0); }
}  // namespace

SlidingModeInput::SlidingModeInput(Eigen::Index joints)
    : q(Eigen::VectorXd::Zero(joints)),
      dq(Eigen::VectorXd::Zero(joints)),
      q_desired(Eigen::VectorXd::Zero(joints)),
      dq_desired(Eigen::VectorXd::Zero(joints)),
      constraint_jacobian(Eigen::VectorXd::Zero(joints)) {}

SlidingModeState::SlidingModeState(Eigen::Index joints)
    : surface_position_start(Eigen::VectorXd::Zero(joints)),
      sign_integral_position(Eigen::VectorXd::Zero(joints)) {}

SlidingModeOutput::SlidingModeOutput(Eigen::Index joints)
    : tau(Eigen::VectorXd::Zero(joints)),
      S_p(Eigen::VectorXd::Zero(joints)),
      S_dp(Eigen::VectorXd::Zero(joints)),
      S_qp(Eigen::VectorXd::Zero(joints)),
      S_vp(Eigen::VectorXd::Zero(joints)),
      S_r(Eigen::VectorXd::Zero(joints)),
      qdot_r(Eigen::VectorXd::Zero(joints)),
      alpha1(Eigen::VectorXd::Zero(joints)) {}

SlidingModeForcePosition::SlidingModeForcePosition(Eigen::Index joints, SlidingModeParams params)
    : joints_(joints),
      params_(std::move(params)),
      time_base_generator_(params_.time_base_generator),
      output_stage_(params_.torque_limit) {
  params::require(joints > 0, "joints must be > 0");
  params::require_positive("dt", params_.dt);
  params::require_size("Kd", params_.Kd, joints);
  params::require_size("alpha1", params_.alpha1, joints);
  params::require_size("gamma1", params_.gamma1, joints);
  params::require_size("torque_limit", params_.torque_limit, joints);
  params::require_positive("Kd", params_.Kd);
  params::require_positive("alpha1", params_.alpha1);
  params::require_positive("gamma1", params_.gamma1, true);
  params::require_positive("alpha2", params_.alpha2);
  params::require_nonnegative("gamma2", params_.gamma2);
  params::require_positive("rho_position", params_.rho_position);
  params::require_positive("rho_force", params_.rho_force);
  params::require_positive("eta", params_.eta);
  params::require_positive("beta", params_.beta);
  params::require_positive("mu", params_.mu);
}

void SlidingModeForcePosition::reset(SlidingModeState& state) const noexcept {
  state.started = false;
  state.start_time = 0;
  state.surface_position_start.setZero();
  state.surface_force_start = 0;
  state.sign_integral_position.setZero();
  state.force_integral = 0;
  state.force_double_integral = 0;
  state.sign_integral_force = 0;
}

void SlidingModeForcePosition::update(const SlidingModeInput& input, SlidingModeState& state,
                                      SlidingModeOutput& output) const noexcept {
  const bool finite = std::isfinite(input.time) && input.q.allFinite() && input.dq.allFinite() &&
                      input.q_desired.allFinite() && input.dq_desired.allFinite() &&
                      (!params_.force_control ||
                       (std::isfinite(input.lambda) && std::isfinite(input.lambda_desired) &&
                        input.constraint_jacobian.allFinite()));
  if (!finite || (state.started && input.time < state.start_time)) {
    output.flags = output_stage_.apply(output.tau, false);
    return;
  }
  const double dt = params_.dt;
  const double tbg =
      params_.use_time_base_generator
          ? time_base_generator_.alpha(state.started ? input.time - state.start_time : 0.0)
          : 0.0;
  output.alpha1 = (params_.alpha1.array() + tbg).matrix();
  output.alpha2 = params_.alpha2 + tbg;

  // Position surfaces. The position error is q - q_d (seed convention).
  output.S_p =
      (input.dq - input.dq_desired) + output.alpha1.cwiseProduct(input.q - input.q_desired);
  const bool first = !state.started;
  if (first) {
    state.started = true;
    state.start_time = input.time;
    state.surface_position_start = output.S_p;
  }
  const double elapsed = input.time - state.start_time;
  output.S_dp = state.surface_position_start * std::exp(-params_.rho_position * elapsed);
  output.S_qp = output.S_p - output.S_dp;
  const Eigen::VectorXd& j_phi = input.constraint_jacobian;
  const double gram = params_.force_control ? j_phi.squaredNorm() : 0.0;
  const bool constrained = params_.force_control && gram > 1e-12;
  Eigen::VectorXd& sign_integral = state.sign_integral_position;
  for (Eigen::Index i = 0; i < joints_; ++i) sign_integral[i] += dt * sign(output.S_qp[i]);
  if (constrained) {
    // The J_phi part of gamma_1 int(sgn(S_qp)) never acts (Q removes it in (9)), but it would grow
    // unobserved and leak into the surface's tangent space as J_phi turns with q: keep it tangent.
    const double normal =
        (j_phi.array() * params_.gamma1.array() * sign_integral.array()).sum() / gram;
    for (Eigen::Index i = 0; i < joints_; ++i) {
      if (params_.gamma1[i] > 0) sign_integral[i] -= normal * j_phi[i] / params_.gamma1[i];
    }
  }
  output.S_vp = output.S_qp + params_.gamma1.cwiseProduct(sign_integral);

  // Force surfaces (14), (15). The sampled integrals include the current sample, so S_F(t0) is
  // dt (1 + alpha_2 dt) (lambda - lambda_d)(t0), not 0: S_dF removes it, S_qF(t0) = 0.
  if (constrained) {
    const double force_error = input.lambda - input.lambda_desired;
    state.force_integral += dt * force_error;
    state.force_double_integral += dt * state.force_integral;
  }
  output.S_F = state.force_integral + output.alpha2 * state.force_double_integral;
  if (first) state.surface_force_start = output.S_F;
  output.S_dF = state.surface_force_start * std::exp(-params_.rho_force * elapsed);
  output.S_qF = output.S_F - output.S_dF;
  if (constrained) state.sign_integral_force += dt * sign(output.S_qF);
  output.S_vF = output.S_qF + params_.gamma2 * state.sign_integral_force;

  // Nominal reference (8): Q v = v - J_phi^T (J_phi v) / gram.
  output.qdot_r = input.dq_desired - output.alpha1.cwiseProduct(input.q - input.q_desired) +
                  output.S_dp - params_.gamma1.cwiseProduct(state.sign_integral_position);
  if (constrained) {
    output.qdot_r -= j_phi * (j_phi.dot(output.qdot_r) / gram);
    output.qdot_r += params_.beta * output.S_vF * j_phi;
  }
  // S_r by (9), Q S_vp - beta J_phi^T S_vF: equal to (7) dq - qdot_r on the constraint, where
  // J_phi dq = 0; off it (measurement noise, contact compliance) it keeps the measured normal
  // velocity out of the force channel, so K_d damps only motion along the surface.
  output.S_r = output.S_vp;
  if (constrained) {
    output.S_r -= j_phi * (j_phi.dot(output.S_vp) / gram);
    output.S_r -= params_.beta * output.S_vF * j_phi;
  }

  output.tau = -params_.Kd.cwiseProduct(output.S_r);
  if (constrained) {
    const double force_command =
        -input.lambda_desired +
        params_.eta * (state.force_integral + output.alpha2 * state.force_double_integral) +
        params_.eta * std::tanh(params_.mu * output.S_qF) +
        params_.eta * params_.gamma2 * state.sign_integral_force;
    output.tau += j_phi * (force_command / gram);
  }
  output.flags = output_stage_.apply(output.tau);
}

void SlidingModeForcePosition::engage(const Eigen::Ref<const Eigen::VectorXd>& torque,
                                      const Eigen::Ref<const Eigen::VectorXd>& constraint_jacobian,
                                      double lambda_desired,
                                      SlidingModeState& state) const noexcept {
  if (state.started || torque.size() != joints_ || constraint_jacobian.size() != joints_ ||
      !torque.allFinite() || !constraint_jacobian.allFinite() || !std::isfinite(lambda_desired)) {
    return;
  }
  // At t0, S_qp = S_qF = 0 and the force integrals are 0, so with w = gamma_1 int(sgn(S_qp)),
  // J w = 0 (then Q w = w) and I = int(sgn(S_qF)):
  //   tau(t0) = -K_d w + I v - J_phi lambda_d / gram,  v = gamma_2 (beta K_d J_phi + eta J_phi /
  //   gram).
  // tau(t0) = torque: -K_d w + I v = r with r = torque + J_phi lambda_d / gram, so
  //   w = (I v - r) / K_d and, from J w = 0, I = J.(r / K_d) / J.(v / K_d).
  const auto& j_phi = constraint_jacobian;
  const double gram = params_.force_control ? j_phi.squaredNorm() : 0.0;
  const bool constrained = params_.force_control && gram > 1e-12;
  const bool force_integral = constrained && params_.gamma2 > 0;
  const double push = constrained ? lambda_desired / gram : 0.0;
  double integral = 0;
  if (force_integral) {
    double numerator = 0;
    for (Eigen::Index i = 0; i < joints_; ++i)
      numerator += j_phi[i] * (torque[i] + j_phi[i] * push) / params_.Kd[i];
    const double denominator =
        params_.gamma2 * (params_.beta * gram +
                          params_.eta * (j_phi.array().square() / params_.Kd.array()).sum() / gram);
    integral = numerator / denominator;
    state.sign_integral_force = integral;
  }
  Eigen::VectorXd& w = state.sign_integral_position;  // w first, then divided by gamma_1
  for (Eigen::Index i = 0; i < joints_; ++i) {
    const double v =
        force_integral
            ? params_.gamma2 * (params_.beta * params_.Kd[i] + params_.eta / gram) * j_phi[i]
            : 0.0;
    w[i] = (integral * v - (torque[i] + j_phi[i] * push)) / params_.Kd[i];
  }
  if (constrained && !force_integral) w -= j_phi * (j_phi.dot(w) / gram);  // the tangent part only
  for (Eigen::Index i = 0; i < joints_; ++i)
    w[i] = params_.gamma1[i] > 0 ? w[i] / params_.gamma1[i] : 0.0;
}

}  // namespace exoctl
