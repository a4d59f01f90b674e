#pragma once
// Regressor-free second-order sliding-mode force/position control, seed 003, Eqs. (8)-(16),
// with the plane constraint of Eq. (21) and the time-base generator of Remark 4.5.
//
// Errors:  dq_err = q - q_d;   dlambda = lambda - lambda_d;   Delta_F = int(dlambda);
//          Delta_F2 = int(Delta_F)
// Position surfaces (12), (13), (10):
//   S_p  = (dq - dq_d) + alpha_1(t) dq_err,     S_dp = S_p(t0) exp(-rho_0 (t - t0))
//   S_qp = S_p - S_dp,                          S_vp = S_qp + gamma_1 int(sgn(S_qp))
// Force surfaces (14), (15), (11):
//   S_F  = Delta_F + alpha_2 Delta_F2,          S_dF = S_F(t0) exp(-rho_1 (t - t0))
//   S_qF = S_F - S_dF,                          S_vF = S_qF + gamma_2 int(sgn(S_qF))
// Projector onto the null space of J_phi (1 x n):  Q = I - J_phi^T (J_phi J_phi^T)^-1 J_phi
// Nominal reference (8) and the orthogonalized sliding surface (9):
//   qdot_r = Q (dq_d - alpha_1 dq_err + S_dp - gamma_1 int(sgn(S_qp)))
//            + beta J_phi^T (S_qF + gamma_2 int(sgn(S_qF)))
//   S_r    = Q S_vp - beta J_phi^T S_vF
// Control (16), second form:
//   tau = -K_d S_r + J_phi^T / |J_phi J_phi^T| * ( -lambda_d + eta (Delta_F + alpha_2 Delta_F2)
//                                                  + eta tanh(mu S_qF) + eta gamma_2 int(sgn(S_qF))
//                                                  )
//
// Readings of the garbled seed, stated:
//  - "J_phi^I" in Eqs. (9) and (16) is read as J_phi^T: the second line of (16) prints J_phi^T,
//    and (8) uses J_phi^T. (8) with (7) gives S_r = Q S_vp + beta J_phi^T S_vF on the
//    constraint, (9) prints Q S_vp - beta J_phi^T S_vF: one sign is a misprint. (9)'s is kept:
//    with (6)'s J_phi^T lambda (lambda pushes the robot along +J_phi) and (16)'s + eta Delta_F,
//    a force above lambda_d must push the robot along +J_phi, which -K_d S_r does only with
//    (9)'s sign; with (8)'s, K_d beta S_vF pushes the other way against eta's feedback
//    (eta / |J_phi|^2 ~ 31 against K_d beta = 8 N/(N s) on the L-Exos: 23 instead of 39).
//    qdot_r is output with (9)'s sign, + beta J_phi^T S_vF.
//  - gamma_1 int(sgn(S_qp)) is kept tangent to the surface (its J_phi part removed each step):
//    Q removes that part in (9) anyway, but unremoved it would grow unobserved and leak into the
//    tangent space as J_phi turns with q (position error growing over repetitions).
//  - S_r is computed from (9), not as dq - qdot_r: the two differ off the constraint by the
//    measured normal velocity J_phi^T (J_phi dq) / |J_phi|^2, physically zero on the surface but
//    in a measurement encoder noise that K_d would feed straight into the contact force.
//  - Eq. (13) prints p_0 and the text rho_0, rho_1; the experiments give rho_1 = rho_2 = 200. Here
//    rho_position (rho_0, S_dp) and rho_force (rho_1, S_dF).
//  - The double integral Delta_F2 integrates Delta_F from t0 (the two lower limits t1, t0 of the
//    seed coincide).
//  - S_F(t0) in (15). In continuous time, with Delta_F and Delta_F2 both from t0, S_F(t0) = 0 and
//    (15) is identically 0: rho_1 would act on nothing. (15) is (13)'s twin: it makes S_qF(t0) = 0,
//    the sliding regime "for all time" of Theorem 3.1 with no reaching phase, which matters only
//    where S_F(t0) != 0. The sampled law has such an S_F(t0): its integrals are rectangle sums that
//    include the current sample, so after the first sample Delta_F = dt (lambda - lambda_d)(t0)
//    and S_F(t0) = dt (1 + alpha_2 dt) (lambda - lambda_d)(t0). S_dF = S_F(t0) exp(-rho_1 (t - t0))
//    is kept as printed with that S_F(t0), as S_dp uses the S_p of the first sample. Its size is
//    dt times the force error at t0 (7.5e-4 N s for 2.5 N at 0.3 ms): rho_1 changes the torque,
//    by that much, over the first few 1 / rho_1. Not taken: an outer integral of Delta_F2 from an
//    earlier t1 (the print's t1), which would need the force before the controller starts.
//  - (16)'s first form, eta S_vF + eta S_dF, equals its second form for any S_dF (S_vF carries
//    -S_dF): S_dF acts through S_qF alone, in tanh(mu S_qF), sgn(S_qF) and S_vF in S_r.
//  - lambda is the measured normal force the constraint exerts on the robot along grad(phi), in N,
//    the Lagrange multiplier of Eq. (3); J_phi = grad(phi)^T J_p(q) with grad(phi) = (A, B, C).
// Time-base generator (Remark 4.5: it shapes alpha_1 and alpha_2): alpha_1(t) = alpha_1 +
// alpha_tbg(t) and alpha_2(t) = alpha_2 + alpha_tbg(t) when enabled (time_base_generator.hpp).
// On S_qp = 0 the position error obeys edot = -alpha_1(t) e and reaches the TBG fraction at t_b;
// on S_qF = 0 the force integral obeys d(Delta_F)/dt = -alpha_2(t) Delta_F likewise; alpha_1 and
// alpha_2 keep them there after t_b, where alpha_tbg is 0.
// Position-only mode (Sec. VI-A, force_control = false): Q = I and every force term is 0.
// Units: q in rad, lambda in N, tau in N m; Kd in N m s/rad; alpha_1, rho in 1/s.
// Output stage: torque saturation; non-finite input -> zero torque, fault, state untouched.
// update() is noexcept and allocation-free.

#include <Eigen/Core>

#include "exoctl/output_stage.hpp"
#include "exoctl/time_base_generator.hpp"

namespace exoctl {

/// phi(x) = A x + B y + C z - D (Eq. 21); J_phi = (A, B, C)^T J_p(q).
struct PlaneConstraint {
  Eigen::Vector3d normal = Eigen::Vector3d::UnitZ();  ///< (A, B, C)
  double offset = 0;                                  ///< D, m when |normal| = 1
  double value(const Eigen::Vector3d& position) const noexcept {
    return normal.dot(position) - offset;
  }
  /// J_phi (as a column, n) from the position Jacobian J_p (3 x n).
  void jacobian(const Eigen::Ref<const Eigen::MatrixXd>& position_jacobian,
                Eigen::Ref<Eigen::VectorXd> constraint_jacobian) const noexcept {
    constraint_jacobian.noalias() = position_jacobian.transpose() * normal;
  }
};

struct SlidingModeParams {
  double dt = 0;              ///< control period, s, > 0 (no default: the loop's)
  Eigen::VectorXd Kd;         ///< K_d, diagonal, > 0
  Eigen::VectorXd alpha1;     ///< alpha_1, diagonal, > 0
  Eigen::VectorXd gamma1;     ///< gamma_1, diagonal, >= 0
  double alpha2 = 4;          ///< alpha_2 > 0
  double gamma2 = 0;          ///< gamma_2 >= 0
  double rho_position = 200;  ///< rho_0 > 0
  double rho_force = 200;     ///< rho_1 > 0
  double eta = 3.1;           ///< eta > 0
  double beta = 0.8;          ///< beta > 0
  double mu = 10;             ///< mu > 0, slope of tanh(mu S_qF)
  bool force_control = true;
  bool use_time_base_generator = false;
  TimeBaseGeneratorParams time_base_generator;
  Eigen::VectorXd torque_limit;  ///< per joint, N m
};

struct SlidingModeInput {
  explicit SlidingModeInput(Eigen::Index joints);
  double time = 0;        ///< t, s (t0 is the time of the first update after reset)
  Eigen::VectorXd q, dq;  ///< measured, rad and rad/s
  Eigen::VectorXd q_desired, dq_desired;
  double lambda = 0;                    ///< measured constraint force, N
  double lambda_desired = 0;            ///< N
  Eigen::VectorXd constraint_jacobian;  ///< J_phi as a column, n
};

struct SlidingModeState {
  explicit SlidingModeState(Eigen::Index joints);
  bool started = false;
  double start_time = 0;                   ///< t0
  Eigen::VectorXd surface_position_start;  ///< S_p(t0)
  double surface_force_start = 0;          ///< S_F(t0)
  Eigen::VectorXd sign_integral_position;  ///< int(sgn(S_qp))
  double force_integral = 0;               ///< Delta_F
  double force_double_integral = 0;        ///< Delta_F2
  double sign_integral_force = 0;          ///< int(sgn(S_qF))
};

struct SlidingModeOutput {
  explicit SlidingModeOutput(Eigen::Index joints);
  Eigen::VectorXd tau;
  Eigen::VectorXd S_p, S_dp, S_qp, S_vp, S_r, qdot_r, alpha1;
  double S_F = 0, S_dF = 0, S_qF = 0, S_vF = 0;
  double alpha2 = 0;  ///< alpha_2(t) used this step (with the time-base generator's part)
  TorqueFlags flags;
};

class SlidingModeForcePosition {
 public:
  SlidingModeForcePosition(Eigen::Index joints, SlidingModeParams params);
  void reset(SlidingModeState& state) const noexcept;
  /// Bumpless engagement, after reset and before the first update: presets the sign integrals so
  /// that the first command, with lambda_desired at t0, is `torque` (e.g. the device's gravity
  /// hold plus the push -J_phi lambda_d). Without it the first command is (16)'s feed-forward
  /// -J_phi lambda_d / |J_phi|^2 alone: on the L-Exos (|J_phi|^2 ~ 0.1 m^2) a 26 N push for
  /// lambda_d = 2.5 N, and no gravity support. Only what the integrals carry is preset: nothing
  /// along joints with gamma_1 = 0, nothing along J_phi when gamma_2 = 0.
  /// Ignored after the first update or for non-finite input.
  void engage(const Eigen::Ref<const Eigen::VectorXd>& torque,
              const Eigen::Ref<const Eigen::VectorXd>& constraint_jacobian, double lambda_desired,
              SlidingModeState& state) const noexcept;
  void update(const SlidingModeInput& input, SlidingModeState& state,
              SlidingModeOutput& output) const noexcept;
  Eigen::Index joints() const { return joints_; }
  const SlidingModeParams& params() const { return params_; }

 private:
  Eigen::Index joints_;
  SlidingModeParams params_;
  TimeBaseGenerator time_base_generator_;
  TorqueOutput output_stage_;
};

}  // namespace exoctl
