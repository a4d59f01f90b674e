#pragma once
#include <nanobind/nanobind.h>

namespace exoctl::bindings {
void expose_kinematics(nanobind::module_& m);
}
