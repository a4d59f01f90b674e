// Bindings of safety.hpp: the supervisor, its buffers and fault ring.
#include <nanobind/eigen/dense.h>
#include <nanobind/stl/string.h>
#include <nanobind/stl/vector.h>

#include "exoctl/safety.hpp"
#include "expose.hpp"

namespace nb = nanobind;
using namespace nb::literals;

namespace exoctl::bindings {

nb::dict fault_record_dict(const FaultRecord& r) {
  nb::dict d;
  d["cycle"] = r.cycle;
  d["time"] = r.time;
  d["kind"] = fault_name(r.kind);
  d["index"] = r.index;
  d["value"] = r.value;
  d["limit"] = r.limit;
  d["action"] = level_name(r.action);
  return d;
}

nb::list fault_records(const SafetyState& state) {
  nb::list out;
  for (std::size_t i = 0; i < state.faults(); ++i) out.append(fault_record_dict(state.fault(i)));
  return out;
}

void expose_safety(nb::module_& m) {
  // Named by level_name / fault_name: the C++ enums are the one list of levels and fault kinds.
  nb::enum_<SafetyLevel> levels(m, "SafetyLevel");
  for (int k = 0; k <= static_cast<int>(SafetyLevel::emergency_stop); ++k) {
    levels.value(level_name(static_cast<SafetyLevel>(k)), static_cast<SafetyLevel>(k));
  }
  nb::list names;
  for (int k = 0; k < kFaultKinds; ++k) names.append(fault_name(static_cast<FaultKind>(k)));
  m.attr("FAULT_KINDS") = names;

  bind_params<SafetyParams>(m, "SafetyParams", "Limits of the supervisor (see exoctl/safety.hpp).");

  nb::class_<SafetySupervisor> supervisor(m, "SafetySupervisor");
  nb::class_<SafetyInput>(m, "SafetyInput")
      .def(nb::init<const SafetySupervisor&>(), "supervisor"_a)
      .def_rw("time", &SafetyInput::time)
      .def_rw("sensor_counter", &SafetyInput::sensor_counter)
      .def_rw("command_counter", &SafetyInput::command_counter)
      .def_rw("q", &SafetyInput::q)
      .def_rw("dq", &SafetyInput::dq)
      .def_rw("force", &SafetyInput::force)
      .def_rw("moment", &SafetyInput::moment)
      .def_rw("tau_command", &SafetyInput::tau_command)
      .def_rw("gravity", &SafetyInput::gravity)
      .def_rw("sensor_jacobian", &SafetyInput::sensor_jacobian)
      .def_rw("has_reference", &SafetyInput::has_reference)
      .def_rw("x_reference", &SafetyInput::x_reference)
      .def_rw("controller_id", &SafetyInput::controller_id)
      .def_rw("emergency", &SafetyInput::emergency);
  nb::class_<SafetyOutput>(m, "SafetyOutput")
      .def(nb::init<const SafetySupervisor&>(), "supervisor"_a)
      .def_ro("tau", &SafetyOutput::tau)
      .def_ro("level", &SafetyOutput::level)
      .def_ro("yielding", &SafetyOutput::yielding)
      .def_ro("oscillation_hold", &SafetyOutput::oscillation_hold)
      .def_ro("phases_shorted", &SafetyOutput::phases_shorted)
      .def_ro("holding_brake", &SafetyOutput::holding_brake)
      .def_prop_ro(
          "active",
          [](const SafetyOutput& o) {
            nb::list kinds;
            for (int k = 0; k < kFaultKinds; ++k)
              if (o.active & (1u << k)) kinds.append(fault_name(static_cast<FaultKind>(k)));
            return kinds;
          },
          "Names of the fault kinds seen in the last update.");
  nb::class_<SafetyState>(m, "SafetyState")
      .def(nb::init<const SafetySupervisor&>(), "supervisor"_a)
      .def_ro("level", &SafetyState::level)
      .def_ro("yielding", &SafetyState::yielding)
      .def_ro("oscillation_hold", &SafetyState::oscillation_hold)
      .def_ro("q_hold", &SafetyState::q_hold)
      .def_ro("patient_stop", &SafetyState::patient_stop)
      .def_ro("cycle", &SafetyState::cycle)
      .def_ro("recorded", &SafetyState::recorded)
      .def("faults", &fault_records,
           "Recorded faults, oldest first: dicts of cycle, time, kind, index, "
           "value, limit, action.");
  supervisor.def(nb::init<SafetyParams>(), "params"_a)
      .def("update", &SafetySupervisor::update, "input"_a, "state"_a, "output"_a)
      .def("reset", &SafetySupervisor::reset, "state"_a)
      .def_prop_ro("params", &SafetySupervisor::params)
      .def_prop_ro("joints", &SafetySupervisor::joints)
      .def_prop_ro("actuated", &SafetySupervisor::actuated)
      .def_prop_ro("sensors", &SafetySupervisor::sensors);
}

}  // namespace exoctl::bindings
