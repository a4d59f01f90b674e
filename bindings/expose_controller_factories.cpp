// Bindings of the papers' controllers (controller_factories.hpp) in exoctl._core: the Controller
// the loops drive, seed 000's PipelineController and seed 003's SlidingModeController, built by
// the same factories a lab's C++ program calls.
#include <nanobind/eigen/dense.h>
#include <nanobind/stl/string.h>
#include <nanobind/stl/vector.h>

#include "exoctl/controller_factories.hpp"
#include "exoctl/models/robot_model.hpp"
#include "expose.hpp"

namespace nb = nanobind;
using namespace nb::literals;

namespace exoctl::bindings {

namespace {

// A fixed torque on each actuator: exoctl device check's communication test on a device of the
// exoctl protocol, which has no disabled state: the robot's gravity at its start pose holds the
// plant where it starts (with none it falls onto the person's hand, and the cuff sensors read
// its weight, not the person).
struct ConstantTorque final : Controller {
  explicit ConstantTorque(Eigen::VectorXd torque) : torque_(std::move(torque)) {}
  void reset(const Measurement&) override {}
  void compute(const Measurement&, Eigen::Ref<Eigen::VectorXd> tau) noexcept override {
    tau = torque_;
  }
  void declare_channels(LogLayout&, const std::string&) const override {}

 private:
  Eigen::VectorXd torque_;
};

}  // namespace

void expose_controller_factories(nb::module_& m) {
  nb::class_<Controller>(m, "Controller", "A controller the loops (simulation, device) drive.");
  nb::class_<ConstantTorque, Controller>(m, "ConstantTorque",
                                         "Commands a fixed torque (exoctl device check).")
      .def(nb::init<Eigen::VectorXd>(), "torque"_a);
  nb::class_<PipelineController, Controller>(m, "PipelineController")
      .def(nb::init<TaskSpacePipeline>(), "pipeline"_a)
      .def("set_target", &PipelineController::set_target, "position"_a, "rotation"_a);
  bind_params<SlidingModeSetup>(m, "SlidingModeSetup",
                                "Seed 003's controller as a scenario resolves it "
                                "(controller_factories.hpp: every field's meaning and unit).");
  // dynamic_attr: the scenario runner keeps the setup on it (exoctl controller export).
  nb::class_<SlidingModeController, Controller>(m, "SlidingModeController", nb::dynamic_attr())
      .def(
          "__init__",
          [](SlidingModeController* self, const std::string& mjcf_path,
             const SlidingModeSetup& setup) {
            new (self) SlidingModeController(
                make_sliding_mode_controller(models::load_robot_model(mjcf_path), setup));
          },
          "mjcf_path"_a, "setup"_a,
          "make_sliding_mode_controller on the model of mjcf_path: the law, its velocity estimate "
          "and its engage logic.");
  m.def(
      "model_gravity",
      [](const std::string& mjcf_path, const Eigen::VectorXd& q, double model_mass_scale,
         const Eigen::Vector3d& model_com_shift) {
        return model_gravity(models::load_robot_model(mjcf_path), q, model_mass_scale,
                             model_com_shift);
      },
      "mjcf_path"_a, "q"_a, "model_mass_scale"_a = 1.0,
      "model_com_shift"_a = Eigen::Vector3d::Zero(),
      "g(q) (nv,), N m, of the model of mjcf_path made wrong as the model-observer's (link "
      "masses x model_mass_scale, centres of mass moved by model_com_shift (3,) m): the gravity "
      "hold of a model-based start.");
}

}  // namespace exoctl::bindings
