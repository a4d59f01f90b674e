#pragma once
// Time-base generator (Parra-Vega; seed 003, Remark 4.5 and Theorem 3.1), ../shared/REFERENCE.md:
//
//   xi(t)    = 10 s^3 - 15 s^4 + 6 s^5,  s = t / t_b  (xi = 1 for t >= t_b)
//   alpha(t) = alpha0 xi_dot(t) / (1 - xi(t) + delta),   0 < delta << 1
//
// For edot = -alpha(t) e the error is e(t) = e(0) ((1 - xi + delta) / (1 + delta))^alpha0, so
// e(t_b) = e(0) (delta / (1 + delta))^alpha0: convergence to a chosen fraction at a chosen time.
// t in s, alpha in 1/s. All functions are noexcept and allocation-free.

namespace exoctl {

struct TimeBaseGeneratorParams {
  double convergence_time = 1.0;  ///< t_b, s, > 0
  double alpha0 = 1.0;            ///< > 0
  double delta = 1e-3;            ///< in (0, 1)
};

class TimeBaseGenerator {
 public:
  explicit TimeBaseGenerator(TimeBaseGeneratorParams params);
  double xi(double t) const noexcept;
  double xi_dot(double t) const noexcept;
  double alpha(double t) const noexcept;
  /// e(t) / e(0) for edot = -alpha(t) e (the closed form above).
  double error_ratio(double t) const noexcept;
  const TimeBaseGeneratorParams& params() const { return params_; }

 private:
  TimeBaseGeneratorParams params_;
};

}  // namespace exoctl
