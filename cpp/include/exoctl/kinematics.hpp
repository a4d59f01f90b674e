#pragma once
// Kinematics of named frames on a pinocchio model (exoctl/models/robot_model.hpp builds it from
// a robot file).
//
//   x_frame = K(q):   p_base_frame (m) and R_base_frame, the frame's pose in the base frame
//   J_frame(q):       6 x nv geometric Jacobian, [v; w] = J dq, where v is the velocity of the
//                     frame origin and w the angular velocity, both in base-frame axes
//                     (pinocchio's LOCAL_WORLD_ALIGNED; MuJoCo's mj_jacSite).
//
// Seed 000 (Sec. II, Eqs. 1-3) needs x_1 = K(q) and J_1 at the end effector and the rotations
// R_1^3, R_1^5, R_1^7 and positions r_3, r_5 of the force sensors (Sec. III); seed 003 (Eq. 20,
// Table I) needs R_b^5, d_b^5. All of them are frames here.
//
// Model / Data split as in pinocchio: Kinematics is constant after construction;
// KinematicsState holds every buffer, sized once; update() is noexcept and allocation-free.

#include <Eigen/Core>
#include <pinocchio/multibody/data.hpp>
#include <pinocchio/multibody/model.hpp>
#include <string>
#include <vector>

namespace exoctl {

struct KinematicsParams {
  /// Frames whose pose and Jacobian are computed, by name: MJCF sites first, then bodies, then
  /// joints.
  std::vector<std::string> frames;
  /// Frames whose pose only is computed (sensor frames, say); they follow `frames` in the
  /// state's position_base and rotation_base.
  std::vector<std::string> pose_frames = {};
};

class Kinematics;

/// Preallocated buffers for one thread (pinocchio's Data plus the per-frame results).
struct KinematicsState {
  explicit KinematicsState(const Kinematics& kinematics);

  pinocchio::Data data;
  std::vector<Eigen::Vector3d> position_base;  ///< frame origin in the base frame, m (all frames)
  std::vector<Eigen::Matrix3d> rotation_base;  ///< R_base_frame (columns: frame axes in base)
  std::vector<Eigen::Matrix<double, 6, Eigen::Dynamic>> jacobian_base;  ///< 6 x nv, [v; w]
                                                                        ///< (params.frames only)
};

class Kinematics {
 public:
  /// Throws std::invalid_argument when a frame name is unknown or listed twice.
  Kinematics(pinocchio::Model model, KinematicsParams params);

  /// Computes position_base and rotation_base of every frame, jacobian_base of params.frames.
  /// \param[in] q joint configuration (dim model().nq), rad.
  /// \param[in,out] state buffers made by KinematicsState(*this).
  void update(const Eigen::Ref<const Eigen::VectorXd>& q, KinematicsState& state) const noexcept;

  const pinocchio::Model& model() const { return model_; }
  /// params.frames followed by params.pose_frames: the order of the state's vectors.
  const std::vector<std::string>& frame_names() const { return names_; }
  std::size_t jacobian_count() const { return params_.frames.size(); }
  /// Position of `name` in frame_names(); throws std::invalid_argument when absent.
  std::size_t frame_index(const std::string& name) const;

 private:
  pinocchio::Model model_;
  KinematicsParams params_;
  std::vector<std::string> names_;
  std::vector<pinocchio::FrameIndex> frame_ids_;
};

}  // namespace exoctl
