// libFuzzer target: the supervised step (joint PD -> SafetySupervisor -> command) driven by the
// fuzzer's bytes through the generator of `exoctl safety fuzz` (benchmarks/supervisor_fuzz.hpp),
// every guarantee checked after every cycle. A 7-joint, 3-cuff supervisor shaped like the
// EXO-UL7's default one.
#include <cstddef>
#include <cstdint>

#include "fuzz_check.hpp"
#include "supervisor_fuzz.hpp"

namespace {

exoctl::SafetySupervisor make_supervisor() {
  exoctl::SafetyParams p;
  p.dt = 1e-3;
  p.torque_limit = (Eigen::VectorXd(7) << 40, 40, 40, 20, 5, 5, 5).finished();
  p.torque_rate_limit = Eigen::VectorXd::Constant(7, 5000);
  p.velocity_limit = Eigen::VectorXd::Constant(7, 3);
  p.robot_lower = Eigen::VectorXd::Constant(7, -1.6);
  p.robot_upper = Eigen::VectorXd::Constant(7, 2.5);
  p.joint_lower = p.robot_lower.array() + 0.035;
  p.joint_upper = p.robot_upper.array() - 0.035;
  p.force_jump = 20;
  p.force_limit = Eigen::VectorXd::Constant(3, 30);
  p.moment_limit = Eigen::VectorXd::Constant(3, 1.8);
  p.full_scale = Eigen::MatrixXd::Constant(6, 3, 80);
  p.full_scale.bottomRows(3).setConstant(2);
  p.hold_damping = p.torque_limit / 20;
  p.yield_gain = 2;
  p.rom_stiffness = p.torque_limit * 10;
  p.brake_zone = 0.7;
  p.brake_damping = p.torque_limit / 8;
  return exoctl::SafetySupervisor(p);
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  static const exoctl::SafetySupervisor supervisor = make_supervisor();
  exoctl::fuzz::BytesDraw draw(data, size);
  exoctl::fuzz::SupervisedStepFuzz fuzz(supervisor);
  for (int k = 0; k < 4 * exoctl::fuzz::kMaxCycles && !draw.empty(); ++k) {
    if (!fuzz.step(draw)) {
      const auto& r = fuzz.report();
      std::fprintf(
          stderr,
          "cycle %d: non_finite %llu over_limit %llu emergency_torque %llu level_fell %llu "
          "fault_in_running %llu unrecorded %llu\n",
          k, (unsigned long long)r.non_finite_torque, (unsigned long long)r.torque_over_limit,
          (unsigned long long)r.emergency_torque, (unsigned long long)r.level_fell,
          (unsigned long long)r.fault_in_running, (unsigned long long)r.unrecorded_fault);
      EXOCTL_FUZZ_CHECK(false && "a guarantee of the supervised step");
    }
  }
  return 0;
}
