// libFuzzer target: TaskSpacePipeline::update on the EXO-UL7 with each reference method (the
// input's first byte picks PID admittance, impedance filter or a fixed pose), fed q, dq and the
// three cuff wrenches as raw doubles, cycle after cycle. Properties: the torque is finite and
// within the controller's limit, and a cycle with a non-finite reading gives output.fault and
// zero torque.
#include <cstddef>
#include <cstdint>
#include <limits>

#include "exoctl/pipeline.hpp"
#include "fuzz_check.hpp"
#include "mjcf_model.hpp"  // cpp/tests: pinocchio reads the shipped MJCF

namespace {

exoctl::ReferenceBounds bounds() {
  return {Eigen::VectorXd::Zero(6), Eigen::VectorXd::Constant(6, 0.5),
          Eigen::VectorXd::Constant(6, -1.0), Eigen::VectorXd::Constant(6, 1.0)};
}

exoctl::TaskSpacePipelineParams params(exoctl::ReferenceKind reference) {
  exoctl::TaskSpacePipelineParams p;
  p.sensor_frames = {"upper_arm_sensor", "forearm_sensor", "handle_sensor"};
  p.fusion = {Eigen::Vector3d::Ones(), Eigen::Vector3d::Ones(), {true, true, false}};
  p.reference = reference;
  p.admittance = {1e-3,
                  Eigen::VectorXd::Constant(6, 0.01),
                  Eigen::VectorXd::Constant(6, 0.001),
                  Eigen::VectorXd::Constant(6, 1e-4),
                  20,
                  bounds()};
  p.impedance_filter = {1e-3, Eigen::VectorXd::Constant(6, 1.0), Eigen::VectorXd::Constant(6, 20.0),
                        Eigen::VectorXd::Constant(6, 100.0), bounds()};
  p.controller.dt = 1e-3;  // the references'
  p.controller.Kp = Eigen::VectorXd::Constant(7, 500);
  p.controller.Ki = Eigen::VectorXd::Constant(7, 10);
  p.controller.Kd = Eigen::VectorXd::Constant(7, 20);
  p.controller.integral_limit = Eigen::VectorXd::Constant(7, 1.0);
  p.controller.torque_limit = Eigen::VectorXd::Constant(7, 40);
  p.controller.gravity_compensation = true;
  p.controller.augmentation.b = Eigen::VectorXd::Unit(7, 6);
  return p;
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  using exoctl::ReferenceKind;
  static const pinocchio::Model model = exoctl::load_mjcf_model(exoctl::fuzz::kExoUl7);
  static const exoctl::TaskSpacePipeline pipelines[3] = {
      {model, params(ReferenceKind::PidAdmittance)},
      {model, params(ReferenceKind::ImpedanceFilter)},
      {model, params(ReferenceKind::Fixed)}};
  if (size == 0) return 0;
  const exoctl::TaskSpacePipeline& pipeline = pipelines[data[0] % 3];
  exoctl::fuzz::BytesDraw draw(data + 1, size - 1);
  exoctl::TaskSpacePipelineState state(pipeline);
  exoctl::TaskSpacePipelineOutput output(pipeline);
  Eigen::VectorXd q(7), dq(7);
  Eigen::Matrix3Xd forces(3, 3), torques(3, 3);
  const Eigen::VectorXd& limit = pipeline.controller().params().torque_limit;
  exoctl::fuzz::read(draw, q);
  if (!q.allFinite()) q.setZero();
  pipeline.reset(q, state);
  for (int k = 0; k < exoctl::fuzz::kMaxCycles && !draw.empty(); ++k) {
    exoctl::fuzz::read(draw, q);
    exoctl::fuzz::read(draw, dq);
    exoctl::fuzz::read(draw, forces);
    exoctl::fuzz::read(draw, torques);
    pipeline.update(q, dq, forces, torques, state, output);
    EXOCTL_FUZZ_CHECK(exoctl::fuzz::within(output.tau, limit));
    const bool finite =
        q.allFinite() && dq.allFinite() && forces.allFinite() && torques.allFinite();
    if (!finite) EXOCTL_FUZZ_CHECK(output.fault && output.tau.isZero(0));
  }
  return 0;
}
