#include "exoctl/admittance.hpp"

#include <Eigen/Dense>
#include <cmath>
#include <limits>

#include "exoctl/params.hpp"

namespace exoctl {

namespace {

void validate_bounds(ReferenceBounds& bounds, Eigen::Index n) {
  constexpr double inf = std::numeric_limits<double>::infinity();
  params::fill_if_empty(bounds.deadband, n, 0.0);
  params::fill_if_empty(bounds.velocity_limit, n, inf);
  params::fill_if_empty(bounds.workspace_lower, n, -inf);
  params::fill_if_empty(bounds.workspace_upper, n, inf);
  params::require_size("deadband", bounds.deadband, n);
  params::require_size("velocity_limit", bounds.velocity_limit, n);
  params::require_size("workspace_lower", bounds.workspace_lower, n);
  params::require_size("workspace_upper", bounds.workspace_upper, n);
  params::require_positive("deadband", bounds.deadband, true);
  params::require_bound("velocity_limit", bounds.velocity_limit);
  for (Eigen::Index i = 0; i < n; ++i) {
    params::require(!std::isnan(bounds.workspace_lower[i]) &&
                        !std::isnan(bounds.workspace_upper[i]) &&
                        bounds.workspace_lower[i] < bounds.workspace_upper[i],
                    "workspace_lower[" + std::to_string(i) + "] must be < workspace_upper[" +
                        std::to_string(i) + "], got " + params::number(bounds.workspace_lower[i]) +
                        " and " + params::number(bounds.workspace_upper[i]));
  }
}

double apply_deadband(double f, double band) {
  const double magnitude = std::abs(f) - band;
  return magnitude > 0 ? std::copysign(magnitude, f) : 0.0;
}

// Applies the velocity and workspace bounds to one axis. Returns true when the axis sits on a
// workspace bound with its velocity pushing outward (the integrators must then hold).
bool bound_axis(const ReferenceBounds& bounds, Eigen::Index i, double dt, double velocity_previous,
                double x_previous, double& velocity, double& x, bool& at_bound) {
  const double limit = bounds.velocity_limit[i];
  if (std::abs(velocity) > limit) {
    velocity = std::copysign(limit, velocity);
    at_bound = true;
  }
  x = x_previous + 0.5 * dt * (velocity + velocity_previous);
  if (x > bounds.workspace_upper[i] || x < bounds.workspace_lower[i]) {
    x = x > bounds.workspace_upper[i] ? bounds.workspace_upper[i] : bounds.workspace_lower[i];
    at_bound = true;
    const bool outward = (x == bounds.workspace_upper[i]) == (velocity > 0);
    if (outward) {
      velocity = 0.0;
      return true;
    }
  }
  return false;
}

}  // namespace

PidAdmittanceState::PidAdmittanceState(Eigen::Index axes)
    : force_previous(Eigen::VectorXd::Zero(axes)),
      force_integral(Eigen::VectorXd::Zero(axes)),
      force_derivative(Eigen::VectorXd::Zero(axes)),
      velocity_previous(Eigen::VectorXd::Zero(axes)),
      x_desired(Eigen::VectorXd::Zero(axes)) {}

PidAdmittance::PidAdmittance(PidAdmittanceParams params) : params_(std::move(params)) {
  const Eigen::Index n = params_.B.size();
  params::require(n > 0, "B must have at least one axis");
  params::require_positive("dt", params_.dt);
  params::require_gains(n,
                        {{"B", params_.B, true}, {"D", params_.D, true}, {"M", params_.M, true}});
  params::require_positive("derivative_cutoff_hz", params_.derivative_cutoff_hz);
  const double nyquist = 0.5 / params_.dt;
  params::require(params_.derivative_cutoff_hz < nyquist,
                  "derivative_cutoff_hz must be below the Nyquist frequency " +
                      params::number(nyquist) + " Hz, got " +
                      params::number(params_.derivative_cutoff_hz));
  validate_bounds(params_.bounds, n);
  const double omega_dt = 2 * M_PI * params_.derivative_cutoff_hz * params_.dt;
  filter_pole_ = (2 - omega_dt) / (2 + omega_dt);
  filter_gain_ = 2 * 2 * M_PI * params_.derivative_cutoff_hz / (2 + omega_dt);
}

void PidAdmittance::reset(const Eigen::Ref<const Eigen::VectorXd>& x0,
                          PidAdmittanceState& state) const noexcept {
  state.force_previous.setZero();
  state.force_integral.setZero();
  state.force_derivative.setZero();
  state.velocity_previous.setZero();
  state.x_desired = x0;
}

void PidAdmittance::update(const Eigen::Ref<const Eigen::VectorXd>& force,
                           PidAdmittanceState& state, ReferenceOutput& output) const noexcept {
  const double dt = params_.dt;
  // Eqs. 14-15 on axis i: the integral, the filtered derivative and the velocity before bounds.
  const auto terms = [&](Eigen::Index i, double& f, double& integral, double& derivative,
                         double& velocity) {
    f = apply_deadband(force[i], params_.bounds.deadband[i]);
    const double f_previous = state.force_previous[i];
    integral = state.force_integral[i] + 0.5 * dt * (f + f_previous);
    derivative = filter_pole_ * state.force_derivative[i] + filter_gain_ * (f - f_previous);
    velocity = params_.B[i] * f + params_.D[i] * integral + params_.M[i] * derivative;
    return std::isfinite(integral) && std::isfinite(derivative) && std::isfinite(velocity);
  };
  // A force that is not finite, or so large that the integration overflows (found by fuzzing:
  // 1e238 N gave an infinite derivative and a NaN reference for good), is a fault.
  output.fault = !force.allFinite();
  for (Eigen::Index i = 0; i < axes() && !output.fault; ++i) {
    double f, integral, derivative, velocity;
    output.fault = !terms(i, f, integral, derivative, velocity);
  }
  output.at_bound = false;
  if (output.fault) {
    output.x_desired = state.x_desired;
    output.xdot_desired.setZero();
    return;
  }
  for (Eigen::Index i = 0; i < axes(); ++i) {
    double f, integral, derivative, velocity;
    terms(i, f, integral, derivative, velocity);
    double x = 0.0;
    const bool hold = bound_axis(params_.bounds, i, dt, state.velocity_previous[i],
                                 state.x_desired[i], velocity, x, output.at_bound);
    if (!hold) state.force_integral[i] = integral;
    state.force_derivative[i] = derivative;
    state.force_previous[i] = f;
    state.velocity_previous[i] = velocity;
    state.x_desired[i] = x;
  }
  output.x_desired = state.x_desired;
  output.xdot_desired = state.velocity_previous;
}

ImpedanceFilterState::ImpedanceFilterState(Eigen::Index axes)
    : force_previous(Eigen::VectorXd::Zero(axes)),
      offset(Eigen::VectorXd::Zero(axes)),
      velocity(Eigen::VectorXd::Zero(axes)),
      origin(Eigen::VectorXd::Zero(axes)) {}

ImpedanceFilter::ImpedanceFilter(ImpedanceFilterParams params) : params_(std::move(params)) {
  const Eigen::Index n = params_.M.size();
  params::require(n > 0, "M must have at least one axis");
  params::require_positive("dt", params_.dt);
  params::require_gains(n, {{"M", params_.M}, {"B", params_.B, true}, {"D", params_.D, true}});
  validate_bounds(params_.bounds, n);
  phi_.resize(4, n);
  gamma_.resize(2, n);
  const double h = params_.dt;
  for (Eigen::Index i = 0; i < n; ++i) {
    Eigen::Matrix2d a;
    a << 0, 1, -params_.D[i] / params_.M[i], -params_.B[i] / params_.M[i];
    const Eigen::Matrix2d left = (Eigen::Matrix2d::Identity() - 0.5 * h * a).inverse();
    const Eigen::Matrix2d phi = left * (Eigen::Matrix2d::Identity() + 0.5 * h * a);
    const Eigen::Vector2d gamma = left * Eigen::Vector2d(0, 0.5 * h / params_.M[i]);
    phi_.col(i) << phi(0, 0), phi(0, 1), phi(1, 0), phi(1, 1);
    gamma_.col(i) = gamma;
  }
}

void ImpedanceFilter::reset(const Eigen::Ref<const Eigen::VectorXd>& x0,
                            ImpedanceFilterState& state) const noexcept {
  state.force_previous.setZero();
  state.offset.setZero();
  state.velocity.setZero();
  state.origin = x0;
}

void ImpedanceFilter::update(const Eigen::Ref<const Eigen::VectorXd>& force,
                             ImpedanceFilterState& state, ReferenceOutput& output) const noexcept {
  // Eq. 13 on axis i, one Tustin step: the offset and the velocity before bounds.
  const auto step = [&](Eigen::Index i, double& f, double& offset, double& velocity) {
    f = apply_deadband(force[i], params_.bounds.deadband[i]);
    const double drive = f + state.force_previous[i];
    offset = phi_(0, i) * state.offset[i] + phi_(1, i) * state.velocity[i] + gamma_(0, i) * drive;
    velocity = phi_(2, i) * state.offset[i] + phi_(3, i) * state.velocity[i] + gamma_(1, i) * drive;
    return std::isfinite(offset) && std::isfinite(velocity);
  };
  // A force that is not finite, or so large that the step overflows (found by fuzzing), is a fault.
  output.fault = !force.allFinite();
  for (Eigen::Index i = 0; i < axes() && !output.fault; ++i) {
    double f, offset, velocity;
    output.fault = !step(i, f, offset, velocity);
  }
  output.at_bound = false;
  if (!output.fault) {
    for (Eigen::Index i = 0; i < axes(); ++i) {
      double f, offset, velocity;
      step(i, f, offset, velocity);
      const double limit = params_.bounds.velocity_limit[i];
      if (std::abs(velocity) > limit) {
        velocity = std::copysign(limit, velocity);
        output.at_bound = true;
      }
      double x = state.origin[i] + offset;
      if (x > params_.bounds.workspace_upper[i] || x < params_.bounds.workspace_lower[i]) {
        x = x > params_.bounds.workspace_upper[i] ? params_.bounds.workspace_upper[i]
                                                  : params_.bounds.workspace_lower[i];
        velocity = 0.0;
        output.at_bound = true;
      }
      state.offset[i] = x - state.origin[i];
      state.velocity[i] = velocity;
      state.force_previous[i] = f;
    }
  }
  // origin + (x - origin) can round one ulp past the bound x was clamped to (found by fuzzing).
  output.x_desired = (state.origin + state.offset)
                         .cwiseMax(params_.bounds.workspace_lower)
                         .cwiseMin(params_.bounds.workspace_upper);
  output.xdot_desired = state.velocity;
}

}  // namespace exoctl
