// Bindings of the simulation (exoctl._core.sim): the plant and loop of cpp/sim on a MuJoCo model
// compiled by the `mujoco` Python package (same libmujoco).
#include <nanobind/eigen/dense.h>
#include <nanobind/stl/optional.h>
#include <nanobind/stl/pair.h>
#include <nanobind/stl/string.h>
#include <nanobind/stl/tuple.h>
#include <nanobind/stl/vector.h>

#include "exoctl/kinematics.hpp"
#include "exoctl/models/robot_model.hpp"
#include "exoctl/sim/simulation.hpp"
#include "expose.hpp"

namespace nb = nanobind;
using namespace nb::literals;

namespace exoctl::bindings {

namespace {

template <typename T>
T* address_of(const nb::object& mujoco_object) {
  return reinterpret_cast<T*>(nb::cast<std::uintptr_t>(mujoco_object.attr("_address")));
}

}  // namespace

nb::list fault_records(const SafetyState& state);

void expose_sim(nb::module_& parent) {
  nb::module_ m = parent.def_submodule("sim", "Human-in-the-loop MuJoCo plant and closed loop.");
  using namespace exoctl::sim;

  bind_params<Coupling>(m, "Coupling",
                        "Zero-length spring-damper between a cuff and an arm segment.");
  bind_params<ForceSensorModel>(m, "ForceSensorModel");
  bind_params<HumanModel>(m, "HumanModel");
  bind_params<SimulationParams>(m, "SimulationParams");

  auto injection = bind_params<FaultInjection>(
      m, "FaultInjection", "A fault injected while time is in [time, time + duration).");
  nb::enum_<FaultInjection::Kind>(injection, "Kind")
      .value("sensor_nan", FaultInjection::Kind::sensor_nan)
      .value("encoder_nan", FaultInjection::Kind::encoder_nan)
      .value("stuck_sensor", FaultInjection::Kind::stuck_sensor)
      .value("force_spike", FaultInjection::Kind::force_spike)
      .value("encoder_jump", FaultInjection::Kind::encoder_jump)
      .value("bias_drift", FaultInjection::Kind::bias_drift)
      .value("actuator_saturation", FaultInjection::Kind::actuator_saturation)
      .value("command_loss", FaultInjection::Kind::command_loss)
      .value("loop_overrun", FaultInjection::Kind::loop_overrun)
      .value("spasm", FaultInjection::Kind::spasm)
      .value("co_contraction", FaultInjection::Kind::co_contraction);

  nb::class_<RunResult>(m, "RunResult")
      .def_ro("steps", &RunResult::steps)
      .def_ro("diverged", &RunResult::diverged)
      .def_ro("time", &RunResult::time)
      .def_ro("wall_seconds", &RunResult::wall_seconds)
      .def_ro("reason", &RunResult::reason);

  nb::class_<Simulation>(m, "Simulation")
      .def(
          "__init__",
          [](Simulation* self, nb::object model, nb::object data, SimulationParams params) {
            new (self) Simulation(address_of<const mjModel>(model), address_of<mjData>(data),
                                  std::move(params));
          },
          "model"_a, "data"_a, "params"_a, nb::keep_alive<1, 2>(), nb::keep_alive<1, 3>(),
          "model, data: mujoco.MjModel and mujoco.MjData, kept alive by the Simulation.")
      .def("run", &Simulation::run, "controller"_a, "steps"_a,
           nb::call_guard<nb::gil_scoped_release>())
      .def_prop_ro("substeps", &Simulation::substeps)
      .def(
          "set_supervisor",
          [](Simulation& s, const SafetySupervisor& supervisor, const std::string& mjcf_path) {
            s.set_supervisor(supervisor, models::load_robot_model(mjcf_path));
          },
          "supervisor"_a, "mjcf_path"_a,
          "Supervise the actuators; g(q) of the hold from the robot's MJCF.")
      .def("set_faults", &Simulation::set_faults, "faults"_a)
      .def(
          "safety_faults",
          [](const Simulation& s) {
            const SafetyState* state = s.safety_state();
            return state ? fault_records(*state) : nb::list();
          },
          "The supervisor's recorded faults, oldest first (empty without a supervisor).")
      .def(
          "log", [](const Simulation& s) { return Eigen::MatrixXd(s.log()); },
          "The last run's log, shape (steps, width); columns per channels().")
      .def(
          "channels",
          [](const Simulation& s, const Controller& c) {
            std::vector<std::tuple<std::string, int, int, std::string, std::string>> out;
            for (const auto& ch : s.channels(c))
              out.emplace_back(ch.name, ch.offset, ch.width, ch.unit, ch.frame);
            return out;
          },
          "controller"_a, "(name, offset, width, unit, frame) per logged channel.");
  m.def(
      "raw_step_rate",
      [](nb::object model, nb::object data, std::size_t steps) {
        return Simulation::raw_step_rate(address_of<const mjModel>(model), address_of<mjData>(data),
                                         steps);
      },
      "model"_a, "data"_a, "steps"_a, "Plain mj_step calls per second on a copy of data.");
}

}  // namespace exoctl::bindings
