#pragma once
// Model-based joint velocity observer for quantized encoders (seed 003 Remark 4.6 leaves sensor
// noise to "well-established filtering techniques"; this is the textbook one for a known model).
//
// Each control period T, with q_m the encoder reading, tau the torque applied over the coming
// period and f_s a force sensor's reading (sensor frame):
//
//   correct   e = q_m - q^,   q^ += alpha e,   v^ += (beta / T) e,   d^ += (2 gamma / T^2) e
//   predict   a = M(q^)^-1 (tau + J_s(q^)^T f_s - C(q^, v^) v^ - g(q^) - B_0 v^) + d^
//             q^ += T v^ + T^2 a / 2,   v^ += T a
//
// M, C, g by pinocchio's ABA (armature included); B_0 the model's viscous damping (MJCF); J_s the
// linear part of the sensor frame's LOCAL Jacobian. d^ is an unknown-acceleration state (friction,
// unmeasured loads, model error): with it a constant model error leaves no velocity bias.
// (alpha, beta, gamma) put the three poles of the estimation error at exp(-2 pi f_o T), f_o =
// bandwidth_hz: for z^3 + (alpha + beta + gamma - 3) z^2 + (3 - 2 alpha - beta + gamma) z +
// (alpha - 1) = (z - p)^3 (the alpha-beta-gamma filter's error polynomial).
//
// What is modelled follows the joints without the lag of a low-pass of differentiated counts;
// only what is not (here: the moments the 3-axis sensor does not measure, Coulomb friction) is
// followed at bandwidth_hz. reset(), correct() and predict() are noexcept and allocation-free.

#include <Eigen/Core>
#include <pinocchio/multibody/data.hpp>
#include <pinocchio/multibody/model.hpp>
#include <string>

namespace exoctl {

struct VelocityObserverParams {
  double dt = 0;               ///< control period T, s, > 0 (no default: the loop's)
  double bandwidth_hz = 30.0;  ///< f_o, > 0 and below 1 / (2 pi T)
  std::string force_frame;     ///< frame of a 3-axis force sensor; empty: no sensor
};

class VelocityObserver;

struct VelocityObserverState {
  explicit VelocityObserverState(const VelocityObserver& observer);
  pinocchio::Data data;
  Eigen::VectorXd q, v, disturbance;  ///< q^ (rad), v^ (rad/s), d^ (rad/s^2)
  Eigen::VectorXd torque, acceleration;
  Eigen::Matrix<double, 6, Eigen::Dynamic> jacobian;
};

class VelocityObserver {
 public:
  /// Throws std::invalid_argument naming the field (a non-revolute model, an unknown frame, ...).
  VelocityObserver(pinocchio::Model model, VelocityObserverParams params);

  /// Starts at rest at q (rad), with no disturbance estimate.
  void reset(const Eigen::Ref<const Eigen::VectorXd>& q,
             VelocityObserverState& state) const noexcept;
  /// correct with the new reading q_measured; the estimate is then state.v.
  void correct(const Eigen::Ref<const Eigen::VectorXd>& q_measured,
               VelocityObserverState& state) const noexcept;
  /// predict over one period under tau (nv, N m) and the sensor force (sensor frame, N; ignored
  /// without force_frame). Non-finite inputs leave the prediction to the disturbance state alone.
  void predict(const Eigen::Ref<const Eigen::VectorXd>& tau, const Eigen::Vector3d& force,
               VelocityObserverState& state) const noexcept;

  const pinocchio::Model& model() const { return model_; }
  const VelocityObserverParams& params() const { return params_; }
  /// (alpha, beta, gamma) of the header.
  const Eigen::Vector3d& gains() const { return gains_; }

 private:
  pinocchio::Model model_;
  VelocityObserverParams params_;
  pinocchio::FrameIndex force_frame_ = 0;
  bool has_force_ = false;
  Eigen::Vector3d gains_;
};

}  // namespace exoctl
