#include <nanobind/stl/string.h>

#include "exoctl/models/robot_model.hpp"
#include "expose.hpp"

namespace nb = nanobind;
using namespace nb::literals;

namespace exoctl::bindings {

void expose_models(nb::module_& m) {
  m.def("robot_model_archive", &models::robot_model_archive, "path"_a,
        "pinocchio's text archive of the controllers' model of a robot file (MJCF or URDF), built\n"
        "from MuJoCo's compiled model (exoctl/models/robot_model.hpp); read it with\n"
        "pinocchio.Model().loadFromString. Raises ValueError naming the file when it cannot be "
        "used.");
}

}  // namespace exoctl::bindings
