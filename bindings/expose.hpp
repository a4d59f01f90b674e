#pragma once
#include <nanobind/nanobind.h>
#include <nanobind/stl/string.h>

#include <string>
#include <utility>

#include "exoctl/models/robot_model.hpp"

namespace exoctl::bindings {
void expose_kinematics(nanobind::module_& m);
void expose_controllers(nanobind::module_& m);
void expose_pipeline(nanobind::module_& m);
void expose_sim(nanobind::module_& m);
void expose_design(nanobind::module_& m);
void expose_safety(nanobind::module_& m);
void expose_models(nanobind::module_& m);
void expose_device(nanobind::module_& m);

/// The `__init__(mjcf_path, params)` of a T built from the robot model of an MJCF file (read by
/// pinocchio) and its Params.
template <typename T, typename Params>
auto init_from_mjcf() {
  return [](T* self, const std::string& mjcf_path, Params params) {
    new (self) T(models::load_robot_model(mjcf_path), std::move(params));
  };
}
}
