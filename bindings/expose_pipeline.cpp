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
  nb::enum_<TorqueReference>(m, "TorqueReference")
      .value("base", TorqueReference::Base)
      .value("task_frame", TorqueReference::TaskFrame);
  nb::enum_<ReferenceKind>(m, "ReferenceKind")
      .value("pid_admittance", ReferenceKind::PidAdmittance)
      .value("impedance_filter", ReferenceKind::ImpedanceFilter)
      .value("fixed", ReferenceKind::Fixed);
  bind_params<TaskSpacePipelineParams>(m, "TaskSpacePipelineParams");
  nb::class_<TaskSpacePipeline>(
      m, "TaskSpacePipeline",
      "Seed 000 control step: kinematics -> wrench fusion -> PID admittance -> augmented "
      "task-space PID -> saturation.")
      .def("__init__", init_from_mjcf<TaskSpacePipeline, TaskSpacePipelineParams>(), "mjcf_path"_a,
           "params"_a,
           "params.reference: pid_admittance (Eqs. 14-15), impedance_filter (Eq. 13) or fixed (a "
           "fixed pose: position hold, or regulation to set_target()).")
      .def("reset", &TaskSpacePipeline::reset, "q"_a, "state"_a)
      .def("set_target", &TaskSpacePipeline::set_target, "position_desired"_a, "rotation_desired"_a,
           "state"_a, "Fixed reference only: position (3,) m and rotation (3, 3), base frame.")
      .def(
          "update",
          [](const TaskSpacePipeline& p, const Eigen::VectorXd& q, const Eigen::VectorXd& dq,
             const Eigen::Matrix3Xd& forces, const Eigen::Matrix3Xd& torques,
             TaskSpacePipelineState& state,
             TaskSpacePipelineOutput& output) { p.update(q, dq, forces, torques, state, output); },
          "q"_a, "dq"_a, "forces"_a, "torques"_a, "state"_a, "output"_a,
          "q, dq (nq,); forces, torques (3, N) in each sensor's frame. Writes output.tau (nq,).\n"
          "Wrong sizes or a non-finite q give output.fault and zero torque.");
}

}  // namespace exoctl::bindings
