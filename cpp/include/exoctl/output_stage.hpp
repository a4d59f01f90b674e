#pragma once
// Output stage shared by every controller: the last thing before the actuators.
//
//   tau_out_j = clamp(tau_j, -tau_max_j, tau_max_j)      when every tau_j is finite
//   tau_out   = 0 and fault                               when any tau_j (or any input) is not
//
// A NaN or Inf never reaches an actuator. The full safety supervisor is a separate component.

#include <Eigen/Core>

namespace exoctl {

struct TorqueFlags {
  bool saturated = false;  ///< some joint was clamped to its limit
  bool fault = false;      ///< a non-finite input or torque; zero torque was commanded
};

class TorqueOutput {
 public:
  /// \param[in] torque_limit per joint, > 0 (inf for none), N m.
  explicit TorqueOutput(Eigen::VectorXd torque_limit);

  /// Saturates tau in place; zeroes it when it (or input_finite == false) is not finite.
  TorqueFlags apply(Eigen::Ref<Eigen::VectorXd> tau, bool input_finite = true) const noexcept;

  const Eigen::VectorXd& torque_limit() const { return torque_limit_; }
  Eigen::Index joints() const { return torque_limit_.size(); }

 private:
  Eigen::VectorXd torque_limit_;
};

}  // namespace exoctl
