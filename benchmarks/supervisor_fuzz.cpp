#include "supervisor_fuzz.hpp"

#include <algorithm>
#include <bitset>
#include <cmath>

namespace exoctl::fuzz {

namespace {

constexpr double kPi = 3.141592653589793;
// Per cycle: a reset now and then, faults twice as often (so that about a third of the cycles
// run before the episode's first fault), three in four of them ones that only degrade (a
// degraded episode lasts until a later fault or the reset): a Markov chain of these rates spends
// about 1/3 of the cycles in each of running, degraded and safe stop, 3 % in emergency stop.
constexpr int kResetOneIn = 300;
constexpr int kFaultOneIn = 150;

double mid(double lower, double upper) {
  return std::isfinite(lower + upper) ? (lower + upper) / 2 : 0.0;
}
double half(double lower, double upper) {
  return std::isfinite(upper - lower) ? (upper - lower) / 2 : 1.0;
}

JointPdGravityParams pd_params(Eigen::Index joints) {
  return {Eigen::VectorXd::Constant(joints, 50.0), Eigen::VectorXd::Constant(joints, 2.0),
          Eigen::VectorXd::Constant(joints, 1e6)};
}

}  // namespace

SupervisedStepFuzz::SupervisedStepFuzz(const SafetySupervisor& supervisor)
    : supervisor_(supervisor),
      controller_(pd_params(supervisor.joints())),
      pd_in_(supervisor.joints()),
      pd_out_(supervisor.joints()),
      in_(supervisor),
      state_(supervisor),
      out_(supervisor),
      center_(Eigen::VectorXd::Zero(supervisor.joints())),
      amplitude_(Eigen::VectorXd::Zero(supervisor.joints())),
      phase_(Eigen::VectorXd::Zero(supervisor.joints())) {}

void SupervisedStepFuzz::start_episode(Draw& draw) {
  const SafetyParams& p = supervisor_.params();
  omega_ = draw.uniform(0.5, 3.0);
  episode_start_ = time_;
  for (Eigen::Index j = 0; j < center_.size(); ++j) {
    center_[j] = mid(p.joint_lower[j], p.joint_upper[j]);
    // Within 30 % of the range of motion and of the velocity limit.
    amplitude_[j] = std::min(0.3 * half(p.joint_lower[j], p.joint_upper[j]),
                             0.3 * std::min(p.velocity_limit[j], 10.0) / omega_);
    phase_[j] = draw.uniform(0, 2 * kPi);
  }
  for (Eigen::Index r = 0; r < in_.sensor_jacobian.rows(); ++r) {
    for (Eigen::Index j = 0; j < in_.sensor_jacobian.cols(); ++j)
      in_.sensor_jacobian(r, j) = draw.uniform(-0.5, 0.5);
  }
}

// Every value inside its limit and changing slowly: nothing trips.
void SupervisedStepFuzz::benign_input() {
  const SafetyParams& p = supervisor_.params();
  const double s = time_ - episode_start_;
  in_.time = time_;
  for (Eigen::Index j = 0; j < center_.size(); ++j) {
    const double angle = omega_ * s + phase_[j];
    pd_in_.q[j] = center_[j] + amplitude_[j] * std::sin(angle);
    pd_in_.dq[j] = amplitude_[j] * omega_ * std::cos(angle);
    pd_in_.dq_desired[j] = pd_in_.dq[j];
    pd_in_.q_desired[j] = pd_in_.q[j];
    pd_in_.gravity[j] = 0;
  }
  for (Eigen::Index a = 0; a < in_.gravity.size(); ++a) {
    const auto j = p.actuated[static_cast<std::size_t>(a)];
    const double limit = p.torque_limit[a], angle = omega_ * s + phase_[j];
    pd_in_.q_desired[j] += 0.1 * limit / 50.0 * std::sin(2 * angle);  // 0.1 limit through K_p
    pd_in_.gravity[j] = 0.3 * limit * std::cos(angle);
  }
  for (Eigen::Index i = 0; i < in_.force.cols(); ++i) {
    const double force = 0.3 * std::min({p.force_limit[i], p.bias_drift_limit,
                                         p.full_scale.col(i).head<3>().minCoeff()});
    const double moment =
        0.3 * std::min({p.moment_limit[i], p.full_scale.col(i).tail<3>().minCoeff(), 1.0});
    for (int a = 0; a < 3; ++a) {
      in_.force(a, i) = force * std::sin(omega_ * s + 2 * a + static_cast<double>(i));
      in_.moment(a, i) = moment * std::cos(omega_ * s + 2 * a + static_cast<double>(i));
    }
    if (oscillating_ > 0 && std::isfinite(p.oscillation_limit))
      in_.force(1, i) += 3 * p.oscillation_limit * std::sin(2 * kPi * 3 * time_);
  }
  if (oscillating_ > 0) --oscillating_;
  in_.has_reference = true;
  for (int a = 0; a < 3; ++a) {
    in_.x_reference[a] =
        mid(p.workspace_lower[a], p.workspace_upper[a]) +
        0.3 * half(p.workspace_lower[a], p.workspace_upper[a]) * std::sin(omega_ * s + a);
  }
  in_.emergency = false;
}

// One fault of a class picked at random, into this cycle's input.
void SupervisedStepFuzz::inject_fault(Draw& draw) {
  const SafetyParams& p = supervisor_.params();
  const Eigen::Index nj = center_.size(), na = in_.tau_command.size(), ns = in_.force.cols();
  const auto j = static_cast<Eigen::Index>(draw.below(static_cast<int>(nj)));
  const auto a = static_cast<Eigen::Index>(draw.below(static_cast<int>(na)));
  const auto i =
      static_cast<Eigen::Index>(draw.below(static_cast<int>(std::max<Eigen::Index>(ns, 1))));
  const int r = draw.below(100);
  if (r < 74) {  // degrade: torque above its limit (clamped) or one loop overrun
    if (r < 50) {
      in_.tau_command[a] = (draw.below(2) ? 1 : -1) * p.torque_limit[a] * draw.uniform(1.0, 3.0);
    } else {  // the clock runs on: the next period is on time again
      time_ += p.dt * (p.overrun_tolerance + draw.uniform(0.01, 0.5));
      in_.time = time_;
    }
    return;
  }
  if (r < 96) {  // safe stop
    switch (draw.below(11)) {
      case 0:
        pd_in_.dq[j] = std::nextafter(p.velocity_limit[j], INFINITY) * (draw.below(2) ? 1 : -1);
        break;
      case 1:
        pd_in_.q[j] = draw.below(2) ? std::nextafter(p.joint_upper[j], INFINITY)
                                    : std::nextafter(p.joint_lower[j], -INFINITY);
        break;
      case 2:
        if (ns) in_.force(draw.below(3), i) += draw.uniform(1.0, 2.0) * p.force_limit[i];
        break;
      case 3:
        if (ns) in_.force(2, i) = std::nextafter(p.full_scale(2, i), INFINITY);
        break;
      case 4:
        freeze_sensor_ = p.stale_cycles + 1;
        break;
      case 5:
        freeze_command_ = p.command_timeout_cycles + 1;
        break;
      case 6:
        in_.tau_command[a] = std::numeric_limits<double>::quiet_NaN();
        break;
      case 7:
        in_.x_reference[draw.below(3)] = 1.5 * p.workspace_upper[0] + 1;
        break;
      case 8:
        in_.time -= p.dt * draw.below(3);
        break;
      case 9:  // the cuff forces oscillate: the monitor trips after a few swings
        oscillating_ = static_cast<int>(std::lround(1.0 / p.dt));
        break;
      default:
        pd_in_.q[j] += 2 * p.encoder_jump;
        break;
    }
    return;
  }
  if (r < 98) {  // emergency stop
    switch (draw.below(3)) {
      case 0:
        pd_in_.q[j] = std::numeric_limits<double>::quiet_NaN();
        break;
      case 1:
        in_.gravity[a] = std::numeric_limits<double>::infinity();
        break;
      default:
        in_.emergency = true;
        break;
    }
    return;
  }
  // Anything: a hostile value into a field picked at random.
  switch (draw.below(8)) {
    case 0:
      pd_in_.q[j] = draw.hostile(1.0);
      break;
    case 1:
      pd_in_.dq[j] = draw.hostile(p.velocity_limit[j]);
      break;
    case 2:
      in_.tau_command[a] = draw.hostile(p.torque_limit[a]);
      break;
    case 3:
      in_.gravity[a] = draw.hostile(p.torque_limit[a]);
      break;
    case 4:
      if (ns) in_.force(draw.below(3), i) = draw.hostile(p.force_limit[i]);
      break;
    case 5:
      if (ns) in_.moment(draw.below(3), i) = draw.hostile(1.0);
      break;
    case 6:
      in_.time = draw.hostile(time_);
      break;
    default:
      if (in_.sensor_jacobian.rows() > 0)
        in_.sensor_jacobian(draw.below(static_cast<int>(in_.sensor_jacobian.rows())), j) =
            draw.hostile(1.0);
  }
}

bool SupervisedStepFuzz::step(Draw& draw) {
  const SafetyParams& p = supervisor_.params();
  if (report_.inputs == 0) start_episode(draw);
  const bool reset = draw.one_in(kResetOneIn);
  if (reset) {
    supervisor_.reset(state_);
    ++report_.resets;
    start_episode(draw);
  }
  time_ += p.dt;
  benign_input();
  const bool fault = draw.one_in(kFaultOneIn);
  if (fault) inject_fault(draw);
  if (draw.one_in(1000)) in_.controller_id = draw.below(4);
  controller_.update(pd_in_, pd_out_);
  in_.q = pd_in_.q;
  in_.dq = pd_in_.dq;
  for (Eigen::Index a = 0; a < in_.tau_command.size(); ++a) {
    const auto j = p.actuated[static_cast<std::size_t>(a)];
    const bool commanded = fault && (std::isnan(in_.tau_command[a]) ||
                                     std::abs(in_.tau_command[a]) > p.torque_limit[a]);
    if (!commanded) in_.tau_command[a] = pd_out_.tau[j];
    if (!(fault && !std::isfinite(in_.gravity[a]))) in_.gravity[a] = pd_in_.gravity[j];
  }
  if (freeze_sensor_ > 0)
    --freeze_sensor_;
  else
    ++in_.sensor_counter;
  if (freeze_command_ > 0)
    --freeze_command_;
  else
    ++in_.command_counter;

  const SafetyLevel before = state_.level;
  const std::uint32_t active_before = state_.previous_active;  // 0 after reset()
  const std::uint64_t recorded_before = state_.recorded;
  supervisor_.update(in_, state_, out_);
  // The hostile values stay for one cycle only.
  if (fault) {
    for (Eigen::Index a = 0; a < in_.tau_command.size(); ++a) in_.tau_command[a] = 0;
  }

  FuzzReport& r = report_;
  const std::uint64_t violations = r.violations();
  ++r.inputs;
  ++r.per_level[static_cast<int>(out_.level)];
  if (!out_.tau.allFinite()) ++r.non_finite_torque;
  bool over = false;
  for (Eigen::Index a = 0; a < out_.tau.size(); ++a) {
    over = over || std::abs(out_.tau[a]) > p.torque_limit[a];
    if (std::isfinite(out_.tau[a]))
      r.max_torque_ratio = std::max(r.max_torque_ratio, std::abs(out_.tau[a]) / p.torque_limit[a]);
  }
  if (over) ++r.torque_over_limit;
  const bool emergency = out_.level == SafetyLevel::emergency_stop;
  if ((emergency && !out_.tau.isZero(0)) || out_.phases_shorted != emergency ||
      (out_.holding_brake && !emergency)) {
    ++r.emergency_torque;
  }
  if (!reset && out_.level < before) ++r.level_fell;
  if (out_.active != 0 && out_.level == SafetyLevel::running) ++r.fault_in_running;
  const auto rising = std::bitset<32>(out_.active & ~active_before).count();
  if (state_.recorded - recorded_before < rising) ++r.unrecorded_fault;
  if (out_.oscillation_hold) ++r.oscillation_hold;
  if (out_.oscillation_hold && (out_.level != SafetyLevel::safe_stop || out_.yielding))
    ++r.hold_outside_stop;
  return r.violations() == violations;
}

FuzzReport fuzz_supervisor(const SafetySupervisor& supervisor, std::uint64_t inputs,
                           std::uint64_t seed) {
  RandomDraw draw(seed);
  SupervisedStepFuzz fuzz(supervisor);
  for (std::uint64_t k = 0; k < inputs; ++k) fuzz.step(draw);
  return fuzz.report();
}

}  // namespace exoctl::fuzz
