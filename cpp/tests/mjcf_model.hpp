#pragma once
// The core's tests read the shipped MJCF models with pinocchio's own MJCF reader: the core never
// links MuJoCo. The controllers' model (exoctl/models/robot_model.hpp, built from MuJoCo's
// compiled model) equals this reading on the shipped models; tests/test_models.py checks it.

#include <pinocchio/parsers/mjcf.hpp>

#include <fstream>
#include <stdexcept>
#include <string>

namespace exoctl {

/// Throws std::invalid_argument naming the file when it cannot be read or parsed.
inline pinocchio::Model load_mjcf_model(const std::string& mjcf_path) {
  if (!std::ifstream(mjcf_path).good()) {
    throw std::invalid_argument("cannot read MJCF file '" + mjcf_path + "'");
  }
  pinocchio::Model model;
  try {
    pinocchio::mjcf::buildModel(mjcf_path, model);
  } catch (const std::exception& e) {
    throw std::invalid_argument("cannot parse MJCF file '" + mjcf_path + "': " + e.what());
  }
  return model;
}

}  // namespace exoctl
