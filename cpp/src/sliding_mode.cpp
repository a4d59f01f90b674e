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
  const double tbg = params_.use_time_base_generator
                         ? time_base_generator_.alpha(state.started ? input.time - state.start_time : 0.0)
                         : 0.0;
  output.alpha1 = (params_.alpha1.array() + tbg).matrix();

  // Position surfaces. The position error is q - q_d (seed convention).
  output.S_p = (input.dq - input.dq_desired) + output.alpha1.cwiseProduct(input.q - input.q_desired);
  if (!state.started) {
    state.started = true;
    state.start_time = input.time;
    state.surface_position_start = output.S_p;
  }
  const double elapsed = input.time - state.start_time;
  output.S_dp = state.surface_position_start * std::exp(-params_.rho_position * elapsed);
  output.S_qp = output.S_p - output.S_dp;
  for (Eigen::Index i = 0; i < joints_; ++i) {
    state.sign_integral_position[i] += dt * sign(output.S_qp[i]);
  }
  output.S_vp = output.S_qp + params_.gamma1.cwiseProduct(state.sign_integral_position);

  // Force surfaces; S_F(t0) = 0 because the integrals start at zero, so S_dF = 0.
  const Eigen::VectorXd& j_phi = input.constraint_jacobian;
  const double gram = params_.force_control ? j_phi.squaredNorm() : 0.0;
  const bool constrained = params_.force_control && gram > 1e-12;
  if (constrained) {
    const double force_error = input.lambda - input.lambda_desired;
    state.force_integral += dt * force_error;
    state.force_double_integral += dt * state.force_integral;
  }
  output.S_F = state.force_integral + params_.alpha2 * state.force_double_integral;
  output.S_dF = 0.0;
  output.S_qF = output.S_F - output.S_dF;
  if (constrained) state.sign_integral_force += dt * sign(output.S_qF);
  output.S_vF = output.S_qF + params_.gamma2 * state.sign_integral_force;

  // Nominal reference (8): Q v = v - J_phi^T (J_phi v) / gram.
  output.qdot_r = input.dq_desired - output.alpha1.cwiseProduct(input.q - input.q_desired) +
                  output.S_dp - params_.gamma1.cwiseProduct(state.sign_integral_position);
  if (constrained) {
    output.qdot_r -= j_phi * (j_phi.dot(output.qdot_r) / gram);
    output.qdot_r -= params_.beta * output.S_vF * j_phi;
  }
  output.S_r = input.dq - output.qdot_r;

  output.tau = -params_.Kd.cwiseProduct(output.S_r);
  if (constrained) {
    const double force_command =
        -input.lambda_desired +
        params_.eta * (state.force_integral + params_.alpha2 * state.force_double_integral) +
        params_.eta * std::tanh(params_.mu * output.S_qF) +
        params_.eta * params_.gamma2 * state.sign_integral_force;
    output.tau += j_phi * (force_command / gram);
  }
  output.flags = output_stage_.apply(output.tau);
}

}  // namespace exoctl
