// LevantDifferentiator against closed-form derivatives: exactness on polynomials of degree n
// (the discretization's fixed point), convergence from rest on a sinusoid with |f^(n+1)| <= L,
// the homogeneity of Levant 2003 (time x k, signal x k^(n+1) -> z_i x k^(n+1-i), exactly), the
// noise bound's form for quantized readings, and allocation-freedom.
#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <stdexcept>

#include "exoctl/levant_differentiator.hpp"
#include "no_malloc.hpp"

namespace {

using exoctl::LevantDifferentiator;
using exoctl::LevantDifferentiatorParams;
using exoctl::LevantDifferentiatorState;
using exoctl::testing::NoMallocScope;

LevantDifferentiatorParams params(int order, double lipschitz, double dt = 3e-4) {
  LevantDifferentiatorParams p;
  p.dt = dt;
  p.order = order;
  p.lipschitz = lipschitz;
  return p;
}

// f(t) = sum_k c_k t^k and its i-th derivative, evaluated directly.
double polynomial_derivative(const std::vector<double>& c, int i, double t) {
  double value = 0;
  for (std::size_t k = static_cast<std::size_t>(i); k < c.size(); ++k) {
    double factor = 1;
    for (int m = 0; m < i; ++m) factor *= static_cast<double>(k) - m;
    value += factor * c[k] * std::pow(t, static_cast<double>(k - static_cast<std::size_t>(i)));
  }
  return value;
}

// Levant 2003 Theorem 6's sampling accuracy, |z_i - f^(i)| <= mu L T^(n+1-i), with mu = 10 for
// every order and derivative here (measured: at most 5.5).
constexpr double kMu = 10;

TEST(LevantDifferentiator, PolynomialOfDegreeNStaysWithinTheSamplingAccuracy) {
  // Started on the exact derivatives of a polynomial of degree n, the discretization's fixed
  // point (the Taylor terms of Livne and Levant): rounding alone wakes the sign terms, and every
  // z_i stays within mu L T^(n+1-i) of f^(i) for 2 s, orders 1 to 3 (from order 4 on, L T^5 =
  // 1e-16 is below the rounding of f itself).
  const std::vector<double> coefficients = {0.3, -1.2, 0.8, 0.25, -0.07, 0.011};
  for (int n = 1; n <= 3; ++n) {
    const std::vector<double> c(coefficients.begin(), coefficients.begin() + n + 1);
    const LevantDifferentiator d(1, params(n, 50.0));
    LevantDifferentiatorState state(d);
    for (int i = 0; i <= n; ++i) state.z(0, i) = polynomial_derivative(c, i, 0.0);
    const double dt = d.params().dt;
    double worst = 0;  // the largest error relative to its bound
    for (int k = 1; k <= 6667; ++k) {
      Eigen::VectorXd f(1);
      f << polynomial_derivative(c, 0, (k - 1) * dt);  // the reading at the state's time
      d.update(f, state);                              // -> the state at k dt
      for (int i = 0; i <= n; ++i) {
        const double bound = kMu * d.params().lipschitz * std::pow(dt, n + 1 - i);
        worst =
            std::max(worst, std::abs(state.z(0, i) - polynomial_derivative(c, i, k * dt)) / bound);
      }
    }
    EXPECT_LT(worst, 1.0) << "order " << n;
    EXPECT_GT(worst, 0.01) << "order " << n;  // the sign terms do act
  }
}

// f = A sin(w t) with A w^(n+1) = L / 2 for order n, sampled at T; the largest |z_i - f^(i)| over
// [t_from, t_to].
double sinusoid_error(int n, int i, double dt, double t_from, double t_to, double quantum = 0) {
  const double lipschitz = 300.0, w = 2 * M_PI * 1.5, a = 0.5 * lipschitz / std::pow(w, n + 1);
  const LevantDifferentiator d(1, params(n, lipschitz, dt));
  LevantDifferentiatorState state(d);
  Eigen::VectorXd f = Eigen::VectorXd::Zero(1);
  d.reset(f, state);
  double worst = 0;
  for (int k = 0; k * dt <= t_to; ++k) {
    f[0] = a * std::sin(w * k * dt);
    if (quantum > 0) f[0] = quantum * std::round(f[0] / quantum);
    d.update(f, state);  // the reading at k dt -> the estimate at t = (k + 1) dt
    const double t = (k + 1) * dt;
    // i-th derivative of a sin(w t): a w^i sin(w t + i pi / 2)
    if (t >= t_from)
      worst = std::max(
          worst, std::abs(state.z(0, i) - a * std::pow(w, i) * std::sin(w * t + i * M_PI / 2)));
  }
  return worst;
}

TEST(LevantDifferentiator, ConvergesFromRestToTheSamplingAccuracy) {
  // From z = 0 (f'(0) = a w, wrong), order 2, L = 300, T = 0.3 ms: after 1 s the velocity error
  // is within mu L T^2 = 2.7e-4 rad/s, against a velocity amplitude a w = 0.43 rad/s; with a
  // sign error it would not converge at all.
  const double dt = 3e-4, bound = kMu * 300.0 * dt * dt;
  EXPECT_LT(sinusoid_error(2, 1, dt, 1.0, 3.0), bound);
  EXPECT_LT(sinusoid_error(2, 0, dt, 1.0, 3.0), kMu * 300.0 * dt * dt * dt);
  EXPECT_LT(sinusoid_error(1, 1, dt, 1.0, 3.0), kMu * 300.0 * dt);
  // In the first 20 ms it has not converged yet: the test sees the transient.
  EXPECT_GT(sinusoid_error(2, 1, dt, 0.0, 0.02), 100 * bound);
}

TEST(LevantDifferentiator, HomogeneityScalesTheEstimatesExactly) {
  // Levant 2003: with time stretched by k = 2 (T -> 2 T) and the signal scaled by k^(n+1), the
  // same L gives z_i(k t) = k^(n+1-i) z_i(t). Powers of two keep this exact up to pow's rounding.
  const int n = 2;
  const double dt = 3e-4, k = 2, lipschitz = 300.0;
  const LevantDifferentiator slow(1, params(n, lipschitz, dt)),
      fast(1, params(n, lipschitz, k * dt));
  LevantDifferentiatorState a(slow), b(fast);
  Eigen::VectorXd f = Eigen::VectorXd::Zero(1), g = Eigen::VectorXd::Zero(1);
  slow.reset(f, a);
  fast.reset(g, b);
  double worst = 0;
  for (int step = 1; step <= 5000; ++step) {
    const double t = step * dt;
    f[0] = 0.01 * std::sin(9 * t) + 0.002 * std::cos(31 * t);
    g[0] = std::pow(k, n + 1) * f[0];
    slow.update(f, a);
    fast.update(g, b);
    for (int i = 0; i <= n; ++i) {
      const double expected = std::pow(k, n + 1 - i) * a.z(0, i);
      worst = std::max(worst, std::abs(b.z(0, i) - expected) / (1e-12 + std::abs(expected)));
    }
  }
  EXPECT_LT(worst, 1e-9);
}

TEST(LevantDifferentiator, QuantizedReadingsStayWithinTheNoiseBound) {
  // Readings rounded to the L-Exos joint's count, eps = 2 pi / (8192 x 20) rad: Levant 2003
  // Theorem 6 bounds the velocity error by mu_1 L^(1/3) eps^(2/3) (order 2), 0.0076 rad/s x mu_1
  // here; it holds with mu_1 = 3. The raw difference of the counts is off by up to eps / T =
  // 0.13 rad/s, more than five times that.
  const double eps = 2 * M_PI / (8192 * 20.0),
               bound = 3 * std::cbrt(300.0) * std::pow(eps, 2.0 / 3.0);
  EXPECT_LT(sinusoid_error(2, 1, 3e-4, 1.0, 4.0, eps), bound);
  EXPECT_GT(eps / 3e-4, 5 * bound);
}

TEST(LevantDifferentiator, LostReadingsArePredictedAndNonFiniteOnesSkipped) {
  // On a quadratic (order 2, exact from the start) a period without a reading predicts exactly,
  // and a NaN reading is a prediction: both land on the closed form at 2 dt.
  const std::vector<double> c = {0.1, 0.4, -0.6};
  const LevantDifferentiator d(2, params(2, 10.0));
  LevantDifferentiatorState state(d);
  for (int j = 0; j < 2; ++j)
    for (int i = 0; i <= 2; ++i) state.z(j, i) = polynomial_derivative(c, i, 0.0);
  const double dt = d.params().dt;
  d.predict(state);
  Eigen::VectorXd f(2);
  f << std::numeric_limits<double>::quiet_NaN(),
      polynomial_derivative(c, 0, dt);  // at the state's time
  d.update(f, state);
  for (int j = 0; j < 2; ++j)
    for (int i = 0; i <= 2; ++i)
      EXPECT_NEAR(state.z(j, i), polynomial_derivative(c, i, 2 * dt), 1e-12);
}

TEST(LevantDifferentiator, RejectsBadParams) {
  EXPECT_THROW(LevantDifferentiator(1, params(0, 1.0)), std::invalid_argument);
  EXPECT_THROW(LevantDifferentiator(1, params(6, 1.0)), std::invalid_argument);
  EXPECT_NO_THROW(LevantDifferentiator(1, params(5, 1.0)));
  EXPECT_NO_THROW(LevantDifferentiator(1, params(1, 1.0)));
  EXPECT_THROW(LevantDifferentiator(1, params(2, 0.0)), std::invalid_argument);
  EXPECT_THROW(LevantDifferentiator(1, params(2, 1.0, 0.0)), std::invalid_argument);
  EXPECT_THROW(LevantDifferentiator(0, params(2, 1.0)), std::invalid_argument);
  try {
    LevantDifferentiator(1, params(7, 1.0));
  } catch (const std::invalid_argument& e) {
    EXPECT_STREQ(e.what(), "order must be in [1, 5], got 7");
  }
}

TEST(LevantDifferentiator, UpdateAndPredictDoNotAllocate) {
  const LevantDifferentiator d(5, params(3, 100.0));
  LevantDifferentiatorState state(d);
  const Eigen::VectorXd f = Eigen::VectorXd::LinSpaced(5, 0.1, 0.5);
  d.reset(f, state);
  NoMallocScope scope;
  for (int k = 0; k < 100; ++k) {
    d.update(f, state);
    d.predict(state);
    EXPECT_EQ(d.derivative(1, state).size(), 5);
  }
  EXPECT_EQ(scope.allocations(), 0u);
}

}  // namespace
