#pragma once
// Reference generators of seed 000, Sec. III: force in, task-space reference out, per axis.
//
// PidAdmittance, Eqs. (14)-(15):
//   xdot_d = B_a f + D_a integral(f) + M_a fdot,   x_d = x_d(0) + integral(xdot_d)
// with fdot the derivative of f through a first-order low-pass of cut-off omega_c
// (omega_c s / (s + omega_c)), since a raw derivative of a noisy force sensor is useless.
// Transfer function per axis: (x_d - x_d(0)) / f = B_a / s + D_a / s^2 + M_a omega_c / (s +
// omega_c).
//
// ImpedanceFilter, Eq. (13):
//   M_i xddot_d + B_i xdot_d + D_i (x_d - x_d(0)) = f,   i.e. (x_d - x_d(0)) / f = 1 / (M_i s^2 +
//   B_i s + D_i).
//
// Both are discretized by the bilinear (Tustin) transform at the control period dt, so that without
// bounds they are exactly scipy's cont2discrete(..., method="bilinear") of those transfer
// functions. Then, in order, per axis: a deadband on f (f' = sign(f) max(|f| - deadband, 0)), a
// bound on |xdot_d| (velocity_limit) and a bound on x_d (workspace_lower/upper); when x_d sits on a
// workspace bound its velocity toward the bound is zeroed and the integrators stop (anti-windup).
//
// Units: f in N (or N m for rotational axes), x_d in m (rad), xdot_d in m/s (rad/s).
// B_a in m/(N s), D_a in m/(N s^2), M_a in m/N; M_i in N s^2/m, B_i in N s/m, D_i in N/m.
// A non-finite f, or one so large that the integration overflows, leaves the state untouched
// and sets fault; update() is noexcept and allocation-free.

#include <Eigen/Core>

namespace exoctl {

/// Each bound per axis; an empty vector (the default) means no bound on any axis.
struct ReferenceBounds {
  Eigen::VectorXd deadband;         ///< per axis, >= 0, N (empty: 0)
  Eigen::VectorXd velocity_limit;   ///< per axis, > 0 (inf for none; empty: inf)
  Eigen::VectorXd workspace_lower;  ///< per axis (-inf for none; empty: -inf)
  Eigen::VectorXd workspace_upper;  ///< per axis (+inf for none; empty: inf), > workspace_lower
};

struct ReferenceOutput {
  explicit ReferenceOutput(Eigen::Index axes)
      : x_desired(Eigen::VectorXd::Zero(axes)), xdot_desired(Eigen::VectorXd::Zero(axes)) {}
  Eigen::VectorXd x_desired;
  Eigen::VectorXd xdot_desired;
  bool at_bound = false;  ///< some axis is on its velocity or workspace bound
  bool fault = false;     ///< the input was not finite; nothing was integrated
};

struct PidAdmittanceParams {
  double dt = 0;                     ///< control period, s, > 0 (no default: the loop's)
  Eigen::VectorXd B;                 ///< B_a, proportional (Eq. 14), >= 0
  Eigen::VectorXd D;                 ///< D_a, integral, >= 0
  Eigen::VectorXd M;                 ///< M_a, derivative, >= 0
  double derivative_cutoff_hz = 20;  ///< omega_c / (2 pi) of the derivative filter
  ReferenceBounds bounds;
};

struct PidAdmittanceState {
  explicit PidAdmittanceState(Eigen::Index axes);
  Eigen::VectorXd force_previous;     ///< deadbanded f at the previous sample
  Eigen::VectorXd force_integral;     ///< integral of f
  Eigen::VectorXd force_derivative;   ///< filtered fdot
  Eigen::VectorXd velocity_previous;  ///< xdot_d at the previous sample
  Eigen::VectorXd x_desired;          ///< x_d
};

class PidAdmittance {
 public:
  explicit PidAdmittance(PidAdmittanceParams params);
  /// Clears the integrators and puts the reference at x0 (the current pose, typically).
  void reset(const Eigen::Ref<const Eigen::VectorXd>& x0, PidAdmittanceState& state) const noexcept;
  void update(const Eigen::Ref<const Eigen::VectorXd>& force, PidAdmittanceState& state,
              ReferenceOutput& output) const noexcept;
  Eigen::Index axes() const { return params_.B.size(); }
  const PidAdmittanceParams& params() const { return params_; }

 private:
  PidAdmittanceParams params_;
  double filter_pole_;  // a of g_k = a g_{k-1} + b (f_k - f_{k-1})
  double filter_gain_;  // b
};

struct ImpedanceFilterParams {
  double dt = 0;      ///< control period, s, > 0 (no default: the loop's)
  Eigen::VectorXd M;  ///< M_i, > 0
  Eigen::VectorXd B;  ///< B_i, >= 0
  Eigen::VectorXd D;  ///< D_i, >= 0
  ReferenceBounds bounds;
};

struct ImpedanceFilterState {
  explicit ImpedanceFilterState(Eigen::Index axes);
  Eigen::VectorXd force_previous;
  Eigen::VectorXd offset;    ///< x_d - x_d(0)
  Eigen::VectorXd velocity;  ///< xdot_d
  Eigen::VectorXd origin;    ///< x_d(0)
};

class ImpedanceFilter {
 public:
  explicit ImpedanceFilter(ImpedanceFilterParams params);
  void reset(const Eigen::Ref<const Eigen::VectorXd>& x0,
             ImpedanceFilterState& state) const noexcept;
  void update(const Eigen::Ref<const Eigen::VectorXd>& force, ImpedanceFilterState& state,
              ReferenceOutput& output) const noexcept;
  Eigen::Index axes() const { return params_.M.size(); }
  const ImpedanceFilterParams& params() const { return params_; }

 private:
  ImpedanceFilterParams params_;
  // Per axis, s_k = Phi s_{k-1} + Gamma (f_k + f_{k-1}) with s = (x_d - x_d(0), xdot_d).
  Eigen::Matrix<double, 4, Eigen::Dynamic> phi_;  // columns: Phi(0,0) Phi(0,1) Phi(1,0) Phi(1,1)
  Eigen::Matrix<double, 2, Eigen::Dynamic> gamma_;
};

}  // namespace exoctl
