#include "exoctl/levant_differentiator.hpp"

#include <cmath>
#include <limits>

#include "exoctl/params.hpp"

namespace exoctl {

LevantDifferentiatorState::LevantDifferentiatorState(const LevantDifferentiator& differentiator)
    : z(Eigen::MatrixXd::Zero(differentiator.signals(), differentiator.params().order + 1)) {}

LevantDifferentiator::LevantDifferentiator(Eigen::Index signals, LevantDifferentiatorParams params)
    : signals_(signals), params_(params) {
  params::require(signals_ > 0, "signals must be > 0, got " + std::to_string(signals_));
  params::require_positive("dt", params_.dt);
  params::require(params_.order >= 1 && params_.order <= kMaxOrder,
                  "order must be in [1, " + std::to_string(kMaxOrder) + "], got " +
                      std::to_string(params_.order));
  params::require_positive("lipschitz", params_.lipschitz);
  const int n = params_.order;
  for (int i = 0; i < n; ++i) {
    const double layer = n + 1 - i;
    gain_[i] = kLambda[n - i] * std::pow(params_.lipschitz, 1 / layer);
    exponent_[i] = (layer - 1) / layer;
  }
  taylor_[0] = 1;
  for (int m = 1; m <= n; ++m) taylor_[m] = taylor_[m - 1] * params_.dt / m;
}

void LevantDifferentiator::reset(const Eigen::Ref<const Eigen::VectorXd>& f,
                                 LevantDifferentiatorState& state) const noexcept {
  state.z.setZero();
  state.z.col(0) = f;
}

void LevantDifferentiator::step(Eigen::Index signal, double f,
                                LevantDifferentiatorState& state) const noexcept {
  const int n = params_.order;
  std::array<double, kMaxOrder + 1> z{}, v{};
  for (int i = 0; i <= n; ++i) z[i] = state.z(signal, i);
  if (std::isfinite(f)) {
    double previous = f;  // v_{i-1}
    for (int i = 0; i < n; ++i) {
      const double e = z[i] - previous;
      v[i] = -gain_[i] * std::pow(std::abs(e), exponent_[i]) * ((e > 0) - (e < 0)) + z[i + 1];
      previous = v[i];
    }
    const double e = z[n] - previous;
    v[n] = -kLambda[0] * params_.lipschitz * ((e > 0) - (e < 0));
  } else {
    for (int i = 0; i < n; ++i) v[i] = z[i + 1];
    v[n] = 0;
  }
  for (int i = 0; i <= n; ++i) {
    double next = z[i] + params_.dt * v[i];
    for (int m = 2; m <= n - i; ++m) next += taylor_[m] * z[i + m];
    state.z(signal, i) = next;
  }
}

void LevantDifferentiator::update(const Eigen::Ref<const Eigen::VectorXd>& f,
                                  LevantDifferentiatorState& state) const noexcept {
  for (Eigen::Index j = 0; j < signals_; ++j) step(j, f[j], state);
}

void LevantDifferentiator::predict(LevantDifferentiatorState& state) const noexcept {
  for (Eigen::Index j = 0; j < signals_; ++j)
    step(j, std::numeric_limits<double>::quiet_NaN(), state);
}

Eigen::Ref<const Eigen::VectorXd> LevantDifferentiator::derivative(
    int i, const LevantDifferentiatorState& state) const noexcept {
  return state.z.col(i);
}

}  // namespace exoctl
