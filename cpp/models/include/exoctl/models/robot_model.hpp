#pragma once
// The controllers' pinocchio model of a robot file, built from MuJoCo's compiled model.
//
// MuJoCo's compiler resolves every MJCF construct (frames, childclass defaults, euler sequences,
// angle="degree", inertia from geoms, URDF links and joints) into body frames, joint axes and
// anchors, and inertias. The pinocchio model is built from those numbers, so the simulator and
// the controllers read one description of the robot:
//
//   body b:   placement body_pos/body_quat in its parent body; inertia body_mass at body_ipos,
//             principal axes body_iquat, principal moments body_inertia
//   joint j:  one pinocchio joint per MuJoCo hinge (revolute) or slide (prismatic), on the axis
//             jnt_axis through the anchor jnt_pos (body frame), at q - qpos0 (MuJoCo moves a
//             joint from its reference qpos0); qpos and qvel indices equal MuJoCo's
//   frames:   JOINT per joint, BODY per body (URDF links, fixed-joint children included),
//             OP_FRAME per site; unnamed objects are "body<i>", "site<i>", "joint<i>"
//   per dof:  armature (added to M by crba), damping, frictionloss; position limits of limited
//             joints; gravity opt.gravity
//
// Not real-time: loading allocates and throws.

#include <mujoco/mujoco.h>

#include <pinocchio/multibody/model.hpp>
#include <string>

namespace exoctl::models {

/// The pinocchio model of a compiled MuJoCo model.
/// Throws std::invalid_argument naming the joint when a joint is neither a hinge nor a slide.
pinocchio::Model pinocchio_model(const mjModel& m);

/// Compiles a robot file (MJCF or URDF) with MuJoCo, static bodies kept (a URDF's fixed-joint
/// links stay frames), and returns pinocchio_model() of it.
/// Throws std::invalid_argument naming the file and MuJoCo's message when it does not compile.
pinocchio::Model load_robot_model(const std::string& path);

/// pinocchio's text archive of load_robot_model(path), read back by pinocchio's Python bindings
/// (pin.Model().loadFromString): the Python side uses the very model the controllers use.
std::string robot_model_archive(const std::string& path);

}  // namespace exoctl::models
