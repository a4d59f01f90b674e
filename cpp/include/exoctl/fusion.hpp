#pragma once
// Multi-sensor wrench fusion (seed 000, Sec. III, end):
//
//   f_i   = R_i F_i                               force of sensor i in the base frame
//   tau_i = R_i Gamma_i + r_i x f_i               r_i from the reference point to sensor i,
//                                                 for sensors off the reference (moment arm on)
//   tau_i = R_i Gamma_i                           for a sensor at the reference (moment arm off)
//   f_0   = sum_i w_i f_i,   tau_0 = sum_i v_i tau_i
//
// Reading: the seed writes r_3 x F_1 with F_1 in the sensor frame; the physical moment is
// r x (R F), the base-frame force, which is what is computed. The seed's EXO-UL7 uses moment arms
// for Force Sensor-1 and -2 (cuffs, off the axes) and not for Force Sensor-3 (the handle).
//
// Inputs (N sensors, any frames):
//   rotation_base_sensor  3 x 3N  [R_1 ... R_N], R_i maps sensor-frame vectors to the base frame
//   position_base_sensor  3 x N   sensor origins in the base frame, m
//   force_sensor          3 x N   F_i in each sensor's own frame, N
//   torque_sensor         3 x N   Gamma_i in each sensor's own frame, N m (zeros for 3-axis)
//   reference_base        3       point the torques are taken about (seed: the base origin), m
// Output: wrench_base = [f_0; tau_0], N and N m, base frame.
// Stateless: update() is const, noexcept and allocation-free.

#include <Eigen/Core>
#include <vector>

namespace exoctl {

struct WrenchFusionParams {
  Eigen::VectorXd force_weights;   ///< w_i, one per sensor, >= 0
  Eigen::VectorXd torque_weights;  ///< v_i, one per sensor, >= 0
  std::vector<bool> moment_arm;    ///< per sensor: add r_i x f_i to its torque
};

class WrenchFusion {
 public:
  explicit WrenchFusion(WrenchFusionParams params);

  void update(const Eigen::Ref<const Eigen::Matrix3Xd>& rotation_base_sensor,
              const Eigen::Ref<const Eigen::Matrix3Xd>& position_base_sensor,
              const Eigen::Ref<const Eigen::Matrix3Xd>& force_sensor,
              const Eigen::Ref<const Eigen::Matrix3Xd>& torque_sensor,
              const Eigen::Ref<const Eigen::Vector3d>& reference_base,
              Eigen::Matrix<double, 6, 1>& wrench_base) const noexcept;

  Eigen::Index sensor_count() const { return params_.force_weights.size(); }
  const WrenchFusionParams& params() const { return params_; }

 private:
  WrenchFusionParams params_;
};

}  // namespace exoctl
