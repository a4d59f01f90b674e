#include "expose.hpp"

NB_MODULE(_core, m) {
  m.doc() = "exoctl C++ core: real-time kinematics and controllers (see exoctl/*.hpp).";
  exoctl::bindings::expose_models(m);
  exoctl::bindings::expose_kinematics(m);
  exoctl::bindings::expose_controllers(m);
  exoctl::bindings::expose_pipeline(m);
  exoctl::bindings::expose_controller_factories(m);  // after the pipeline it wraps
  exoctl::bindings::expose_safety(m);
  exoctl::bindings::expose_sim(m);
  exoctl::bindings::expose_device(m);  // its endpoint is a Controller
  exoctl::bindings::expose_canopen(m);
  exoctl::bindings::expose_design(m);
}
