#include "exoctl/time_base_generator.hpp"

#include <cmath>

#include "exoctl/params.hpp"

namespace exoctl {

TimeBaseGenerator::TimeBaseGenerator(TimeBaseGeneratorParams params) : params_(params) {
  params::require_positive("convergence_time", params_.convergence_time);
  params::require_positive("alpha0", params_.alpha0);
  params::require(std::isfinite(params_.delta) && params_.delta > 0 && params_.delta < 1,
                  "delta must be in (0, 1), got " + params::number(params_.delta));
}

double TimeBaseGenerator::xi(double t) const noexcept {
  if (!(t > 0)) return 0.0;
  if (t >= params_.convergence_time) return 1.0;
  const double s = t / params_.convergence_time;
  return s * s * s * (10 - 15 * s + 6 * s * s);
}

double TimeBaseGenerator::xi_dot(double t) const noexcept {
  if (!(t > 0) || t >= params_.convergence_time) return 0.0;
  const double s = t / params_.convergence_time;
  return 30 * s * s * (1 - s) * (1 - s) / params_.convergence_time;
}

double TimeBaseGenerator::alpha(double t) const noexcept {
  return params_.alpha0 * xi_dot(t) / (1 - xi(t) + params_.delta);
}

double TimeBaseGenerator::error_ratio(double t) const noexcept {
  return std::pow((1 - xi(t) + params_.delta) / (1 + params_.delta), params_.alpha0);
}

}  // namespace exoctl
