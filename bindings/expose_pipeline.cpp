// Bindings of the TaskSpacePipeline.
#include <nanobind/eigen/dense.h>
#include <nanobind/stl/string.h>
#include <nanobind/stl/vector.h>

#include "exoctl/admittance.hpp"
#include "exoctl/pipeline.hpp"
#include "expose.hpp"

namespace nb = nanobind;
using namespace nb::literals;

namespace exoctl::bindings {

void expose_pipeline(nb::module_& m) {
  nb::class_<TaskSpacePipelineState>(m, "TaskSpacePipelineState")
      .def(nb::init<const TaskSpacePipeline&>(), "pipeline"_a);
  nb::class_<TaskSpacePipelineOutput>(m, "TaskSpacePipelineOutput")
      .def(nb::init<const TaskSpacePipeline&>(), "pipeline"_a)
      .def_ro("tau", &TaskSpacePipelineOutput::tau)
      .def_ro("wrench_base", &TaskSpacePipelineOutput::wrench_base)
      .def_ro("reference", &TaskSpacePipelineOutput::reference)
      .def_ro("controller", &TaskSpacePipelineOutput::controller)
      .def_ro("fault", &TaskSpacePipelineOutput::fault);
  nb::class_<TaskSpacePipeline>(
      m, "TaskSpacePipeline",
      "Seed 000 control step: kinematics -> wrench fusion -> PID admittance -> augmented "
      "task-space PID -> saturation.")
      .def(
          "__init__",
          [](TaskSpacePipeline* self, const std::string& mjcf_path, const std::string& task_frame,
             std::vector<std::string> sensor_frames, const WrenchFusion& fusion,
             nb::object reference, const TaskSpacePid& controller,
             const std::string& torque_reference) {
            if (torque_reference != "base" && torque_reference != "task_frame") {
              throw nb::value_error(("torque_reference must be 'base' or 'task_frame', got '" +
                                     torque_reference + "'")
                                        .c_str());
            }
            TaskSpacePipelineParams params{
                task_frame, std::move(sensor_frames),
                torque_reference == "base" ? TorqueReference::Base : TorqueReference::TaskFrame,
                fusion.params()};
            params.controller = controller.params();
            if (reference.is_none()) {
              params.reference = ReferenceKind::Fixed;
            } else if (nb::isinstance<PidAdmittance>(reference)) {
              params.reference = ReferenceKind::PidAdmittance;
              params.admittance = nb::cast<const PidAdmittance&>(reference).params();
            } else if (nb::isinstance<ImpedanceFilter>(reference)) {
              params.reference = ReferenceKind::ImpedanceFilter;
              params.impedance_filter = nb::cast<const ImpedanceFilter&>(reference).params();
            } else {
              throw nb::type_error("reference must be a PidAdmittance, an ImpedanceFilter or None");
            }
            new (self) TaskSpacePipeline(load_mjcf_model(mjcf_path), std::move(params));
          },
          "mjcf_path"_a, "task_frame"_a, "sensor_frames"_a, "fusion"_a, "reference"_a.none(),
          "controller"_a, "torque_reference"_a = "base",
          "reference: PidAdmittance (Eqs. 14-15), ImpedanceFilter (Eq. 13) or None (a fixed pose: "
          "position hold, or regulation to set_target()).")
      .def("reset", &TaskSpacePipeline::reset, "q"_a, "state"_a)
      .def("set_target", &TaskSpacePipeline::set_target, "position_desired"_a, "rotation_desired"_a,
           "state"_a, "Fixed reference only: position (3,) m and rotation (3, 3), base frame.")
      .def(
          "update",
          [](const TaskSpacePipeline& p, const Eigen::VectorXd& q, const Eigen::VectorXd& dq,
             const Eigen::Matrix3Xd& forces, const Eigen::Matrix3Xd& torques,
             TaskSpacePipelineState& state, TaskSpacePipelineOutput& output) {
            p.update(q, dq, forces, torques, state, output);
          },
          "q"_a, "dq"_a, "forces"_a, "torques"_a, "state"_a, "output"_a,
          "q, dq (nq,); forces, torques (3, N) in each sensor's frame. Writes output.tau (nq,).\n"
          "Wrong sizes or a non-finite q give output.fault and zero torque.");
}

}  // namespace exoctl::bindings
