#include "expose.hpp"

NB_MODULE(_core, m) {
  m.doc() = "exoctl C++ core: real-time kinematics and controllers (see exoctl/*.hpp).";
  exoctl::bindings::expose_models(m);
  exoctl::bindings::expose_kinematics(m);
  exoctl::bindings::expose_controllers(m);
  exoctl::bindings::expose_pipeline(m);
  exoctl::bindings::expose_safety(m);
  exoctl::bindings::expose_sim(m);
  exoctl::bindings::expose_device(m);  // after sim: its endpoint is a sim.Controller
  exoctl::bindings::expose_canopen(m);
  exoctl::bindings::expose_design(m);
}
