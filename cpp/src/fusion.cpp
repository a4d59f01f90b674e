#include "exoctl/fusion.hpp"

#include <Eigen/Geometry>

#include "exoctl/params.hpp"

namespace exoctl {

WrenchFusion::WrenchFusion(WrenchFusionParams params) : params_(std::move(params)) {
  const Eigen::Index n = params_.force_weights.size();
  params::require(n > 0, "force_weights must name at least one sensor");
  params::require_size("torque_weights", params_.torque_weights, n);
  params::require(static_cast<Eigen::Index>(params_.moment_arm.size()) == n,
                  "moment_arm must have " + std::to_string(n) + " entries, got " +
                      std::to_string(params_.moment_arm.size()));
  params::require_positive("force_weights", params_.force_weights, true);
  params::require_positive("torque_weights", params_.torque_weights, true);
}

void WrenchFusion::update(const Eigen::Ref<const Eigen::Matrix3Xd>& rotation_base_sensor,
                          const Eigen::Ref<const Eigen::Matrix3Xd>& position_base_sensor,
                          const Eigen::Ref<const Eigen::Matrix3Xd>& force_sensor,
                          const Eigen::Ref<const Eigen::Matrix3Xd>& torque_sensor,
                          const Eigen::Ref<const Eigen::Vector3d>& reference_base,
                          Eigen::Matrix<double, 6, 1>& wrench_base) const noexcept {
  wrench_base.setZero();
  for (Eigen::Index i = 0; i < sensor_count(); ++i) {
    const auto rotation = rotation_base_sensor.middleCols<3>(3 * i);
    const Eigen::Vector3d force = rotation * force_sensor.col(i);
    Eigen::Vector3d torque = rotation * torque_sensor.col(i);
    if (params_.moment_arm[static_cast<std::size_t>(i)]) {
      torque += (position_base_sensor.col(i) - reference_base).cross(force);
    }
    wrench_base.head<3>() += params_.force_weights[i] * force;
    wrench_base.tail<3>() += params_.torque_weights[i] * torque;
  }
}

}  // namespace exoctl
