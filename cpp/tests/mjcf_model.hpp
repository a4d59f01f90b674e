#pragma once
// The core's tests read the shipped MJCF models with pinocchio's own MJCF reader: the core never
// links MuJoCo. The controllers' model (exoctl/models/robot_model.hpp, built from MuJoCo's
// compiled model) equals this reading on the shipped models; tests/test_models.py checks it.
// The reader is compiled once, in mjcf_model.cpp: its header alone costs a test file ~20 s.

#include <pinocchio/multibody/model.hpp>
#include <string>

namespace exoctl {

/// The shipped models (src/exoctl/models/data).
inline const std::string kExoUl7 = std::string(EXOCTL_MODELS_DIR) + "/exo-ul7.xml";
inline const std::string kLExos = std::string(EXOCTL_MODELS_DIR) + "/l-exos.xml";

/// Throws std::invalid_argument naming the file when it cannot be read or parsed.
pinocchio::Model load_mjcf_model(const std::string& mjcf_path);

}  // namespace exoctl
