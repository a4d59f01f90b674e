#include "mjcf_model.hpp"

#include <fstream>
#include <pinocchio/parsers/mjcf.hpp>
#include <stdexcept>

namespace exoctl {

pinocchio::Model load_mjcf_model(const std::string& mjcf_path) {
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
