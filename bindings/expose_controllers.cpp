// Bindings of the controllers: each C++ Params struct bound field by field by name (bind_params),
// its C++ defaults the only defaults; a controller is built from its Params and validates them in
// its constructor. numpy arrays in and out, state and output objects as in C++.
#include <nanobind/eigen/dense.h>
#include <nanobind/stl/optional.h>
#include <nanobind/stl/string.h>
#include <nanobind/stl/vector.h>

#include <limits>
#include <optional>

#include "exoctl/admittance.hpp"
#include "exoctl/baselines.hpp"
#include "exoctl/fusion.hpp"
#include "exoctl/output_stage.hpp"
#include "exoctl/pipeline.hpp"
#include "exoctl/sliding_mode.hpp"
#include "exoctl/task_pid.hpp"
#include "exoctl/task_space.hpp"
#include "exoctl/time_base_generator.hpp"
#include "expose.hpp"

namespace nb = nanobind;
using namespace nb::literals;

namespace exoctl::bindings {

namespace {

using Vector = Eigen::VectorXd;
using Vector6 = Eigen::Matrix<double, 6, 1>;
using OptionalVector = std::optional<Vector>;

void require_size(const char* name, Eigen::Index got, Eigen::Index expected) {
  if (got != expected) {
    throw nb::value_error((std::string(name) + " must have " + std::to_string(expected) +
                           " entries, got " + std::to_string(got))
                              .c_str());
  }
}

// q, dq, q_desired and dq_desired (n,) checked against a joint-space controller's n joints and
// copied into a new Input of it.
template <typename Input>
Input joint_tracking_input(Eigen::Index n, const Vector& q, const Vector& dq,
                           const Vector& q_desired, const Vector& dq_desired) {
  require_size("q", q.size(), n);
  require_size("dq", dq.size(), n);
  require_size("q_desired", q_desired.size(), n);
  require_size("dq_desired", dq_desired.size(), n);
  Input in(n);
  in.q = q;
  in.dq = dq;
  in.q_desired = q_desired;
  in.dq_desired = dq_desired;
  return in;
}

void expose_flags(nb::module_& m) {
  nb::class_<TorqueFlags>(m, "TorqueFlags", "Output-stage flags.")
      .def_ro("saturated", &TorqueFlags::saturated, "Some joint was clamped to its torque limit.")
      .def_ro("fault", &TorqueFlags::fault, "A non-finite input or torque: zero torque commanded.");
  nb::class_<TorqueOutput>(m, "TorqueOutput", "Torque saturation; non-finite torque -> zeros.")
      .def(nb::init<Vector>(), "torque_limit"_a)
      .def(
          "apply",
          [](const TorqueOutput& stage, Vector tau) {
            require_size("tau", tau.size(), stage.joints());
            const TorqueFlags flags = stage.apply(tau);
            return nb::make_tuple(tau, flags);
          },
          "tau"_a, "Returns (saturated tau, flags); tau shape (n,), N m.");
}

void expose_fusion(nb::module_& m) {
  bind_params<WrenchFusionParams>(m, "WrenchFusionParams");
  nb::class_<WrenchFusion>(
      m, "WrenchFusion",
      "Multi-sensor wrench fusion (seed 000, Sec. III): f_0 = sum w_i R_i F_i, "
      "tau_0 = sum v_i (R_i Gamma_i [+ r_i x R_i F_i]).")
      .def(nb::init<WrenchFusionParams>(), "params"_a)
      .def_prop_ro("sensor_count", &WrenchFusion::sensor_count)
      .def(
          "update",
          [](const WrenchFusion& fusion, const Eigen::Matrix3Xd& rotations,
             const Eigen::Matrix3Xd& positions, const Eigen::Matrix3Xd& forces,
             const Eigen::Matrix3Xd& torques, const Eigen::Vector3d& reference) {
            const Eigen::Index n = fusion.sensor_count();
            require_size("rotations columns", rotations.cols(), 3 * n);
            require_size("positions columns", positions.cols(), n);
            require_size("forces columns", forces.cols(), n);
            require_size("torques columns", torques.cols(), n);
            Vector6 wrench;
            fusion.update(rotations, positions, forces, torques, reference, wrench);
            return wrench;
          },
          "rotations"_a, "positions"_a, "forces"_a, "torques"_a,
          "reference"_a = Eigen::Vector3d::Zero(),
          "rotations (3, 3N) [R_1 ... R_N]; positions, forces, torques (3, N); reference (3,).\n"
          "Returns the wrench [f_0; tau_0], shape (6,), base frame.");
}

void expose_reference_generators(nb::module_& m) {
  bind_params<ReferenceBounds>(m, "ReferenceBounds", "Per-axis bounds; empty vectors: no bound.");
  bind_params<PidAdmittanceParams>(m, "PidAdmittanceParams");
  bind_params<ImpedanceFilterParams>(m, "ImpedanceFilterParams");
  bind_params<TimeBaseGeneratorParams>(m, "TimeBaseGeneratorParams");

  nb::class_<ReferenceOutput>(m, "ReferenceOutput")
      .def(nb::init<Eigen::Index>(), "axes"_a)
      .def_ro("x_desired", &ReferenceOutput::x_desired)
      .def_ro("xdot_desired", &ReferenceOutput::xdot_desired)
      .def_ro("at_bound", &ReferenceOutput::at_bound)
      .def_ro("fault", &ReferenceOutput::fault);

  nb::class_<PidAdmittanceState>(m, "PidAdmittanceState")
      .def(nb::init<Eigen::Index>(), "axes"_a)
      .def_ro("force_integral", &PidAdmittanceState::force_integral)
      .def_ro("force_derivative", &PidAdmittanceState::force_derivative)
      .def_ro("x_desired", &PidAdmittanceState::x_desired);
  nb::class_<PidAdmittance>(m, "PidAdmittance",
                            "PID admittance, seed 000 Eqs. (14)-(15), Tustin-discretized.")
      .def(nb::init<PidAdmittanceParams>(), "params"_a)
      .def_prop_ro("axes", &PidAdmittance::axes)
      .def("reset", &PidAdmittance::reset, "x0"_a, "state"_a)
      .def(
          "update",
          [](const PidAdmittance& a, const Vector& force, PidAdmittanceState& state,
             ReferenceOutput& output) {
            require_size("force", force.size(), a.axes());
            a.update(force, state, output);
          },
          "force"_a, "state"_a, "output"_a,
          "force (axes,), N. Writes output.x_desired, xdot_desired.");

  nb::class_<ImpedanceFilterState>(m, "ImpedanceFilterState")
      .def(nb::init<Eigen::Index>(), "axes"_a)
      .def_ro("velocity", &ImpedanceFilterState::velocity);
  nb::class_<ImpedanceFilter>(m, "ImpedanceFilter",
                              "Impedance filter, seed 000 Eq. (13), Tustin-discretized.")
      .def(nb::init<ImpedanceFilterParams>(), "params"_a)
      .def_prop_ro("axes", &ImpedanceFilter::axes)
      .def("reset", &ImpedanceFilter::reset, "x0"_a, "state"_a)
      .def(
          "update",
          [](const ImpedanceFilter& f, const Vector& force, ImpedanceFilterState& state,
             ReferenceOutput& output) {
            require_size("force", force.size(), f.axes());
            f.update(force, state, output);
          },
          "force"_a, "state"_a, "output"_a);

  nb::class_<TimeBaseGenerator>(m, "TimeBaseGenerator",
                                "Time-base generator: alpha(t) = alpha0 xi_dot / (1 - xi + delta).")
      .def(nb::init<TimeBaseGeneratorParams>(), "params"_a)
      .def("xi", &TimeBaseGenerator::xi, "t"_a)
      .def("xi_dot", &TimeBaseGenerator::xi_dot, "t"_a)
      .def("alpha", &TimeBaseGenerator::alpha, "t"_a)
      .def("error_ratio", &TimeBaseGenerator::error_ratio, "t"_a);
}

void expose_task_space(nb::module_& m) {
  nb::enum_<TaskKind>(m, "TaskKind")
      .value("position", TaskKind::Position)
      .value("pose", TaskKind::Pose);
  bind_params<AugmentedTaskSpaceParams>(m, "AugmentedTaskSpaceParams");
  bind_params<TaskSpacePidParams>(m, "TaskSpacePidParams");
  nb::class_<AugmentedTaskSpaceOutput>(m, "AugmentedTaskSpaceOutput")
      .def_ro("jacobian", &AugmentedTaskSpaceOutput::jacobian)
      .def_ro("null_row", &AugmentedTaskSpaceOutput::null_row)
      .def_ro("manipulability", &AugmentedTaskSpaceOutput::manipulability)
      .def_ro("damping", &AugmentedTaskSpaceOutput::damping)
      .def_ro("null_norm", &AugmentedTaskSpaceOutput::null_norm);
  nb::class_<AugmentedTaskSpace>(m, "AugmentedTaskSpace",
                                 "Augmented Jacobian J = [J_1; hdot^T], seed 000 Eqs. (3)-(4).")
      .def(nb::init<Eigen::Index, Eigen::Index, AugmentedTaskSpaceParams>(), "task_rows"_a,
           "joints"_a, "params"_a)
      .def(
          "update",
          [](const AugmentedTaskSpace& a, const Eigen::MatrixXd& jacobian_task) {
            require_size("jacobian_task rows", jacobian_task.rows(), a.task_rows());
            require_size("jacobian_task columns", jacobian_task.cols(), a.joints());
            AugmentedTaskSpaceState state(a.task_rows(), a.joints());
            AugmentedTaskSpaceOutput output(a.joints());
            a.update(jacobian_task, state, output);
            return output;
          },
          "jacobian_task"_a, "jacobian_task (m, n). Returns J (n, n), hdot (n,) and conditioning.");

  nb::class_<TaskSpacePidState>(m, "TaskSpacePidState")
      .def_ro("integral", &TaskSpacePidState::integral)
      .def_ro("augmented_position", &TaskSpacePidState::augmented_position);
  nb::class_<TaskSpacePidOutput>(m, "TaskSpacePidOutput")
      .def_ro("tau", &TaskSpacePidOutput::tau)
      .def_ro("error", &TaskSpacePidOutput::error)
      .def_ro("error_rate", &TaskSpacePidOutput::error_rate)
      .def_ro("task_command", &TaskSpacePidOutput::task_command)
      .def_ro("augmentation", &TaskSpacePidOutput::augmentation)
      .def_ro("flags", &TaskSpacePidOutput::flags);
  nb::class_<TaskSpacePid>(m, "TaskSpacePid",
                           "Linear task-space PID, seed 000 Eqs. (17)-(19), (25).")
      .def(nb::init<Eigen::Index, TaskSpacePidParams>(), "joints"_a, "params"_a)
      .def_prop_ro("coordinates", &TaskSpacePid::coordinates)
      .def("make_state", &TaskSpacePid::make_state)
      .def("make_output", &TaskSpacePid::make_output)
      .def("reset", &TaskSpacePid::reset, "state"_a)
      .def(
          "update",
          [](const TaskSpacePid& c, const Eigen::Vector3d& position,
             const Eigen::Matrix3d& rotation, const Eigen::MatrixXd& jacobian, const Vector& dq,
             const Eigen::Vector3d& position_desired, TaskSpacePidState& state,
             TaskSpacePidOutput& output, const Eigen::Matrix3d& rotation_desired,
             const Vector6& twist_desired, const Vector6& wrench, const OptionalVector& gravity) {
            require_size("jacobian rows", jacobian.rows(), 6);
            require_size("jacobian columns", jacobian.cols(), c.joints());
            require_size("dq", dq.size(), c.joints());
            TaskSpacePidInput in(c.joints());
            in.position = position;
            in.rotation = rotation;
            in.jacobian = jacobian;
            in.dq = dq;
            in.position_desired = position_desired;
            in.rotation_desired = rotation_desired;
            in.twist_desired = twist_desired;
            in.wrench = wrench;
            if (gravity) {
              require_size("gravity", gravity->size(), c.joints());
              in.gravity = *gravity;
            }
            c.update(in, state, output);
          },
          "position"_a, "rotation"_a, "jacobian"_a, "dq"_a, "position_desired"_a, "state"_a,
          "output"_a, "rotation_desired"_a = Eigen::Matrix3d::Identity(),
          "twist_desired"_a = Vector6::Zero(), "wrench"_a = Vector6::Zero(),
          "gravity"_a = nb::none(),
          "position (3,), rotation (3, 3), jacobian (6, n) [v; w] base frame, dq (n,), "
          "position_desired (3,), rotation_desired (3, 3), twist_desired (6,), wrench (6,), "
          "gravity (n,). Writes output.tau (n,).");
}

void expose_sliding_mode(nb::module_& m) {
  bind_params<SlidingModeParams>(m, "SlidingModeParams");
  nb::class_<SlidingModeState>(m, "SlidingModeState")
      .def(nb::init<Eigen::Index>(), "joints"_a)
      .def_ro("started", &SlidingModeState::started)
      .def_ro("sign_integral_position", &SlidingModeState::sign_integral_position)
      .def_ro("surface_force_start", &SlidingModeState::surface_force_start)
      .def_ro("force_integral", &SlidingModeState::force_integral)
      .def_ro("force_double_integral", &SlidingModeState::force_double_integral)
      .def_ro("sign_integral_force", &SlidingModeState::sign_integral_force);
  nb::class_<SlidingModeOutput>(m, "SlidingModeOutput")
      .def(nb::init<Eigen::Index>(), "joints"_a)
      .def_ro("tau", &SlidingModeOutput::tau)
      .def_ro("S_p", &SlidingModeOutput::S_p)
      .def_ro("S_dp", &SlidingModeOutput::S_dp)
      .def_ro("S_qp", &SlidingModeOutput::S_qp)
      .def_ro("S_vp", &SlidingModeOutput::S_vp)
      .def_ro("S_r", &SlidingModeOutput::S_r)
      .def_ro("qdot_r", &SlidingModeOutput::qdot_r)
      .def_ro("alpha1", &SlidingModeOutput::alpha1)
      .def_ro("alpha2", &SlidingModeOutput::alpha2)
      .def_ro("S_F", &SlidingModeOutput::S_F)
      .def_ro("S_dF", &SlidingModeOutput::S_dF)
      .def_ro("S_qF", &SlidingModeOutput::S_qF)
      .def_ro("S_vF", &SlidingModeOutput::S_vF)
      .def_ro("flags", &SlidingModeOutput::flags);
  nb::class_<SlidingModeForcePosition>(
      m, "SlidingModeForcePosition",
      "Regressor-free second-order sliding-mode force/position control, seed 003 Eqs. (8)-(16).")
      .def(nb::init<Eigen::Index, SlidingModeParams>(), "joints"_a, "params"_a)
      .def_prop_ro("joints", &SlidingModeForcePosition::joints)
      .def("reset", &SlidingModeForcePosition::reset, "state"_a)
      .def(
          "engage",
          [](const SlidingModeForcePosition& c, const Vector& torque,
             const Vector& constraint_jacobian, double lambda_desired, SlidingModeState& state) {
            require_size("torque", torque.size(), c.joints());
            require_size("constraint_jacobian", constraint_jacobian.size(), c.joints());
            c.engage(torque, constraint_jacobian, lambda_desired, state);
          },
          "torque"_a, "constraint_jacobian"_a, "lambda_desired"_a, "state"_a,
          "Preset the sign integrals so that the first update, with lambda_desired, commands\n"
          "torque (n,) N m (after reset, before the first update).")
      .def(
          "update",
          [](const SlidingModeForcePosition& c, double time, const Vector& q, const Vector& dq,
             const Vector& q_desired, const Vector& dq_desired, SlidingModeState& state,
             SlidingModeOutput& output, double lambda_measured, double lambda_desired,
             const OptionalVector& constraint_jacobian) {
            SlidingModeInput in =
                joint_tracking_input<SlidingModeInput>(c.joints(), q, dq, q_desired, dq_desired);
            in.time = time;
            in.lambda = lambda_measured;
            in.lambda_desired = lambda_desired;
            if (constraint_jacobian) {
              require_size("constraint_jacobian", constraint_jacobian->size(), c.joints());
              in.constraint_jacobian = *constraint_jacobian;
            }
            c.update(in, state, output);
          },
          "time"_a, "q"_a, "dq"_a, "q_desired"_a, "dq_desired"_a, "state"_a, "output"_a,
          "lambda_measured"_a = 0.0, "lambda_desired"_a = 0.0, "constraint_jacobian"_a = nb::none(),
          "q, dq, q_desired, dq_desired (n,) rad; lambda in N; constraint_jacobian J_phi (n,).");
}

void expose_baselines(nb::module_& m) {
  bind_params<JointPdGravityParams>(m, "JointPdGravityParams");
  bind_params<ModelImpedanceParams>(m, "ModelImpedanceParams");
  nb::class_<JointPdGravity>(
      m, "JointPdGravity", "Joint PD with gravity compensation: Kp (q_d - q) + Kd (dq_d - dq) + g.")
      .def(nb::init<JointPdGravityParams>(), "params"_a)
      .def(
          "update",
          [](const JointPdGravity& c, const Vector& q, const Vector& dq, const Vector& q_desired,
             const Vector& dq_desired, const Vector& gravity) {
            JointPdGravityInput in =
                joint_tracking_input<JointPdGravityInput>(c.joints(), q, dq, q_desired, dq_desired);
            require_size("gravity", gravity.size(), c.joints());
            in.gravity = gravity;
            JointPdGravityOutput out(c.joints());
            c.update(in, out);
            return nb::make_tuple(out.tau, out.flags);
          },
          "q"_a, "dq"_a, "q_desired"_a, "dq_desired"_a, "gravity"_a, "Returns (tau (n,), flags).");

  nb::class_<ModelImpedanceState>(m, "ModelImpedanceState")
      .def(nb::init<Eigen::Index, Eigen::Index>(), "task_rows"_a, "joints"_a)
      .def_ro("augmented_position", &ModelImpedanceState::augmented_position);
  nb::class_<ModelImpedanceOutput>(m, "ModelImpedanceOutput")
      .def(nb::init<Eigen::Index>(), "joints"_a)
      .def_ro("tau", &ModelImpedanceOutput::tau)
      .def_ro("augmentation", &ModelImpedanceOutput::augmentation)
      .def_ro("flags", &ModelImpedanceOutput::flags);
  nb::class_<ModelImpedance>(m, "ModelImpedance",
                             "Model-based impedance control, seed 000 Sec. III (first equations).")
      .def(nb::init<Eigen::Index, ModelImpedanceParams>(), "joints"_a, "params"_a)
      .def(
          "update",
          [](const ModelImpedance& c, const Eigen::Vector3d& position,
             const Eigen::Matrix3d& rotation, const Eigen::MatrixXd& jacobian,
             const Vector6& jacobian_dot_dq, const Vector& dq,
             const Eigen::Vector3d& position_desired, const Eigen::Matrix3d& rotation_desired,
             const Vector6& twist_desired, const Vector6& acceleration_desired,
             const Vector6& wrench, const Eigen::MatrixXd& mass, const Vector& nonlinear,
             ModelImpedanceState& state, ModelImpedanceOutput& output) {
            const Eigen::Index n = c.joints();
            require_size("jacobian columns", jacobian.cols(), n);
            require_size("jacobian rows", jacobian.rows(), 6);
            require_size("dq", dq.size(), n);
            require_size("mass rows", mass.rows(), n);
            require_size("mass columns", mass.cols(), n);
            require_size("nonlinear", nonlinear.size(), n);
            ModelImpedanceInput in(n);
            in.position = position;
            in.rotation = rotation;
            in.jacobian = jacobian;
            in.jacobian_dot_dq = jacobian_dot_dq;
            in.dq = dq;
            in.position_desired = position_desired;
            in.rotation_desired = rotation_desired;
            in.twist_desired = twist_desired;
            in.acceleration_desired = acceleration_desired;
            in.wrench = wrench;
            in.mass = mass;
            in.nonlinear = nonlinear;
            c.update(in, state, output);
          },
          "position"_a, "rotation"_a, "jacobian"_a, "jacobian_dot_dq"_a, "dq"_a,
          "position_desired"_a, "rotation_desired"_a, "twist_desired"_a, "acceleration_desired"_a,
          "wrench"_a, "mass"_a, "nonlinear"_a, "state"_a, "output"_a);
}

}  // namespace

void expose_controllers(nb::module_& m) {
  expose_flags(m);
  expose_fusion(m);
  expose_reference_generators(m);
  expose_task_space(m);
  expose_sliding_mode(m);
  expose_baselines(m);
}

}  // namespace exoctl::bindings
