// Bindings of the simulation (exoctl._core.sim): the plant and loop of cpp/sim on a MuJoCo model
// compiled by the `mujoco` Python package (same libmujoco).
#include <nanobind/eigen/dense.h>
#include <nanobind/stl/optional.h>
#include <nanobind/stl/pair.h>
#include <nanobind/stl/string.h>
#include <nanobind/stl/tuple.h>
#include <nanobind/stl/vector.h>

#include <pinocchio/algorithm/rnea.hpp>

#include "exoctl/controllers.hpp"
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

// The model with every link's mass (and rotational inertia, as for a uniform change of density)
// scaled and its centre of mass moved in the link's frame: the model-based observer's model made
// wrong on purpose, to measure what it costs.
pinocchio::Model with_inertia_error(pinocchio::Model model, double mass_scale,
                                    const Eigen::Vector3d& com_shift) {
  if (!(std::isfinite(mass_scale) && mass_scale > 0) || !com_shift.allFinite()) {
    throw nb::value_error("model_mass_scale must be > 0 and model_com_shift finite");
  }
  for (std::size_t i = 1; i < model.inertias.size(); ++i) {
    const pinocchio::Inertia& link = model.inertias[i];
    pinocchio::Symmetric3 rotational = link.inertia();  // about the centre of mass
    rotational.data() *= mass_scale;
    model.inertias[i] =
        pinocchio::Inertia(mass_scale * link.mass(), link.lever() + com_shift, rotational);
  }
  return model;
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
      .value("spasm", FaultInjection::Kind::spasm);

  nb::class_<RunResult>(m, "RunResult")
      .def_ro("steps", &RunResult::steps)
      .def_ro("diverged", &RunResult::diverged)
      .def_ro("time", &RunResult::time)
      .def_ro("wall_seconds", &RunResult::wall_seconds)
      .def_ro("reason", &RunResult::reason);

  nb::class_<Controller>(m, "Controller", "A controller the loop can drive.");
  nb::class_<PipelineController, Controller>(m, "PipelineController")
      .def(nb::init<TaskSpacePipeline>(), "pipeline"_a)
      .def("set_target", &PipelineController::set_target, "position"_a, "rotation"_a);
  nb::class_<SlidingModeController, Controller>(m, "SlidingModeController")
      .def(
          "__init__",
          [](SlidingModeController* self, const SlidingModeForcePosition& controller,
             const std::string& mjcf_path, const std::string& task_frame,
             const std::string& sensor_frame, std::vector<int> actuated, int sensor,
             const Eigen::Vector3d& plane_normal, double plane_offset, Eigen::MatrixXd q_desired,
             Eigen::MatrixXd dq_desired, Eigen::VectorXd lambda_desired,
             Eigen::VectorXd engage_torque,
             std::optional<LevantDifferentiatorParams> differentiator, double velocity_observer_hz,
             double model_mass_scale, const Eigen::Vector3d& model_com_shift,
             std::optional<SlidingModeForcePosition> start_controller,
             Eigen::MatrixXd start_q_desired, Eigen::MatrixXd start_dq_desired,
             Eigen::Index start_average_steps) {
            pinocchio::Model model = models::load_robot_model(mjcf_path);
            std::optional<VelocityObserver> observer;
            if (velocity_observer_hz > 0) {
              observer.emplace(with_inertia_error(model, model_mass_scale, model_com_shift),
                               VelocityObserverParams{controller.params().dt, velocity_observer_hz,
                                                      sensor_frame});
            }
            std::optional<LevantDifferentiator> levant;
            if (differentiator) levant.emplace(model.nv, *differentiator);
            std::optional<SlidingModeController::Start> start;
            if (start_controller) {
              start.emplace(
                  SlidingModeController::Start{*start_controller, std::move(start_q_desired),
                                               std::move(start_dq_desired), start_average_steps});
            }
            new (self) SlidingModeController(
                controller, Kinematics(std::move(model), {{task_frame}, {sensor_frame}}),
                std::move(actuated), sensor, PlaneConstraint{plane_normal, plane_offset},
                {std::move(q_desired), std::move(dq_desired), std::move(lambda_desired),
                 std::move(engage_torque)},
                std::move(observer), std::move(levant), std::move(start));
          },
          "controller"_a, "mjcf_path"_a, "task_frame"_a, "sensor_frame"_a, "actuated"_a, "sensor"_a,
          "plane_normal"_a, "plane_offset"_a, "q_desired"_a, "dq_desired"_a, "lambda_desired"_a,
          "engage_torque"_a = Eigen::VectorXd(), "differentiator"_a = nb::none(),
          "velocity_observer_hz"_a = 0.0, "model_mass_scale"_a = 1.0,
          "model_com_shift"_a = Eigen::Vector3d::Zero(), "start_controller"_a = nb::none(),
          "start_q_desired"_a = Eigen::MatrixXd(), "start_dq_desired"_a = Eigen::MatrixXd(),
          "start_average_steps"_a = 1,
          "q_desired, dq_desired: (actuated joints, steps); lambda_desired: (steps,) N;\n"
          "engage_torque: (actuated joints,) N m held before the first step, or empty (bumpless "
          "start);\n"
          "differentiator: LevantDifferentiatorParams: the joint velocity from the encoder "
          "positions by\n"
          "Levant's differentiator (no dynamic model);\n"
          "velocity_observer_hz: > 0 estimates it with a VelocityObserver of that bandwidth (the "
          "dynamic\n"
          "model from mjcf_path, its link masses times model_mass_scale and each link's centre of "
          "mass\n"
          "moved by model_com_shift (3,) m in the link's frame: a wrong model on purpose; force "
          "from\n"
          "sensor_frame); neither: the measured velocity;\n"
          "plane phi = normal . p - offset (Eq. 21); lambda = normal . (R_s F_s) of sensor "
          "`sensor`;\n"
          "start_controller: a position-only SlidingModeForcePosition run first along "
          "start_q_desired,\n"
          "start_dq_desired (actuated joints, start steps); the task's law then engages from the "
          "mean\n"
          "applied torque of the start's last start_average_steps measurements (engage_torque "
          "empty).");

  m.def(
      "model_gravity",
      [](const std::string& mjcf_path, const nb::DRef<const Eigen::VectorXd>& q,
         double model_mass_scale, const Eigen::Vector3d& model_com_shift) {
        const pinocchio::Model model = with_inertia_error(models::load_robot_model(mjcf_path),
                                                          model_mass_scale, model_com_shift);
        if (q.size() != model.nq) {
          throw nb::value_error(("q must have " + std::to_string(model.nq) + " entries, got " +
                                 std::to_string(q.size()))
                                    .c_str());
        }
        pinocchio::Data data(model);
        return Eigen::VectorXd(pinocchio::computeGeneralizedGravity(model, data, q));
      },
      "mjcf_path"_a, "q"_a, "model_mass_scale"_a = 1.0,
      "model_com_shift"_a = Eigen::Vector3d::Zero(),
      "g(q) (nv,), N m, of the model of mjcf_path made wrong as SlidingModeController's "
      "observer's\n"
      "(link masses x model_mass_scale, centres of mass moved by model_com_shift (3,) m): the "
      "gravity\n"
      "hold of a model-based start.");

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
