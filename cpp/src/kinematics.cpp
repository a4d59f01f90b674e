#include "exoctl/kinematics.hpp"

#include <algorithm>
#include <pinocchio/algorithm/frames.hpp>
#include <pinocchio/algorithm/jacobian.hpp>
#include <stdexcept>

namespace exoctl {

namespace {

// A name may be both a body and a site (pinocchio keeps both); the site is the one meant.
pinocchio::FrameIndex find_frame(const pinocchio::Model& model, const std::string& name) {
  for (const auto type : {pinocchio::OP_FRAME, pinocchio::BODY, pinocchio::JOINT}) {
    if (model.existFrame(name, type)) return model.getFrameId(name, type);
  }
  std::string known;
  for (const auto& frame : model.frames) {
    if (frame.type == pinocchio::OP_FRAME || frame.type == pinocchio::BODY) {
      known += (known.empty() ? "" : ", ") + frame.name;
    }
  }
  throw std::invalid_argument("unknown frame '" + name + "'; known frames: " + known);
}

}  // namespace

Kinematics::Kinematics(pinocchio::Model model, KinematicsParams params)
    : model_(std::move(model)), params_(std::move(params)), names_(params_.frames) {
  names_.insert(names_.end(), params_.pose_frames.begin(), params_.pose_frames.end());
  if (names_.empty()) throw std::invalid_argument("frames must name at least one frame");
  for (const auto& name : names_) {
    if (std::count(names_.begin(), names_.end(), name) > 1) {
      throw std::invalid_argument("frame '" + name + "' is listed twice");
    }
    frame_ids_.push_back(find_frame(model_, name));
  }
}

std::size_t Kinematics::frame_index(const std::string& name) const {
  const auto it = std::find(names_.begin(), names_.end(), name);
  if (it == names_.end()) {
    throw std::invalid_argument("frame '" + name + "' is not computed by this Kinematics");
  }
  return static_cast<std::size_t>(it - names_.begin());
}

KinematicsState::KinematicsState(const Kinematics& kinematics)
    : data(kinematics.model()),
      position_base(kinematics.frame_names().size(), Eigen::Vector3d::Zero()),
      rotation_base(kinematics.frame_names().size(), Eigen::Matrix3d::Identity()),
      jacobian_base(kinematics.jacobian_count(),
                    Eigen::Matrix<double, 6, Eigen::Dynamic>::Zero(6, kinematics.model().nv)) {}

void Kinematics::update(const Eigen::Ref<const Eigen::VectorXd>& q,
                        KinematicsState& state) const noexcept {
  // One pass gives joint placements and the joint Jacobians in the world frame.
  pinocchio::computeJointJacobians(model_, state.data, q);
  for (std::size_t i = 0; i < frame_ids_.size(); ++i) {
    const pinocchio::SE3& pose = pinocchio::updateFramePlacement(model_, state.data, frame_ids_[i]);
    state.position_base[i] = pose.translation();
    state.rotation_base[i] = pose.rotation();
    if (i >= params_.frames.size()) continue;
    // getFrameJacobian writes only the columns of the frame's supporting joints.
    state.jacobian_base[i].setZero();
    pinocchio::getFrameJacobian(model_, state.data, frame_ids_[i], pinocchio::LOCAL_WORLD_ALIGNED,
                                state.jacobian_base[i]);
  }
}

}  // namespace exoctl
