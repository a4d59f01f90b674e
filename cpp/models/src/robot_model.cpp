#include "exoctl/models/robot_model.hpp"

#include <memory>
#include <pinocchio/multibody/joint.hpp>
#include <pinocchio/serialization.hpp>
#include <stdexcept>
#include <vector>

namespace exoctl::models {

namespace {

std::string name_of(const mjModel& m, mjtObj type, int id, const char* fallback) {
  const char* name = mj_id2name(&m, type, id);
  return name && *name ? std::string(name) : fallback + std::to_string(id);
}

Eigen::Vector3d vector3(const mjtNum* v) { return Eigen::Vector3d(v[0], v[1], v[2]); }

// MuJoCo stores quaternions (w, x, y, z).
Eigen::Matrix3d rotation(const mjtNum* quat) {
  return Eigen::Quaterniond(quat[0], quat[1], quat[2], quat[3]).normalized().toRotationMatrix();
}

pinocchio::SE3 translation(const Eigen::Vector3d& p) {
  return pinocchio::SE3(Eigen::Matrix3d::Identity(), p);
}

// A joint on a coordinate axis gets pinocchio's specialised (faster) joint.
pinocchio::JointModel joint_model(bool hinge, const Eigen::Vector3d& axis) {
  if (axis == Eigen::Vector3d::UnitX()) {
    return hinge ? pinocchio::JointModel(pinocchio::JointModelRX())
                 : pinocchio::JointModel(pinocchio::JointModelPX());
  }
  if (axis == Eigen::Vector3d::UnitY()) {
    return hinge ? pinocchio::JointModel(pinocchio::JointModelRY())
                 : pinocchio::JointModel(pinocchio::JointModelPY());
  }
  if (axis == Eigen::Vector3d::UnitZ()) {
    return hinge ? pinocchio::JointModel(pinocchio::JointModelRZ())
                 : pinocchio::JointModel(pinocchio::JointModelPZ());
  }
  return hinge ? pinocchio::JointModel(pinocchio::JointModelRevoluteUnaligned(axis))
               : pinocchio::JointModel(pinocchio::JointModelPrismaticUnaligned(axis));
}

}  // namespace

pinocchio::Model pinocchio_model(const mjModel& m) {
  pinocchio::Model model;
  model.gravity.linear(vector3(m.opt.gravity));
  // Per body: the pinocchio joint that carries it, its placement in that joint's frame, and
  // its BODY frame.
  std::vector<pinocchio::JointIndex> carrier(m.nbody, 0);
  std::vector<pinocchio::SE3> in_carrier(m.nbody, pinocchio::SE3::Identity());
  std::vector<pinocchio::FrameIndex> frame(m.nbody, 0);
  for (int b = 1; b < m.nbody; ++b) {
    const int parent = m.body_parentid[b];
    pinocchio::JointIndex joint = carrier[parent];
    pinocchio::FrameIndex previous = frame[parent];
    pinocchio::SE3 placement = in_carrier[parent] * pinocchio::SE3(rotation(m.body_quat + 4 * b),
                                                                   vector3(m.body_pos + 3 * b));
    for (int j = m.body_jntadr[b]; j < m.body_jntadr[b] + m.body_jntnum[b]; ++j) {
      const std::string name = name_of(m, mjOBJ_JOINT, j, "joint");
      const bool hinge = m.jnt_type[j] == mjJNT_HINGE;
      if (!hinge && m.jnt_type[j] != mjJNT_SLIDE) {
        throw std::invalid_argument("joint '" + name + "' is a " +
                                    (m.jnt_type[j] == mjJNT_BALL ? "ball" : "free") +
                                    " joint; exoctl supports hinge and slide joints");
      }
      const Eigen::Vector3d axis = vector3(m.jnt_axis + 3 * j);
      const Eigen::Vector3d anchor = vector3(m.jnt_pos + 3 * j);
      const double reference = m.qpos0[m.jnt_qposadr[j]];
      joint =
          model.addJoint(joint, joint_model(hinge, axis), placement * translation(anchor), name);
      previous = model.addJointFrame(joint, static_cast<int>(previous));
      // MuJoCo turns the body by q - qpos0 about the anchor: the body sits at
      // R(axis, -qpos0) (or -qpos0 along the axis) and -anchor in the joint frame.
      const pinocchio::SE3 unreferenced =
          hinge ? pinocchio::SE3(Eigen::AngleAxisd(-reference, axis).toRotationMatrix(),
                                 Eigen::Vector3d::Zero())
                : translation(-reference * axis);
      placement = unreferenced * translation(-anchor);
      const int dof = m.jnt_dofadr[j];
      const int v = model.joints[joint].idx_v();
      model.armature[v] = m.dof_armature[dof];
      model.damping[v] = m.dof_damping[dof];
      if (m.jnt_limited[j]) {
        model.lowerPositionLimit[model.joints[joint].idx_q()] = m.jnt_range[2 * j];
        model.upperPositionLimit[model.joints[joint].idx_q()] = m.jnt_range[2 * j + 1];
      }
    }
    const Eigen::Matrix3d principal = rotation(m.body_iquat + 4 * b);
    const Eigen::Matrix3d inertia_body =
        principal * vector3(m.body_inertia + 3 * b).asDiagonal() * principal.transpose();
    model.appendBodyToJoint(joint,
                            pinocchio::Inertia(m.body_mass[b], vector3(m.body_ipos + 3 * b),
                                               pinocchio::Symmetric3(inertia_body)),
                            placement);
    carrier[b] = joint;
    in_carrier[b] = placement;
    frame[b] = model.addBodyFrame(name_of(m, mjOBJ_BODY, b, "body"), joint, placement,
                                  static_cast<int>(previous));
  }
  for (int s = 0; s < m.nsite; ++s) {
    const int b = m.site_bodyid[s];
    model.addFrame(pinocchio::Frame(
        name_of(m, mjOBJ_SITE, s, "site"), carrier[b], frame[b],
        in_carrier[b] * pinocchio::SE3(rotation(m.site_quat + 4 * s), vector3(m.site_pos + 3 * s)),
        pinocchio::OP_FRAME));
  }
  return model;
}

pinocchio::Model load_robot_model(const std::string& path) {
  char error[1024] = "";
  const std::unique_ptr<mjSpec, void (*)(mjSpec*)> spec(
      mj_parseXML(path.c_str(), nullptr, error, sizeof error), mj_deleteSpec);
  if (!spec) throw std::invalid_argument("cannot load robot file '" + path + "': " + error);
  spec->compiler.fusestatic = 0;
  const std::unique_ptr<mjModel, void (*)(mjModel*)> compiled(mj_compile(spec.get(), nullptr),
                                                              mj_deleteModel);
  if (!compiled) {
    throw std::invalid_argument("cannot compile robot file '" + path +
                                "': " + mjs_getError(spec.get()));
  }
  try {
    return pinocchio_model(*compiled);
  } catch (const std::invalid_argument& e) {
    throw std::invalid_argument("cannot use robot file '" + path + "': " + e.what());
  }
}

std::string robot_model_archive(const std::string& path) {
  return load_robot_model(path).saveToString();
}

}  // namespace exoctl::models
