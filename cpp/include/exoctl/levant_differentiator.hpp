#pragma once
// Levant's robust exact differentiator, arbitrary order n (A. Levant, "Higher-order sliding modes,
// differentiation and output-feedback control", Int. J. Control 76(9/10):924-941, 2003, Eq. (6)),
// one per signal: a sliding-mode differentiator of seed 003's own family, and model-free: it
// knows only L, a bound on |f^(n+1)|, never the dynamics that produce f.
//
//   v_{-1} = f
//   v_i    = -lambda_{n-i} L^(1/(n+1-i)) |z_i - v_{i-1}|^((n-i)/(n+1-i)) sgn(z_i - v_{i-1}) +
//   z_{i+1},
//            i = 0 .. n-1
//   v_n    = -lambda_0 L sgn(z_n - v_{n-1})
//   dz_i / dt = v_i
//
// With noise-free f and |f^(n+1)| <= L, z_i = f^(i) exactly after a finite time (Levant 2003,
// Theorem 5). lambda_0..5 = 1.1, 1.5, 2, 3, 5, 8: Levant 2003 Sec. 5 (its fifth-order
// differentiator; the same recursion's second order in its output-feedback example). Sampled
// with period T (Livne and Levant, "Proper discretization of homogeneous differentiators",
// Automatica 50(8):2007-2014, 2014, Eq. (10)): the Euler step plus the Taylor terms of the higher
// states,
//
//   z_i(k+1) = z_i(k) + T v_i(k) + sum_{m=2}^{n-i} T^m / m! z_{i+m}(k),
//
// so that a polynomial of degree n is a fixed point (z_i = f^(i) stays exact between samples).
// Accuracy (Levant 2003, Theorem 6): |z_i - f^(i)| <= mu_i L T^(n+1-i) for sampling alone, and
// mu_i L^(i/(n+1)) eps^((n+1-i)/(n+1)) for measurement noise of magnitude eps; the mu_i depend
// only on n and the lambdas.
// Units: f in its own unit u, L in u/s^(n+1), z_i in u/s^i. reset(), update() and predict() are
// noexcept and allocation-free.

#include <Eigen/Core>
#include <array>

namespace exoctl {

struct LevantDifferentiatorParams {
  double dt = 0;             ///< sampling period T, s, > 0 (no default: the loop's)
  int order = 2;             ///< n, the highest derivative estimated, 1 .. 5
  double lipschitz = 300.0;  ///< L >= |f^(n+1)|, u/s^(n+1), > 0
};

class LevantDifferentiator;

struct LevantDifferentiatorState {
  explicit LevantDifferentiatorState(const LevantDifferentiator& differentiator);
  Eigen::MatrixXd z;  ///< signals x (order + 1): column i holds z_i of every signal
};

class LevantDifferentiator {
 public:
  static constexpr int kMaxOrder = 5;
  /// lambda_0 .. lambda_5 of Levant 2003.
  static constexpr std::array<double, kMaxOrder + 1> kLambda = {1.1, 1.5, 2.0, 3.0, 5.0, 8.0};

  /// Throws std::invalid_argument naming the field.
  LevantDifferentiator(Eigen::Index signals, LevantDifferentiatorParams params);

  /// z_0 = f, every derivative 0 (a signal at rest), at the time of the reading f.
  void reset(const Eigen::Ref<const Eigen::VectorXd>& f,
             LevantDifferentiatorState& state) const noexcept;
  /// One sampling period from the reading f (signals), taken at the state's time: afterwards the
  /// state is the estimate at the next sample's time, from the readings up to f (the torque a
  /// controller computes from it is applied over that period). A non-finite entry: that signal is
  /// only predicted (predict()).
  void update(const Eigen::Ref<const Eigen::VectorXd>& f,
              LevantDifferentiatorState& state) const noexcept;
  /// One sampling period without a reading: each z_i follows the Taylor polynomial of the z above
  /// it.
  void predict(LevantDifferentiatorState& state) const noexcept;
  /// The estimate of f^(i), i <= order, of every signal.
  Eigen::Ref<const Eigen::VectorXd> derivative(
      int i, const LevantDifferentiatorState& state) const noexcept;

  Eigen::Index signals() const { return signals_; }
  const LevantDifferentiatorParams& params() const { return params_; }

 private:
  // One period of one signal; a non-finite f: prediction only.
  void step(Eigen::Index signal, double f, LevantDifferentiatorState& state) const noexcept;

  Eigen::Index signals_;
  LevantDifferentiatorParams params_;
  std::array<double, kMaxOrder> gain_{};        // lambda_{n-i} L^(1/(n+1-i)), i = 0 .. n-1
  std::array<double, kMaxOrder> exponent_{};    // (n-i) / (n+1-i)
  std::array<double, kMaxOrder + 1> taylor_{};  // T^m / m!, m = 0 .. n
};

}  // namespace exoctl
