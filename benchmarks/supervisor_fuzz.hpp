#pragma once
// The supervised step under fuzzing: a controller (joint PD with gravity compensation) -> the
// SafetySupervisor -> the command, fed mostly valid input (a smooth arm motion inside every limit)
// with sparse faults of every class and resets now and then, so that running, degraded and safe
// stop are all visited. After every cycle the guarantees are checked:
//   - every output torque finite and within its limit; in emergency stop zero, with the phases
//     shorted (and the holding brakes only then);
//   - the level never falls without reset() (an emergency stop stays latched; nothing returns to
//     running without a reset);
//   - a cycle with an active fault is not in running, and every fault kind that becomes active
//     is recorded in the fault ring;
//   - the oscillation hold only in safe stop, never while yielding.
// A fault class of its own is an oscillation of the cuff forces (1 s at 3 Hz, three times the
// oscillation limit): the monitor trips into the oscillation hold.
// Used by `exoctl safety fuzz` (RandomDraw, exoctl._devtools) and the libFuzzer target
// benchmarks/fuzz/fuzz_supervised_step.cpp (BytesDraw).
#include <Eigen/Core>
#include <cstdint>

#include "exoctl/baselines.hpp"
#include "exoctl/safety.hpp"
#include "fuzz_draw.hpp"

namespace exoctl::fuzz {

struct FuzzReport {
  std::uint64_t inputs = 0;
  std::uint64_t per_level[4] = {0, 0, 0, 0};
  std::uint64_t resets = 0;
  double max_torque_ratio = 0;         ///< max_j |tau_j| / torque_limit_j seen
  std::uint64_t oscillation_hold = 0;  ///< inputs in the oscillation hold
  // Violations of the guarantees (all must stay 0).
  std::uint64_t non_finite_torque = 0;  ///< outputs with a NaN or Inf entry
  std::uint64_t torque_over_limit = 0;  ///< outputs with |tau_j| > torque_limit_j
  std::uint64_t emergency_torque = 0;   ///< emergency stop with torque, or brakes outside one
  std::uint64_t level_fell = 0;         ///< the level went down without reset()
  std::uint64_t fault_in_running = 0;   ///< a fault active while the output says running
  std::uint64_t unrecorded_fault = 0;   ///< a kind became active and the ring did not grow
  std::uint64_t hold_outside_stop = 0;  ///< the oscillation hold outside safe stop or yielding
  std::uint64_t violations() const;
};

/// The guarantees by name, each with its violation counter: the one list that the sum, the
/// report of `exoctl safety fuzz` and the tests read.
struct Guarantee {
  const char* name;
  std::uint64_t FuzzReport::*violations;
};
inline constexpr Guarantee kGuarantees[] = {
    {"non_finite_torque", &FuzzReport::non_finite_torque},
    {"torque_over_limit", &FuzzReport::torque_over_limit},
    {"emergency_torque", &FuzzReport::emergency_torque},
    {"level_fell", &FuzzReport::level_fell},
    {"fault_in_running", &FuzzReport::fault_in_running},
    {"unrecorded_fault", &FuzzReport::unrecorded_fault},
    {"hold_outside_stop", &FuzzReport::hold_outside_stop},
};

inline std::uint64_t FuzzReport::violations() const {
  std::uint64_t total = 0;
  for (const Guarantee& g : kGuarantees) total += this->*g.violations;
  return total;
}

class SupervisedStepFuzz {
 public:
  explicit SupervisedStepFuzz(const SafetySupervisor& supervisor);
  /// One control cycle drawn from `draw`; returns false when it broke a guarantee.
  bool step(Draw& draw);
  const FuzzReport& report() const { return report_; }

 private:
  void start_episode(Draw& draw);
  void benign_input();
  void inject_fault(Draw& draw);

  const SafetySupervisor& supervisor_;
  JointPdGravity controller_;
  JointPdGravityInput pd_in_;
  JointPdGravityOutput pd_out_;
  SafetyInput in_;
  SafetyState state_;
  SafetyOutput out_;
  FuzzReport report_;
  // The episode's smooth motion: q_j = center_j + amplitude_j sin(omega s + phase_j).
  Eigen::VectorXd center_, amplitude_, phase_;
  double omega_ = 1, episode_start_ = 0, time_ = 0;
  int freeze_sensor_ = 0, freeze_command_ = 0;  ///< cycles left without a new sample / command
  int oscillating_ = 0;  ///< cycles left of an oscillation of the cuff forces
};

/// `inputs` cycles of SupervisedStepFuzz from a seed (deterministic).
FuzzReport fuzz_supervisor(const SafetySupervisor& supervisor, std::uint64_t inputs,
                           std::uint64_t seed);

}  // namespace exoctl::fuzz
