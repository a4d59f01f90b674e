// exoctl._devtools: the C++ timing loops behind `exoctl bench` and the supervisor fuzzer behind
// `exoctl safety fuzz`. A module of its own so that neither is part of the product library
// (exoctl_core) or of the product bindings (exoctl._core); the CLI imports it only for those two
// commands.
#include <nanobind/eigen/dense.h>
#include <nanobind/nanobind.h>
#include <nanobind/stl/string.h>

#include <chrono>
#include <cmath>
#include <string>

#include "exoctl/admittance.hpp"
#include "exoctl/kinematics.hpp"
#include "exoctl/models/robot_model.hpp"
#include "exoctl/output_stage.hpp"
#include "exoctl/pipeline.hpp"
#include "exoctl/safety.hpp"
#include "exoctl/sliding_mode.hpp"
#include "exoctl/velocity_observer.hpp"
#include "supervisor_fuzz.hpp"

namespace nb = nanobind;
using namespace nb::literals;

namespace exoctl::devtools {

namespace {

using Clock = std::chrono::steady_clock;
using Samples = Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>;

double elapsed_ns(Clock::time_point start) {
  return std::chrono::duration<double, std::nano>(Clock::now() - start).count();
}

void check_samples(const TaskSpacePipeline& p, const Samples& q, const Samples& dq,
                   const Samples& forces, const Samples& torques) {
  const Eigen::Index n = p.kinematics().model().nq, s = 3 * p.sensor_count();
  if (q.cols() != n || dq.cols() != n || forces.cols() != s || torques.cols() != s ||
      dq.rows() != q.rows() || forces.rows() != q.rows() || torques.rows() != q.rows() ||
      q.rows() == 0) {
    throw nb::value_error(
        "q, dq: (samples, nq); forces, torques: (samples, 3 * sensors), "
        "all with the same number of samples");
  }
}

// Per-step time of the whole pipeline and of each of its stages, over `steps` steps cycling
// through the samples. Stage timings run the stages alone, in pipeline order, on the same data.
nb::dict benchmark(const TaskSpacePipeline& p, const Samples& q, const Samples& dq,
                   const Samples& forces, const Samples& torques, std::size_t steps) {
  check_samples(p, q, dq, forces, torques);
  if (p.params().reference != ReferenceKind::PidAdmittance) {
    throw nb::value_error("benchmark_pipeline times the PID-admittance pipeline");
  }
  TaskSpacePipelineState state(p);
  TaskSpacePipelineOutput output(p);
  p.reset(q.row(0).transpose(), state);
  const Eigen::Index samples = q.rows(), sensors = p.sensor_count();
  // Written now so that no page fault lands inside a timed step.
  Eigen::VectorXd pipeline_ns = Eigen::VectorXd::Zero(steps), kinematics_ns = pipeline_ns,
                  fusion_ns = pipeline_ns, admittance_ns = pipeline_ns, controller_ns = pipeline_ns,
                  saturation_ns = pipeline_ns;
  Eigen::VectorXd qk(q.cols()), dqk(q.cols());
  Eigen::Matrix3Xd force(3, sensors), torque(3, sensors);
  TorqueOutput saturation(p.controller().params().torque_limit);
  Eigen::VectorXd tau(q.cols());
  for (std::size_t k = 0; k < steps; ++k) {
    const Eigen::Index i = static_cast<Eigen::Index>(k) % samples;
    qk = q.row(i).transpose();
    dqk = dq.row(i).transpose();
    for (Eigen::Index s = 0; s < sensors; ++s) {
      force.col(s) = forces.row(i).segment<3>(3 * s).transpose();
      torque.col(s) = torques.row(i).segment<3>(3 * s).transpose();
    }
    auto start = Clock::now();
    p.update(qk, dqk, force, torque, state, output);
    pipeline_ns[k] = elapsed_ns(start);

    start = Clock::now();
    p.kinematics().update(qk, state.kinematics);
    kinematics_ns[k] = elapsed_ns(start);
    start = Clock::now();
    p.fusion().update(state.sensor_rotations, state.sensor_positions, force, torque,
                      Eigen::Vector3d::Zero(), output.wrench_base);
    fusion_ns[k] = elapsed_ns(start);
    start = Clock::now();
    p.admittance().update(output.wrench_base, state.admittance, output.reference);
    admittance_ns[k] = elapsed_ns(start);
    start = Clock::now();
    p.controller().update(state.controller_input, state.controller, output.controller);
    controller_ns[k] = elapsed_ns(start);
    tau = output.controller.tau;
    start = Clock::now();
    saturation.apply(tau);
    saturation_ns[k] = elapsed_ns(start);
  }
  nb::dict result;
  result["pipeline"] = pipeline_ns;
  result["kinematics"] = kinematics_ns;
  result["fusion"] = fusion_ns;
  result["admittance"] = admittance_ns;
  result["task_pid"] = controller_ns;
  result["saturation"] = saturation_ns;
  return result;
}

// Per-step time of the sliding-mode controller on a smooth, varying input.
Eigen::VectorXd benchmark_sliding_mode(const SlidingModeForcePosition& c, std::size_t steps) {
  const Eigen::Index n = c.joints();
  SlidingModeState state(n);
  SlidingModeOutput output(n);
  SlidingModeInput in(n);
  Eigen::VectorXd times = Eigen::VectorXd::Zero(steps);
  for (std::size_t k = 0; k < steps; ++k) {
    const double t = static_cast<double>(k) * c.params().dt;
    in.time = t;
    for (Eigen::Index j = 0; j < n; ++j) {
      in.q[j] = 0.3 * std::sin(t + j);
      in.dq[j] = 0.3 * std::cos(t + j);
      in.q_desired[j] = 0.3 * std::sin(t + j + 0.01);
      in.dq_desired[j] = 0.3 * std::cos(t + j + 0.01);
      in.constraint_jacobian[j] = 0.2 + 0.1 * std::sin(t + 2 * j);
    }
    in.lambda = 2.5 + 0.1 * std::sin(10 * t);
    in.lambda_desired = 2.5;
    const auto start = Clock::now();
    c.update(in, state, output);
    times[static_cast<Eigen::Index>(k)] = elapsed_ns(start);
  }
  return times;
}

// Per-step time of the velocity observer (correct + predict) on a smooth, varying input.
Eigen::VectorXd benchmark_velocity_observer(const std::string& mjcf_path, double dt,
                                            double bandwidth_hz, const std::string& force_frame,
                                            std::size_t steps) {
  const VelocityObserver observer(models::load_robot_model(mjcf_path),
                                  {dt, bandwidth_hz, force_frame});
  VelocityObserverState state(observer);
  const Eigen::Index n = observer.model().nv;
  Eigen::VectorXd q = Eigen::VectorXd::Constant(n, 0.3), tau(n),
                  times = Eigen::VectorXd::Zero(steps);
  observer.reset(q, state);
  for (std::size_t k = 0; k < steps; ++k) {
    const double t = static_cast<double>(k) * dt;
    for (Eigen::Index j = 0; j < n; ++j) {
      q[j] = 0.3 + 0.2 * std::sin(t + j);
      tau[j] = std::cos(t + j);
    }
    const Eigen::Vector3d force(0.5, -0.2, 2.5 + 0.1 * std::sin(10 * t));
    const auto start = Clock::now();
    observer.correct(q, state);
    observer.predict(tau, force, state);
    times[static_cast<Eigen::Index>(k)] = elapsed_ns(start);
  }
  return times;
}

Eigen::VectorXd benchmark_impedance_filter(const ImpedanceFilter& f, std::size_t steps) {
  ImpedanceFilterState state(f.axes());
  ReferenceOutput output(f.axes());
  Eigen::VectorXd force(f.axes()), times = Eigen::VectorXd::Zero(steps);
  for (std::size_t k = 0; k < steps; ++k) {
    force.setConstant(std::sin(1e-3 * static_cast<double>(k)));
    const auto start = Clock::now();
    f.update(force, state, output);
    times[static_cast<Eigen::Index>(k)] = elapsed_ns(start);
  }
  return times;
}

nb::dict fuzz_report(const SafetySupervisor& s, std::uint64_t inputs, std::uint64_t seed) {
  fuzz::FuzzReport r;
  {
    nb::gil_scoped_release release;
    r = fuzz::fuzz_supervisor(s, inputs, seed);
  }
  nb::dict d;
  d["inputs"] = r.inputs;
  d["resets"] = r.resets;
  d["max_torque_ratio"] = r.max_torque_ratio;
  d["oscillation_hold"] = r.oscillation_hold;
  nb::dict levels;
  for (int k = 0; k < 4; ++k) levels[level_name(static_cast<SafetyLevel>(k))] = r.per_level[k];
  d["per_level"] = levels;
  nb::dict violations;
  for (const fuzz::Guarantee& g : fuzz::kGuarantees) violations[g.name] = r.*g.violations;
  d["violations"] = violations;
  return d;
}

}  // namespace

}  // namespace exoctl::devtools

NB_MODULE(_devtools, m) {
  using namespace exoctl;
  using namespace exoctl::devtools;
  nb::module_::import_("exoctl._core");  // the bound types (pipeline, controllers, supervisor)
  m.def("benchmark_pipeline", &benchmark, "pipeline"_a, "q"_a, "dq"_a, "forces"_a, "torques"_a,
        "steps"_a,
        "Per-step times (ns) of the pipeline and of each stage, timed in C++ with steady_clock.");
  m.def("benchmark_sliding_mode", &benchmark_sliding_mode, "controller"_a, "steps"_a,
        "Per-step times (ns) of SlidingModeForcePosition.update, timed in C++.");
  m.def("benchmark_velocity_observer", &benchmark_velocity_observer, "mjcf_path"_a, "dt"_a,
        "bandwidth_hz"_a, "force_frame"_a, "steps"_a,
        "Per-step times (ns) of VelocityObserver.correct + predict, timed in C++.");
  m.def("benchmark_impedance_filter", &benchmark_impedance_filter, "filter"_a, "steps"_a,
        "Per-step times (ns) of ImpedanceFilter.update, timed in C++.");
  m.def("fuzz_supervisor", &fuzz_report, "supervisor"_a, "inputs"_a, "seed"_a = 0,
        "Supervised-step fuzz (benchmarks/supervisor_fuzz.hpp): per-level counts and the count of "
        "each violated guarantee (all must be 0).");
}
