#include "exoctl/output_stage.hpp"

#include "exoctl/params.hpp"

namespace exoctl {

TorqueOutput::TorqueOutput(Eigen::VectorXd torque_limit) : torque_limit_(std::move(torque_limit)) {
  params::require(torque_limit_.size() > 0, "torque_limit must have at least one joint");
  params::require_bound("torque_limit", torque_limit_);
}

TorqueFlags TorqueOutput::apply(Eigen::Ref<Eigen::VectorXd> tau, bool input_finite) const noexcept {
  TorqueFlags flags;
  if (!input_finite || tau.size() != torque_limit_.size() || !tau.allFinite()) {
    tau.setZero();
    flags.fault = true;
    return flags;
  }
  for (Eigen::Index j = 0; j < tau.size(); ++j) {
    if (tau[j] > torque_limit_[j]) {
      tau[j] = torque_limit_[j];
      flags.saturated = true;
    } else if (tau[j] < -torque_limit_[j]) {
      tau[j] = -torque_limit_[j];
      flags.saturated = true;
    }
  }
  return flags;
}

}  // namespace exoctl
