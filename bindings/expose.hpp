#pragma once
#include <nanobind/nanobind.h>

namespace exoctl::bindings {
void expose_kinematics(nanobind::module_& m);
void expose_controllers(nanobind::module_& m);
void expose_pipeline(nanobind::module_& m);
void expose_sim(nanobind::module_& m);
void expose_design(nanobind::module_& m);
void expose_safety(nanobind::module_& m);
void expose_models(nanobind::module_& m);
void expose_device(nanobind::module_& m);
}
