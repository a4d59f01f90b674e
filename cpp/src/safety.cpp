#include "exoctl/safety.hpp"

#include <algorithm>
#include <array>
#include <cmath>
#include <limits>

#include "exoctl/params.hpp"

namespace exoctl {

namespace {

constexpr SafetyLevel kRunning = SafetyLevel::running;
constexpr SafetyLevel kDegraded = SafetyLevel::degraded;
constexpr SafetyLevel kSafeStop = SafetyLevel::safe_stop;
constexpr SafetyLevel kEmergency = SafetyLevel::emergency_stop;

SafetyLevel higher(SafetyLevel a, SafetyLevel b) noexcept { return a > b ? a : b; }

// What one update() found: the first occurrence of each kind and the level asked for.
struct Findings {
  std::uint32_t active = 0;
  SafetyLevel request = kRunning;
  std::array<FaultRecord, kFaultKinds> first{};

  void flag(FaultKind kind, int index, double value, double limit, SafetyLevel action) noexcept {
    const auto k = static_cast<int>(kind);
    if (!(active & (1u << k))) {
      active |= 1u << k;
      first[k].kind = kind;
      first[k].index = index;
      first[k].value = value;
      first[k].limit = limit;
      first[k].action = action;
    }
    first[k].action = higher(first[k].action, action);
    request = higher(request, action);
  }
};

constexpr std::uint32_t bit(FaultKind kind) { return 1u << static_cast<int>(kind); }
// The faults that start a yielding safe stop, and those it survives (they say nothing against
// the force data or the joint readings it moves by; an interaction oscillation during a yield is
// the patient's push ringing in the band, a spasm's burst: BENCHMARKS.md, issue 29).
constexpr std::uint32_t kYieldTriggers =
    bit(FaultKind::interaction_force) | bit(FaultKind::interaction_torque);
constexpr std::uint32_t kYieldCompatible =
    kYieldTriggers | bit(FaultKind::joint_range) | bit(FaultKind::torque_limit) |
    bit(FaultKind::torque_rate) | bit(FaultKind::command_loss) | bit(FaultKind::velocity_limit) |
    bit(FaultKind::command_non_finite) | bit(FaultKind::workspace) |
    bit(FaultKind::interaction_oscillation);
// The faults against the joint readings the oscillation hold holds by: they end it.
constexpr std::uint32_t kOscillationHoldEnds =
    bit(FaultKind::encoder_range) | bit(FaultKind::encoder_jump) | bit(FaultKind::joint_non_finite);
// The faults against the force data: once one is seen, the cuff torques no longer say who drives
// a joint (escalate).
constexpr std::uint32_t kForceDataFaults =
    bit(FaultKind::sensor_non_finite) | bit(FaultKind::sensor_saturated) |
    bit(FaultKind::force_jump) | bit(FaultKind::sensor_stale) | bit(FaultKind::bias_drift);

// The joint torque of the measured cuff wrenches on joint j, sum_i J_i^T w_i: what the patient
// applies to that joint through the cuffs.
double cuff_torque(const SafetyInput& in, Eigen::Index j) noexcept {
  double torque = 0;
  for (Eigen::Index i = 0; i < in.force.cols(); ++i) {
    Eigen::Matrix<double, 6, 1> wrench;
    wrench << in.force.col(i), in.moment.col(i);
    torque += in.sensor_jacobian.col(j).segment<6>(6 * i).dot(wrench);
  }
  return torque;
}

int blend_cycles(const SafetyParams& p) {
  return p.switch_time > 0 ? std::max(1, static_cast<int>(std::lround(p.switch_time / p.dt))) : 0;
}

}  // namespace

const char* fault_name(FaultKind kind) noexcept {
  static const char* const names[] = {"torque_limit",
                                      "torque_rate",
                                      "velocity_limit",
                                      "joint_range",
                                      "encoder_range",
                                      "encoder_jump",
                                      "force_jump",
                                      "interaction_force",
                                      "interaction_torque",
                                      "sensor_saturated",
                                      "sensor_non_finite",
                                      "joint_non_finite",
                                      "sensor_stale",
                                      "command_loss",
                                      "command_non_finite",
                                      "gravity_non_finite",
                                      "bias_drift",
                                      "workspace",
                                      "timestamp",
                                      "loop_overrun",
                                      "brake_failure",
                                      "emergency_request",
                                      "interaction_oscillation"};
  static_assert(sizeof names / sizeof names[0] == kFaultKinds, "one name per fault kind");
  const auto k = static_cast<int>(kind);
  return k >= 0 && k < kFaultKinds ? names[k] : "none";
}

const char* level_name(SafetyLevel level) noexcept {
  switch (level) {
    case kRunning:
      return "running";
    case kDegraded:
      return "degraded";
    case kSafeStop:
      return "safe_stop";
    case kEmergency:
      return "emergency_stop";
  }
  return "unknown";
}

SafetySupervisor::SafetySupervisor(SafetyParams params) : params_(std::move(params)) {
  SafetyParams& p = params_;
  params::require_positive("dt", p.dt);
  const Eigen::Index nj = p.velocity_limit.size(), na = p.torque_limit.size(),
                     ns = p.force_limit.size();
  params::require(nj > 0, "velocity_limit must have at least one joint");
  params::require(na > 0, "torque_limit must have at least one actuated joint");
  if (p.actuated.empty()) {
    params::require(na == nj, "actuated may be empty only when every joint is actuated (" +
                                  std::to_string(nj) + " joints, " + std::to_string(na) +
                                  " torques)");
    for (int j = 0; j < nj; ++j) p.actuated.push_back(j);
  }
  params::require(static_cast<Eigen::Index>(p.actuated.size()) == na,
                  "actuated must have " + std::to_string(na) + " entries, got " +
                      std::to_string(p.actuated.size()));
  for (std::size_t a = 0; a < p.actuated.size(); ++a) {
    params::require(p.actuated[a] >= 0 && p.actuated[a] < nj,
                    "actuated[" + std::to_string(a) + "] must be a joint in [0, " +
                        std::to_string(nj) + "), got " + std::to_string(p.actuated[a]));
  }
  params::require_positive("torque_limit", p.torque_limit);
  if (p.torque_rate_limit.size() == 0)
    p.torque_rate_limit = Eigen::VectorXd::Constant(na, INFINITY);
  params::require_size("torque_rate_limit", p.torque_rate_limit, na);
  params::require_bound("torque_rate_limit", p.torque_rate_limit);
  params::require_bound("velocity_limit", p.velocity_limit);
  for (const char* name : {"joint_lower", "joint_upper", "robot_lower", "robot_upper"}) {
    const std::string field = name;
    Eigen::VectorXd& v = field == "joint_lower"   ? p.joint_lower
                         : field == "joint_upper" ? p.joint_upper
                         : field == "robot_lower" ? p.robot_lower
                                                  : p.robot_upper;
    if (v.size() == 0)
      v = Eigen::VectorXd::Constant(
          nj, field.find("lower") != std::string::npos ? -INFINITY : INFINITY);
    params::require_size(field, v, nj);
    for (Eigen::Index j = 0; j < nj; ++j)
      params::require(!std::isnan(v[j]), field + "[" + std::to_string(j) + "] is NaN");
  }
  for (Eigen::Index j = 0; j < nj; ++j) {
    const std::string at = "[" + std::to_string(j) + "]";
    params::require(p.joint_lower[j] < p.joint_upper[j],
                    "joint_lower" + at + " " + params::number(p.joint_lower[j]) +
                        " must be below joint_upper" + at + " " + params::number(p.joint_upper[j]));
    params::require(p.robot_lower[j] <= p.joint_lower[j] && p.joint_upper[j] <= p.robot_upper[j],
                    "the patient's range of motion" + at + " [" + params::number(p.joint_lower[j]) +
                        ", " + params::number(p.joint_upper[j]) +
                        "] rad must lie within the robot's [" + params::number(p.robot_lower[j]) +
                        ", " + params::number(p.robot_upper[j]) + "] rad");
  }
  params::require_positive("encoder_jump", p.encoder_jump);
  params::require(p.force_jump > 0, "force_jump must be > 0, got " + params::number(p.force_jump));
  params::require_positive("force_limit", p.force_limit);
  if (p.moment_limit.size() == 0) p.moment_limit = Eigen::VectorXd::Constant(ns, INFINITY);
  params::require_size("moment_limit", p.moment_limit, ns);
  params::require_bound("moment_limit", p.moment_limit);
  if (p.full_scale.size() == 0) p.full_scale = Eigen::MatrixXd::Constant(6, ns, INFINITY);
  params::require(p.full_scale.rows() == 6 && p.full_scale.cols() == ns,
                  "full_scale must be 6 x " + std::to_string(ns) + ", got " +
                      std::to_string(p.full_scale.rows()) + " x " +
                      std::to_string(p.full_scale.cols()));
  for (Eigen::Index i = 0; i < ns; ++i)
    params::require_bound("full_scale column " + std::to_string(i), p.full_scale.col(i));
  params::require_positive("bias_drift_limit", p.bias_drift_limit);
  params::require_positive("bias_time_constant", p.bias_time_constant);
  params::require(p.oscillation_limit > 0,
                  "oscillation_limit must be > 0, got " + params::number(p.oscillation_limit));
  params::require_positive("oscillation_window", p.oscillation_window);
  params::require(p.oscillation_swings >= 1,
                  "oscillation_swings must be >= 1, got " + std::to_string(p.oscillation_swings));
  params::require(
      std::isfinite(p.oscillation_low_hz) && p.oscillation_low_hz > 0 &&
          p.oscillation_low_hz < p.oscillation_high_hz && p.oscillation_high_hz < 0.5 / p.dt,
      "the oscillation band needs 0 < oscillation_low_hz < oscillation_high_hz < "
      "the Nyquist frequency " +
          params::number(0.5 / p.dt) + " Hz, got " + params::number(p.oscillation_low_hz) +
          " and " + params::number(p.oscillation_high_hz));
  for (int a = 0; a < 3; ++a) {
    params::require(
        std::isfinite(p.workspace_lower[a]) && std::isfinite(p.workspace_upper[a]) &&
            p.workspace_lower[a] < p.workspace_upper[a],
        "workspace_lower[" + std::to_string(a) + "] " + params::number(p.workspace_lower[a]) +
            " must be finite and below workspace_upper " + params::number(p.workspace_upper[a]));
  }
  params::require(p.stale_cycles >= 0,
                  "stale_cycles must be >= 0, got " + std::to_string(p.stale_cycles));
  params::require(p.command_timeout_cycles >= 0, "command_timeout_cycles must be >= 0, got " +
                                                     std::to_string(p.command_timeout_cycles));
  params::require_nonnegative("overrun_tolerance", p.overrun_tolerance);
  params::require(p.overrun_limit >= 0,
                  "overrun_limit must be >= 0, got " + std::to_string(p.overrun_limit));
  params::require(p.saturation_limit >= 0,
                  "saturation_limit must be >= 0, got " + std::to_string(p.saturation_limit));
  if (p.hold_damping.size() == 0) p.hold_damping = Eigen::VectorXd::Zero(na);
  params::require_size("hold_damping", p.hold_damping, na);
  params::require_positive("hold_damping", p.hold_damping, true);
  if (p.oscillation_hold_stiffness.size() == 0)
    p.oscillation_hold_stiffness = Eigen::VectorXd::Zero(na);
  params::require_size("oscillation_hold_stiffness", p.oscillation_hold_stiffness, na);
  params::require_positive("oscillation_hold_stiffness", p.oscillation_hold_stiffness, true);
  if (p.oscillation_hold_damping.size() == 0) p.oscillation_hold_damping = p.hold_damping;
  params::require_size("oscillation_hold_damping", p.oscillation_hold_damping, na);
  params::require_positive("oscillation_hold_damping", p.oscillation_hold_damping, true);
  params::require(
      p.oscillation_hold_corner_hz >= 0 && p.oscillation_hold_corner_hz < p.oscillation_low_hz,
      "oscillation_hold_corner_hz must be in [0, oscillation_low_hz = " +
          params::number(p.oscillation_low_hz) + ") Hz, got " +
          params::number(p.oscillation_hold_corner_hz));
  params::require(std::isfinite(p.yield_gain) && p.yield_gain >= 0,
                  "yield_gain must be finite and >= 0, got " + params::number(p.yield_gain));
  if (p.rom_stiffness.size() == 0) p.rom_stiffness = Eigen::VectorXd::Zero(na);
  params::require_size("rom_stiffness", p.rom_stiffness, na);
  params::require_positive("rom_stiffness", p.rom_stiffness, true);
  params::require_nonnegative("brake_zone", p.brake_zone);
  if (p.brake_damping.size() == 0) p.brake_damping = Eigen::VectorXd::Zero(na);
  params::require_size("brake_damping", p.brake_damping, na);
  params::require_positive("brake_damping", p.brake_damping, true);
  params::require_positive("brake_time", p.brake_time);
  params::require_nonnegative("switch_time", p.switch_time);
  params::require(
      std::isfinite(p.holding_brake_delay) && p.holding_brake_delay >= 0,
      "holding_brake_delay must be finite and >= 0, got " + params::number(p.holding_brake_delay));
  params::require(p.fault_capacity >= 1,
                  "fault_capacity must be >= 1, got " + std::to_string(p.fault_capacity));
}

SafetyInput::SafetyInput(const SafetySupervisor& s)
    : q(Eigen::VectorXd::Zero(s.joints())),
      dq(Eigen::VectorXd::Zero(s.joints())),
      force(Eigen::Matrix3Xd::Zero(3, s.sensors())),
      moment(Eigen::Matrix3Xd::Zero(3, s.sensors())),
      tau_command(Eigen::VectorXd::Zero(s.actuated())),
      gravity(Eigen::VectorXd::Zero(s.actuated())),
      sensor_jacobian(Eigen::MatrixXd::Zero(6 * s.sensors(), s.joints())) {}

SafetyOutput::SafetyOutput(const SafetySupervisor& s) : tau(Eigen::VectorXd::Zero(s.actuated())) {}

SafetyState::SafetyState(const SafetySupervisor& s)
    : q_previous(Eigen::VectorXd::Zero(s.joints())),
      tau_previous(Eigen::VectorXd::Zero(s.actuated())),
      blend_from(Eigen::VectorXd::Zero(s.actuated())),
      blend_cycle(blend_cycles(s.params())),
      force_mean(Eigen::Matrix3Xd::Zero(3, s.sensors())),
      force_previous(Eigen::Matrix3Xd::Zero(3, s.sensors())),
      band_input(Eigen::Matrix3Xd::Zero(3, s.sensors())),
      band_high(Eigen::Matrix3Xd::Zero(3, s.sensors())),
      band_force(Eigen::Matrix3Xd::Zero(3, s.sensors())),
      band_power(Eigen::VectorXd::Zero(s.sensors())),
      band_side(Eigen::Matrix3Xd::Zero(3, s.sensors())),
      band_swings(Eigen::Matrix3Xd::Zero(3, s.sensors())),
      band_swing_time(Eigen::Matrix3Xd::Zero(3, s.sensors())),
      q_hold(Eigen::VectorXd::Zero(s.joints())),
      hold_slow(Eigen::VectorXd::Zero(s.joints())),
      ring(static_cast<std::size_t>(s.params().fault_capacity)) {
  previous_action.fill(kRunning);
}

namespace {

// The ring's slot of record r (0: the first recorded): the first half of the capacity keeps the
// first records, the rest turns over with the newest. What brought a stop is among the first;
// later faults, such as a slow machine's overruns, must not push it out.
std::size_t fault_slot(std::uint64_t r, std::size_t capacity) noexcept {
  const std::size_t first = capacity / 2, newest = capacity - first;
  return r < first ? static_cast<std::size_t>(r)
                   : first + static_cast<std::size_t>((r - first) % newest);
}

}  // namespace

std::size_t SafetyState::faults() const {
  return static_cast<std::size_t>(std::min<std::uint64_t>(recorded, ring.size()));
}

const FaultRecord& SafetyState::fault(std::size_t i) const {
  const std::size_t capacity = ring.size(), first = capacity / 2;
  if (recorded <= capacity || i < first) return ring.at(i);
  return ring.at(fault_slot(recorded - (capacity - i), capacity));  // the newest, oldest first
}

void SafetySupervisor::reset(SafetyState& state) const noexcept {
  state.level = kRunning;
  state.yielding = false;
  state.patient_stop = false;
  state.oscillation_hold = false;
  state.primed = false;
  state.stale = state.command_age = state.overruns = state.saturated = 0;
  state.blend_from = state.tau_previous;
  state.blend_cycle = 0;
  state.force_mean.setZero();
  state.band_high.setZero();
  state.band_force.setZero();
  state.band_power.setZero();
  state.band_side.setZero();
  state.band_swings.setZero();
  state.previous_active = 0;
  state.previous_action.fill(kRunning);
}

namespace {

// The checks of update(), in the order it runs them. Each flags what it finds into f; the tests
// named with each one hold it at its exact thresholds (cpp/tests/test_safety.cpp).

// Period and freshness (they need a previous update). Tests: LoopOverrunWatchdog,
// TimeStampsMustIncrease, StaleSensorAfterExactlyStaleCycles, CommandLossAfterTheTimeout.
void check_timing(const SafetyParams& p, const SafetyInput& in, SafetyState& state,
                  Findings& f) noexcept {
  const double time = in.time;
  if (state.primed) {
    const double period = time - state.last_time;
    const double overrun = p.dt * (1 + p.overrun_tolerance);
    if (!(std::isfinite(time) && period > 0)) {
      f.flag(FaultKind::timestamp, -1, period, 0, kSafeStop);
    } else if (period > overrun) {
      ++state.overruns;
      f.flag(FaultKind::loop_overrun, -1, period, overrun,
             state.overruns > p.overrun_limit ? kSafeStop : kDegraded);
    } else {
      state.overruns = 0;
    }
    state.stale = in.sensor_counter > state.last_sensor_counter ? 0 : state.stale + 1;
    if (state.stale > p.stale_cycles)
      f.flag(FaultKind::sensor_stale, -1, state.stale, p.stale_cycles, kSafeStop);
    state.command_age = in.command_counter > state.last_command_counter ? 0 : state.command_age + 1;
    if (state.command_age > p.command_timeout_cycles) {
      f.flag(FaultKind::command_loss, -1, state.command_age, p.command_timeout_cycles, kSafeStop);
    }
  }
  if (std::isfinite(time) && (!state.primed || time > state.last_time)) state.last_time = time;
  state.last_sensor_counter = std::max(state.last_sensor_counter, in.sensor_counter);
  state.last_command_counter = std::max(state.last_command_counter, in.command_counter);
  if (!state.primed) {
    state.last_sensor_counter = in.sensor_counter;
    state.last_command_counter = in.command_counter;
  }
}

// Joint readings: without finite q and dq no hold torque can be computed. Tests:
// VelocityLimitGivesTheDampedGravityHold, JointRangeOfMotionAndEncoderRange,
// EncoderJumpAtThePhysicalBound, NonFiniteSensorsAndCommands.
void check_joints(const SafetyParams& p, const SafetyInput& in, SafetyState& state,
                  Findings& f) noexcept {
  for (Eigen::Index j = 0; j < in.q.size(); ++j) {
    const double q = in.q[j], dq = in.dq[j];
    const int jj = static_cast<int>(j);
    if (!std::isfinite(q) || !std::isfinite(dq)) {
      f.flag(FaultKind::joint_non_finite, jj, std::isfinite(q) ? dq : q, 0, kEmergency);
      continue;
    }
    if (q < p.robot_lower[j] || q > p.robot_upper[j]) {
      f.flag(FaultKind::encoder_range, jj, q,
             q < p.robot_lower[j] ? p.robot_lower[j] : p.robot_upper[j], kSafeStop);
    } else if (q < p.joint_lower[j] || q > p.joint_upper[j]) {
      f.flag(FaultKind::joint_range, jj, q,
             q < p.joint_lower[j] ? p.joint_lower[j] : p.joint_upper[j], kSafeStop);
    }
    if (state.primed && std::abs(q - state.q_previous[j]) > p.encoder_jump) {
      f.flag(FaultKind::encoder_jump, jj, std::abs(q - state.q_previous[j]), p.encoder_jump,
             kSafeStop);
    }
    if (std::abs(dq) > p.velocity_limit[j])
      f.flag(FaultKind::velocity_limit, jj, std::abs(dq), p.velocity_limit[j], kSafeStop);
    state.q_previous[j] = q;
  }
}

// Cuff sensors. Tests: InteractionForceTrips, ForceJumpAtThePhysicalBound,
// SaturatedReadingAtFullScale, BiasDrift, NonFiniteSensorsAndCommands.
void check_sensors(const SafetyParams& p, const SafetyInput& in, SafetyState& state,
                   Findings& f) noexcept {
  const double alpha = 1 - std::exp(-p.dt / p.bias_time_constant);
  for (Eigen::Index i = 0; i < in.force.cols(); ++i) {
    const int ii = static_cast<int>(i);
    if (!in.force.col(i).allFinite() || !in.moment.col(i).allFinite()) {
      f.flag(FaultKind::sensor_non_finite, ii, std::numeric_limits<double>::quiet_NaN(), 0,
             kSafeStop);
      continue;
    }
    for (int a = 0; a < 6; ++a) {
      const double v = a < 3 ? in.force(a, i) : in.moment(a - 3, i);
      if (std::abs(v) >= p.full_scale(a, i))
        f.flag(FaultKind::sensor_saturated, 6 * ii + a, v, p.full_scale(a, i), kSafeStop);
    }
    const double jump = (in.force.col(i) - state.force_previous.col(i)).norm();
    if (state.primed && jump > p.force_jump)
      f.flag(FaultKind::force_jump, ii, jump, p.force_jump, kSafeStop);
    state.force_previous.col(i) = in.force.col(i);
    const double force = in.force.col(i).norm(), moment = in.moment.col(i).norm();
    if (force > p.force_limit[i])
      f.flag(FaultKind::interaction_force, ii, force, p.force_limit[i], kSafeStop);
    if (moment > p.moment_limit[i])
      f.flag(FaultKind::interaction_torque, ii, moment, p.moment_limit[i], kSafeStop);
    state.force_mean.col(i) += alpha * (in.force.col(i) - state.force_mean.col(i));
    const double drift = state.force_mean.col(i).norm();
    if (drift > p.bias_drift_limit)
      f.flag(FaultKind::bias_drift, ii, drift, p.bias_drift_limit, kDegraded);
  }
}

// The cuff forces' band-limited RMS (the header's interaction oscillation); the band starts from
// the first finite sample (primed), so a force present at the start is no step. Tests:
// OscillationIndexOfASineAtItsExactLimit, OscillationResetClearsTheBand.
void check_oscillation(const SafetyParams& p, const SafetyInput& in, SafetyState& state,
                       Findings& f) noexcept {
  if (!std::isfinite(p.oscillation_limit)) return;
  const double high = std::exp(-2 * M_PI * p.oscillation_low_hz * p.dt);
  const double low = 1 - std::exp(-2 * M_PI * p.oscillation_high_hz * p.dt);
  const double mean = 1 - std::exp(-p.dt / p.oscillation_window);
  const double period = 1 / p.oscillation_low_hz;
  for (Eigen::Index i = 0; i < in.force.cols(); ++i) {
    if (!in.force.col(i).allFinite()) continue;
    if (!state.primed) state.band_input.col(i) = in.force.col(i);
    state.band_high.col(i) =
        high * (state.band_high.col(i) + in.force.col(i) - state.band_input.col(i));
    state.band_input.col(i) = in.force.col(i);
    state.band_force.col(i) += low * (state.band_high.col(i) - state.band_force.col(i));
    state.band_power[i] += mean * (state.band_force.col(i).squaredNorm() - state.band_power[i]);
    if (!std::isfinite(state.band_power[i]) || !state.band_force.col(i).allFinite() ||
        !state.band_high.col(i).allFinite()) {
      // A finite but huge reading (its force check trips) overflowed the band: restart it from
      // this sample, or a NaN would switch the monitor off for good.
      state.band_high.col(i).setZero();
      state.band_force.col(i).setZero();
      state.band_power[i] = 0;
      state.band_swings.col(i).setZero();
      continue;
    }
    double swings = 0;
    for (int a = 0; a < 3; ++a) {
      const double b = state.band_force(a, i);
      const double side = b > p.oscillation_limit ? 1.0 : b < -p.oscillation_limit ? -1.0 : 0.0;
      if (side != 0 && side == -state.band_side(a, i)) {
        const bool in_a_row = in.time - state.band_swing_time(a, i) <= period;
        state.band_swings(a, i) = in_a_row ? state.band_swings(a, i) + 1 : 1;
        state.band_swing_time(a, i) = in.time;
      }
      if (side != 0) state.band_side(a, i) = side;
      if (in.time - state.band_swing_time(a, i) <= period)
        swings = std::max(swings, state.band_swings(a, i));
    }
    const double rms = std::sqrt(state.band_power[i]);
    if (rms > p.oscillation_limit && swings >= p.oscillation_swings) {
      f.flag(FaultKind::interaction_oscillation, static_cast<int>(i), rms, p.oscillation_limit,
             kSafeStop);
    }
  }
}

// The task-space reference and the emergency request. Tests: WorkspaceBoundsOnTheReference,
// EmergencyRequestZeroesTorqueUntilReset.
void check_requests(const SafetyParams& p, const SafetyInput& in, Findings& f) noexcept {
  if (in.has_reference) {
    for (int a = 0; a < 3; ++a) {
      const double x = in.x_reference[a];
      if (!(x >= p.workspace_lower[a] && x <= p.workspace_upper[a])) {
        f.flag(FaultKind::workspace, a, x,
               x < p.workspace_lower[a] ? p.workspace_lower[a] : p.workspace_upper[a], kSafeStop);
      }
    }
  }
  if (in.emergency) f.flag(FaultKind::emergency_request, -1, 1, 0, kEmergency);
}

// The controller's command and the gravity torque. Tests:
// TorqueLimitClampsAtTheExactLimitThenEscalates, NonFiniteSensorsAndCommands.
void check_command(const SafetyParams& p, const SafetyInput& in, SafetyState& state,
                   Findings& f) noexcept {
  bool clamped = false;
  for (Eigen::Index a = 0; a < in.tau_command.size(); ++a) {
    const int aa = static_cast<int>(a);
    const double tau = in.tau_command[a];
    if (!std::isfinite(tau)) {
      f.flag(FaultKind::command_non_finite, aa, tau, 0, kSafeStop);
    } else if (std::abs(tau) > p.torque_limit[a]) {
      f.flag(FaultKind::torque_limit, aa, std::abs(tau), p.torque_limit[a], kDegraded);
      clamped = true;
    }
    if (!std::isfinite(in.gravity[a]))
      f.flag(FaultKind::gravity_non_finite, aa, in.gravity[a], 0, kEmergency);
  }
  state.saturated = clamped ? state.saturated + 1 : 0;
  if (state.saturated > p.saturation_limit)
    f.flag(FaultKind::torque_limit, -1, state.saturated, p.saturation_limit, kSafeStop);
}

// Whether the patient drives joint j this cycle: the cuffs' torque on it pushes the way it moves,
// cuff_torque dq > 0 (0 or not finite: not driven), so the patient does work on it (after a
// spasm, the patient's own muscles moving the arm back). A drive running away pushes the patient
// (cuff_torque dq < 0); one that lets go drags the arm (cuff_torque dq <= 0 but for the arm's
// weight, see escalate). Test: APatientDrivenJointIsNoBrakeFailure.
bool patient_drives(const SafetyInput& in, Eigen::Index j) noexcept {
  return cuff_torque(in, j) * in.dq[j] > 0;
}

// Raises the level to what the checks ask for; a damped hold still too fast brake_time after it
// began is a brake failure. A yielding safe stop is not braking (the patient drives the motion:
// a spasm, not a failing brake), so its hold begins when the yield ends. In a safe stop that
// began yielding (the patient's push started it), nor is an actuated joint the patient drives
// (patient_drives), until a fault against the force data is seen: the stops that did not begin
// with the patient's push (where the arm's weight in the cuffs could pass for the patient's push
// on a falling joint) keep the plain check. Tests: BrakeFailureEscalatesToEmergencyStop,
// YieldEndsForGoodOnAnyFaultAgainstItsData, AYieldingSafeStopIsNoBrakeFailure,
// APatientDrivenJointIsNoBrakeFailure.
void escalate(const SafetyParams& p, const SafetyInput& in, SafetyState& state,
              Findings& f) noexcept {
  const SafetyLevel before = state.level;
  const bool was_yielding = state.yielding;
  state.level = higher(state.level, f.request);
  if (state.level >= kSafeStop && before < kSafeStop) {
    state.hold_since = state.last_time;
    // An oscillation fed through the yield would be fed back to the person who drives it.
    state.oscillation_hold = f.active & bit(FaultKind::interaction_oscillation);
    if (state.oscillation_hold) {
      state.q_hold = in.q;
      state.hold_slow.setZero();
    }
    state.yielding = p.yield_gain > 0 && (f.active & kYieldTriggers) && !state.oscillation_hold;
    state.patient_stop = state.yielding;
  }
  if (f.active & kForceDataFaults) state.patient_stop = false;
  if (state.level != kSafeStop || (f.active & kOscillationHoldEnds)) state.oscillation_hold = false;
  if (state.level != kSafeStop || (f.active & ~kYieldCompatible)) state.yielding = false;
  if (was_yielding && !state.yielding) state.hold_since = state.last_time;
  if (state.level == kSafeStop && !state.yielding &&
      state.last_time - state.hold_since > p.brake_time) {
    for (Eigen::Index j = 0; j < in.dq.size(); ++j) {
      if (std::abs(in.dq[j]) > p.velocity_limit[j]) {
        const bool actuated = std::find(p.actuated.begin(), p.actuated.end(),
                                        static_cast<int>(j)) != p.actuated.end();
        if (state.patient_stop && actuated && patient_drives(in, j)) continue;
        f.flag(FaultKind::brake_failure, static_cast<int>(j), std::abs(in.dq[j]),
               p.velocity_limit[j], kEmergency);
        state.level = kEmergency;
        break;
      }
    }
  }
}

// Running and degraded: the command clamped, blended after a switch and rate limited. Tests:
// TorqueLimitClampsAtTheExactLimitThenEscalates, TorqueRateLimitedAtTheExactStep,
// BumplessSwitchBetweenControllers, EmergencyRequestZeroesTorqueUntilReset.
void limited_command(const SafetyParams& p, const SafetyInput& in, SafetyState& state, Findings& f,
                     Eigen::VectorXd& tau_out) noexcept {
  if (in.controller_id != state.controller_id) {
    state.controller_id = in.controller_id;
    state.blend_from = state.tau_previous;
    state.blend_cycle = 0;
  }
  const int total = blend_cycles(p);
  if (state.blend_cycle < total) ++state.blend_cycle;
  const double s = total > 0 ? static_cast<double>(state.blend_cycle) / total : 1.0;
  for (Eigen::Index a = 0; a < tau_out.size(); ++a) {
    const double limit = p.torque_limit[a];
    double tau = (1 - s) * state.blend_from[a] + s * std::clamp(in.tau_command[a], -limit, limit);
    const double step = p.torque_rate_limit[a] * p.dt;
    const double change = tau - state.tau_previous[a];
    if (state.primed && std::abs(change) > step) {
      f.flag(FaultKind::torque_rate, static_cast<int>(a), std::abs(change) / p.dt,
             p.torque_rate_limit[a], kDegraded);
      tau = state.tau_previous[a] + (change > 0 ? step : -step);
    }
    tau_out[a] = std::clamp(tau, -limit, limit);
  }
  state.level = higher(state.level, f.request);
}

// Each kind on its rising edge, or when it asks for a higher level than it did, into the ring.
// Test: FaultRecordsKeepTheFirstAndTheNewest.
void record_faults(const Findings& f, double time, SafetyState& state) noexcept {
  for (int k = 0; k < kFaultKinds; ++k) {
    const bool active = f.active & (1u << k);
    if (active &&
        (!(state.previous_active & (1u << k)) || f.first[k].action > state.previous_action[k])) {
      FaultRecord record = f.first[k];
      record.cycle = state.cycle;
      record.time = time;
      state.ring[fault_slot(state.recorded, state.ring.size())] = record;
      ++state.recorded;
    }
    state.previous_action[k] =
        active ? higher(state.previous_action[k], f.first[k].action) : kRunning;
  }
  state.previous_active = f.active;
}

}  // namespace

void SafetySupervisor::update(const SafetyInput& in, SafetyState& state,
                              SafetyOutput& out) const noexcept {
  const SafetyParams& p = params_;
  Findings f;
  const SafetyLevel entered = state.level;
  ++state.cycle;
  check_timing(p, in, state, f);
  check_joints(p, in, state, f);
  check_sensors(p, in, state, f);
  check_oscillation(p, in, state, f);
  check_requests(p, in, f);
  check_command(p, in, state, f);
  escalate(p, in, state, f);
  if (state.level == kSafeStop) hold_torque(in, state, out.tau);
  if (state.level == kEmergency) {
    if (entered != kEmergency) state.emergency_since = state.last_time;
    out.tau.setZero();
  }
  if (state.level <= kDegraded) limited_command(p, in, state, f, out.tau);
  out.phases_shorted = state.level == kEmergency;
  // Engaged once the stop has lasted the delay (elapsed == delay engages).
  out.holding_brake =
      out.phases_shorted && !(state.last_time - state.emergency_since < p.holding_brake_delay);
  record_faults(f, in.time, state);
  state.tau_previous = out.tau;
  state.primed = true;
  out.level = state.level;
  out.active = f.active;
  out.yielding = state.yielding;
  out.oscillation_hold = state.oscillation_hold;
}

// Safe stop: the damped gravity hold, plus the yield's feed-through while yielding (a non-finite
// one falls back to the plain hold), or the oscillation hold. Tests:
// OscillationHoldHoldsWhereItTripped, VelocityLimitGivesTheDampedGravityHold,
// HoldTorqueIsClampedToTheLimit, YieldingSafeStopFeedsTheCuffWrenchThrough,
// YieldStopsAtTheRangeOfMotion, BrakingZoneFadesTheYieldAndDampsTowardsTheBound.
void SafetySupervisor::hold_torque(const SafetyInput& in, SafetyState& state,
                                   Eigen::VectorXd& tau) const noexcept {
  const SafetyParams& p = params_;
  if (state.yielding) state.yielding = yield_torque(in, tau);
  const double slow = 1 - std::exp(-2 * M_PI * p.oscillation_hold_corner_hz * p.dt);
  for (Eigen::Index a = 0; a < actuated(); ++a) {
    const Eigen::Index j = p.actuated[static_cast<std::size_t>(a)];
    double hold = in.gravity[a] - p.hold_damping[a] * in.dq[j];
    if (state.oscillation_hold) {
      state.hold_slow[j] += slow * (in.dq[j] - state.hold_slow[j]);
      hold = in.gravity[a] + p.oscillation_hold_stiffness[a] * (state.q_hold[j] - in.q[j]) -
             p.oscillation_hold_damping[a] * (in.dq[j] - state.hold_slow[j]) -
             p.hold_damping[a] * state.hold_slow[j];
    }
    tau[a] =
        std::clamp(hold + (state.yielding ? tau[a] : 0.0), -p.torque_limit[a], p.torque_limit[a]);
  }
  if (!tau.allFinite())
    state.level = kEmergency;  // unreachable with finite q, dq, g; kept as the last guard
}

bool SafetySupervisor::yield_torque(const SafetyInput& in, Eigen::VectorXd& tau) const noexcept {
  const SafetyParams& p = params_;
  // s(d): 1 outside the braking zone, falling linearly to 0 at the bound (0 at and beyond it).
  const auto share = [&](double distance) {
    if (distance <= 0) return 0.0;
    return distance >= p.brake_zone ? 1.0 : distance / p.brake_zone;
  };
  for (Eigen::Index a = 0; a < actuated(); ++a) {
    const Eigen::Index j = p.actuated[static_cast<std::size_t>(a)];
    const double q = in.q[j], dq = in.dq[j];
    double feed = p.yield_gain * cuff_torque(in, j);
    if (feed > 0) feed *= share(p.joint_upper[j] - q);
    if (feed < 0) feed *= share(q - p.joint_lower[j]);
    double brake = 0;
    if (dq > 0) brake = -(1 - share(p.joint_upper[j] - q)) * p.brake_damping[a] * dq;
    if (dq < 0) brake = -(1 - share(q - p.joint_lower[j])) * p.brake_damping[a] * dq;
    double rom = 0;
    if (q >= p.joint_upper[j]) rom = -p.rom_stiffness[a] * (q - p.joint_upper[j]);
    if (q <= p.joint_lower[j]) rom = -p.rom_stiffness[a] * (q - p.joint_lower[j]);
    tau[a] = feed + brake + rom;
    if (!std::isfinite(tau[a])) return false;
  }
  return true;
}

}  // namespace exoctl
