#pragma once
// Pointwise quantities of Theorem 1 (seed 000, Eq. 21) over a joint-space workspace:
//
//   M_x = J^-T M J^-1                        task-space inertia (Eq. 5), eigenvalues for P1 (Eq. 6)
//   g_x = J^-T g                             task-space gravity (Eq. 5)
//   k_g(q) = || dg_x/dx ||_2 = || (dg_x/dq) J^-1 ||_2      local Lipschitz constant of P3 (Eq. 10)
//   k_c(q, u) = || C_x u ||,  |u| = 1,  C_x xdot = J^-T (C(q, dq) dq - M J^-1 Jdot dq),
//                             dq = J^-1 xdot                   the quadratic form of P2 (Eq. 7)
//
// J is the n x n task Jacobian: the augmented J = [J_1; hdot^T] of Eqs. 3-4 (task_space.hpp) when
// the moving joints number task rows + 1, the plain square J_1 when they number the task rows.
// J_1 is a selection of rows of the frame's geometric Jacobian [v; w] in base-frame axes
// (kinematics.hpp): {0, 1, 2} a position task, {0, ..., 5} a pose task, or any two rows for a
// planar arm (handled with the plain square J_1, as AugmentedTaskSpace takes 3 or 6 rows).
//
// Only the `joints` (revolute or prismatic, one coordinate each) move; every other joint is held
// at q_fixed (locked: its rows and columns of M and g are dropped, a passive joint is treated as
// rigid). M is pinocchio's crba (MJCF armature included), g computeGeneralizedGravity, C dq
// nonLinearEffects - g.
//
// Derivatives by finite differences, documented: dg_x/dq along each column d_j of J^-1 by a
// forward difference of step h / |d_j| (h = fd_step), and Jdot dq by a central difference of J
// along dq. The sup over x of |dg_x/dx| is the Lipschitz constant of g_x on a convex region of
// task space where g_x is smooth; with the augmented row x_a is only defined through its rate
// (xdot_a = hdot^T dq), and k_g is read as the bound of |d/dt g_x| / |xdot| that the proof uses.
//
// A Certifier is constant; a CertifierState holds every buffer of one thread. evaluate() is
// noexcept and allocation-free; evaluate_batch() splits the samples over threads, each with its
// own state (pinocchio's Model/Data rule).

#include <Eigen/Core>
#include <Eigen/Eigenvalues>
#include <Eigen/LU>
#include <optional>
#include <pinocchio/multibody/data.hpp>
#include <pinocchio/multibody/model.hpp>
#include <string>
#include <vector>

#include "exoctl/kinematics.hpp"
#include "exoctl/task_space.hpp"

namespace exoctl {

struct CertifierParams {
  std::string frame;           ///< task frame (MJCF site, body or joint)
  std::vector<int> task_rows;  ///< rows of [v; w] forming J_1: 2 (planar), 3 or 6 of 0..5
  std::vector<int> joints;     ///< indices of the moving joints in pinocchio's v
  Eigen::VectorXd q_fixed;     ///< nq, configuration of the joints not in `joints`
  AugmentedTaskSpaceParams augmentation;  ///< b has joints.size() entries when augmented
  double fd_step = 1e-6;                  ///< h, finite-difference step in joint space, rad
};

/// One configuration's numbers.
struct CertifierSample {
  double lambda_min = 0;     ///< lambda_m(M_x)
  double lambda_max = 0;     ///< lambda_M(M_x)
  double lipschitz_g = 0;    ///< k_g(q) = |dg_x/dx|_2
  double coriolis = 0;       ///< k_c(q, u) = |C_x u| for the given unit u
  double max_abs_entry = 0;  ///< max_ij |(M_x)_ij| (Remark 1: lambda_M(M_x) <= n max |m_ij|)
  double sigma_min_J = 0;    ///< smallest singular value of J (conditioning)
};

class Certifier;

/// At most 7 x 7 (6 task rows + 1): the eigensolver's workspace lives on the stack, as Eigen's
/// tridiagonalisation allocates a temporary for a fully dynamic matrix.
using SmallMatrix = Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, 0, 7, 7>;

struct CertifierState {
  explicit CertifierState(const Certifier& certifier);
  KinematicsState kinematics;
  pinocchio::Data data;
  AugmentedTaskSpaceState augmentation_state;
  AugmentedTaskSpaceOutput augmentation;
  Eigen::VectorXd q_full, dq_full;
  Eigen::MatrixXd task_jacobian;                           ///< m x n, J_1
  Eigen::MatrixXd jacobian;                                ///< n x n, J
  Eigen::MatrixXd jacobian_inverse;                        ///< n x n
  Eigen::MatrixXd mass, mass_task;                         ///< M (n x n), M_x
  Eigen::VectorXd gravity, gravity_task, gravity_shifted;  ///< g, g_x, g_x at q + h d
  Eigen::MatrixXd gravity_gradient;                        ///< dg_x/dx
  Eigen::MatrixXd jacobian_plus, jacobian_minus;
  Eigen::VectorXd dq, jdot_dq, coriolis, work;
  SmallMatrix gram;
  Eigen::MatrixXd identity;
  Eigen::PartialPivLU<Eigen::MatrixXd> lu;
  Eigen::SelfAdjointEigenSolver<SmallMatrix> eigen;
};

class Certifier {
 public:
  /// Throws std::invalid_argument naming the field when the frame, rows, joints, q_fixed or the
  /// augmentation do not fit the model.
  Certifier(pinocchio::Model model, CertifierParams params);

  /// \param[in] q_joints values of the moving joints (dim joints()), rad.
  /// \param[in] direction u, task-space velocity direction for k_c (dim joints(), normalised here).
  void evaluate(const Eigen::Ref<const Eigen::VectorXd>& q_joints,
                const Eigen::Ref<const Eigen::VectorXd>& direction, CertifierState& state,
                CertifierSample& sample) const noexcept;

  /// Rows of q (N x n) and directions (N x n); out (N x 6) columns as CertifierSample's fields.
  void evaluate_batch(const Eigen::Ref<const Eigen::MatrixXd>& q,
                      const Eigen::Ref<const Eigen::MatrixXd>& directions, int threads,
                      Eigen::Ref<Eigen::MatrixXd> out) const;

  /// J (n x n), M_x and g_x at one configuration, for checks (allocates).
  void task_quantities(const Eigen::Ref<const Eigen::VectorXd>& q_joints, Eigen::MatrixXd& jacobian,
                       Eigen::MatrixXd& mass_task, Eigen::VectorXd& gravity_task) const;

  Eigen::Index joints() const { return static_cast<Eigen::Index>(params_.joints.size()); }
  Eigen::Index task_rows() const { return static_cast<Eigen::Index>(params_.task_rows.size()); }
  bool augmented() const { return joints() == task_rows() + 1; }
  const pinocchio::Model& model() const { return model_; }
  const Kinematics& kinematics() const { return kinematics_; }
  const AugmentedTaskSpace* augmentation() const {
    return augmentation_ ? &*augmentation_ : nullptr;
  }
  const CertifierParams& params() const { return params_; }

 private:
  /// J(q) for the current q_full into `jacobian` (n x n).
  void jacobian_at(CertifierState& state, Eigen::MatrixXd& jacobian) const noexcept;
  /// g_x at q_full into `gravity_task`, with J and its LU in the state.
  void gravity_task_at(CertifierState& state, Eigen::VectorXd& gravity_task) const noexcept;
  void set_joints(const Eigen::Ref<const Eigen::VectorXd>& q_joints,
                  CertifierState& state) const noexcept;

  pinocchio::Model model_;
  CertifierParams params_;
  Kinematics kinematics_;
  std::optional<AugmentedTaskSpace> augmentation_;  ///< set when augmented()
  std::vector<int> q_index_;
};

}  // namespace exoctl
