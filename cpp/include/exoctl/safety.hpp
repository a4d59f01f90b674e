#pragma once
// Safety supervisor: the last component between any controller and the actuators.
//
//   level   running -> degraded -> safe stop -> emergency stop      (only ever rises; latched
//                                                                    until reset())
//   tau_out = tau_cmd, limited             running, degraded  (clamped to +-tau_max, rate limited
//                                                               to +-rate_max dt per cycle,
//                                                               blended after a switch)
//   tau_out = clamp(g(q) - D dq, +-tau_max) safe stop           (damped hold with gravity
//                                                               compensation: the patient can move
//                                                               the arm, it does not fall)
//   tau_out = clamp(g(q) - D dq + k sum_i J_i^T w_i + tau_rom, +-tau_max)
//                                           yielding safe stop  (tripped by interaction force or
//                                                               torque alone: the robot moves with
//                                                               the patient, see below)
//   tau_out = 0                             emergency stop      (when even the hold can not be
//                                                               computed or does not brake)
// An emergency stop is what a drive does on its safe-torque-off input, not a limp arm: the output
// asks for the motor phases shorted (the back-EMF then brakes every joint with a damping torque
// that needs no sensor and no power) from the first emergency cycle, and for the holding brakes
// once the stop has lasted holding_brake_delay (the brakes take that long to engage). The drive
// and the plant model apply both (exoctl/sim/simulation.hpp); tau_out is then 0.
//
// Every check trips when its value exceeds its limit (value == limit passes); a sensor reading
// at its full scale counts as saturated. What each fault does:
//   degraded   torque above its limit (clamped), torque rate above its limit (rate limited), one
//              loop overrun, force-sensor bias drift
//   safe stop  interaction oscillation, joint velocity, joint out of the patient's range of motion,
//   encoder reading outside
//              the robot's range or jumping more than a physical bound in one cycle, interaction
//              force or torque per cuff sensor, force sensor non-finite, saturated or jumping more
//              than a physical bound in one cycle (a spike, never a force to yield to), stale
//              sensor data, command loss, non-finite command, task-space reference outside the
//              workspace, time stamp not increasing, more than overrun_limit consecutive overruns,
//              more than saturation_limit consecutive saturated cycles
//   emergency  non-finite joint data or gravity torque (no hold possible), emergency request,
//              safe stop still above the velocity limit brake_time after its damped hold began
//              (not while it yields: then the patient drives the motion; the hold begins at the
//              yield's end; nor, in a safe stop that began yielding, on an actuated joint the
//              patient drives: the cuffs' torque on it pushes the way it moves, (J^T w)_j dq_j > 0,
//              until a fault against the force data is seen)
// Yielding safe stop (yield_gain k > 0): when the cycle that enters safe stop finds only
// interaction_force / interaction_torque faults, the hold also feeds the measured cuff wrenches
// w_i = [F_i; T_i] (sensor frame, about its origin) through to the joints, tau = k J_i^T w_i with
// J_i the sensor frame's Jacobian in its own axes: the actuators push the way the patient pushes,
// which takes force off the cuffs (k = 1 doubles what the patient's force alone would move).
// Braking zone (brake_zone z > 0 rad): the yield reaches a bound slowly. Per actuated joint,
// with d_f the distance left to the bound the feed-through pushes towards and d_v the distance
// left to the bound the joint moves towards (dq > 0: joint_upper - q, dq < 0: q - joint_lower),
// s(d) = clamp(d / z, 0, 1):
//   tau_yield = s(d_f) k sum_i J_i^T w_i  -  (1 - s(d_v)) B dq  +  tau_rom          B =
//   brake_damping
// Why: the feed-through does positive work on the arm's motion (power k tau_cuff dq), so with
// k > 1 the robot pushes the arm along and it arrives at the bound fast. Fading the feed-through
// linearly to 0 over the zone stops that work before the bound, and the damping, 0 at the zone's
// entry and B at the bound, takes kinetic energy out over the zone (power (1 - s) B dq^2) rather
// than in the impact at the bound. Both terms are continuous in q (no torque step entering the
// zone or at the bound); the damping acts only on motion towards the bound, never on the patient
// moving back into range. Outside the zones s = 1: the plain yield. z = 0: the feed-through is
// cut at the bound exactly, and B damps only motion beyond it.
// At a patient range-of-motion bound the yield stops: on a joint at or beyond joint_lower /
// joint_upper the feed-through may only push back inside (s = 0 above), and a one-sided spring
// tau_rom = -rom_stiffness (q - bound) holds the joint at the bound. Yielding trusts the force
// data, so any fault other than interaction force or torque, range of motion, or the
// controller's command (torque limit or rate, command loss or non-finite, workspace) ends it for
// good, as does a non-finite feed-through: the plain damped hold takes over until reset().
// Freshness: the driver increments sensor_counter with each new sample and the controller
// increments command_counter with each new command; a counter that does not move for more than
// stale_cycles (command_timeout_cycles) updates is a stale sensor (lost command). The measured
// period is the difference of consecutive time stamps.
// Bumpless switching: when controller_id changes (another controller or gain set) or after
// reset(), the output blends linearly from the last output to the new command over switch_time.
// Interaction oscillation (oscillation_limit finite): a gain set beyond the coupled loop's
// stability boundary with this person (exoctl design stability) shows as a growing oscillation of
// the cuff forces at the loop's critical frequency, 2-3 Hz for the EXO-UL7 scenarios. Per sensor,
// its force vector passes a band (first-order high-pass at oscillation_low_hz removes the
// voluntary reach, below 1 Hz; first-order low-pass at oscillation_high_hz removes sensor noise),
//   h_k = a (h_{k-1} + F_k - F_{k-1}),   a = exp(-2 pi f_low dt)
//   b_k = b_{k-1} + c (h_k - b_{k-1}),   c = 1 - exp(-2 pi f_high dt)
//   P_k = P_{k-1} + m (|b_k|^2 - P_{k-1}),   m = 1 - exp(-dt / oscillation_window)
// and sqrt(P_k), the band force's RMS over the window (band-limited energy, as Dimeas and
// Aspragathos' index reads the force's spectrum above the voluntary band), trips the limit when
// the band force also swings: some axis of it went from above +limit to below -limit (or back)
// oscillation_swings times in a row, each within 1 / f_low (the band's longest period) of the
// one before, the last within 1 / f_low of now. A step or a push (a start's sag, a spasm) gives
// a band response of one sign: energy, no swings. The trip is a safe stop with a hold of its
// own (the oscillation hold, logged as its own state):
//   tau_out = clamp(g(q) + K_o (q_hold - q) - D_o (dq - v_s) - D v_s, +-tau_max)
//   v_s,k = v_s,k-1 + e (dq_k - v_s,k-1),   e = 1 - exp(-2 pi f_o dt),   v_s = 0 at the trip
// with q_hold the joints at the trip and D the plain damped hold's hold_damping. Above the corner
// f_o (oscillation_hold_corner_hz, below the band) the damping is D_o, below it D: the impedance
// (D_o s + D w_o) / (s + w_o), w_o = 2 pi f_o, has a positive real part at every frequency
// (passive). It damps the oscillation's band, lets a slow reach through at D times its speed
// instead of D_o times it, and holds against a gravity-model error as the plain damped hold
// does. f_o = 0: v_s stays 0, D_o damps all of dq.
// Why not the plain damped hold: the person who drives the oscillation is a lagged spring (exoctl
// design stability), not a passive impedance, and a hold of a few N m s/rad lets that person
// drive the arm's mass unstable by itself (BENCHMARKS.md, issue 29). Heavier damping (D_o) keeps
// the hold passive and lets the person move against it; a stiffness (K_o) holds the arm where it
// tripped, against a person who keeps reaching. Any fault against the joint readings it holds by
// (encoder range or jump, non-finite) ends the hold for good: the plain damped hold takes over.
// A tremor (4-6 Hz, in the band) stays below the limit by its size: the limit sits between
// a tremor's cuff force and the interaction force limit, so that a growing oscillation is caught on
// its way to the latter. Faults are recorded, on their rising edge, into a ring preallocated in the
// state. update() is noexcept and allocation-free.

#include <Eigen/Core>
#include <array>
#include <cmath>
#include <cstdint>
#include <vector>

namespace exoctl {

enum class SafetyLevel : std::uint8_t {
  running = 0,
  degraded = 1,
  safe_stop = 2,
  emergency_stop = 3
};

enum class FaultKind : std::uint8_t {
  torque_limit,        ///< index: actuated joint; value: |tau_cmd|, N m
  torque_rate,         ///< index: actuated joint; value: |dtau|/dt, N m/s
  velocity_limit,      ///< index: joint; value: |dq|, rad/s
  joint_range,         ///< index: joint; value: q, rad (patient range of motion)
  encoder_range,       ///< index: joint; value: q, rad (outside the robot's own range)
  encoder_jump,        ///< index: joint; value: |q - q_previous|, rad
  force_jump,          ///< index: sensor; value: |F - F_previous|, N
  interaction_force,   ///< index: sensor; value: |F|, N
  interaction_torque,  ///< index: sensor; value: |T|, N m
  sensor_saturated,    ///< index: 6 sensor + axis; value: |reading|
  sensor_non_finite,   ///< index: sensor (force/torque)
  joint_non_finite,    ///< index: joint (q or dq)
  sensor_stale,        ///< value: cycles without a new sample
  command_loss,        ///< value: cycles without a new command
  command_non_finite,  ///< index: actuated joint
  gravity_non_finite,  ///< index: actuated joint
  bias_drift,          ///< index: sensor; value: |low-passed F|, N
  workspace,           ///< index: axis (x, y, z); value: reference, m
  timestamp,           ///< value: measured period, s (not finite or <= 0)
  loop_overrun,        ///< value: measured period, s
  brake_failure,       ///< index: joint; value: |dq| after brake_time, rad/s
  emergency_request,
  interaction_oscillation,  ///< index: sensor; value: RMS of its force in the band (see above), N
  count_
};
constexpr int kFaultKinds = static_cast<int>(FaultKind::count_);

/// Name of a fault kind ("torque_limit", ...) and of a level ("running", ...).
const char* fault_name(FaultKind kind) noexcept;
const char* level_name(SafetyLevel level) noexcept;

struct SafetyParams {
  double dt = 0;                             ///< control period, s, > 0 (the loop's)
  std::vector<int> actuated;                 ///< joint index of each torque (empty: all joints)
  Eigen::VectorXd torque_limit;              ///< per actuated joint, > 0, N m
  Eigen::VectorXd torque_rate_limit;         ///< per actuated joint, > 0 (inf none), N m/s
  Eigen::VectorXd velocity_limit;            ///< per joint, > 0 (inf none), rad/s
  Eigen::VectorXd joint_lower, joint_upper;  ///< the patient's range of motion per joint, rad
  Eigen::VectorXd robot_lower;       ///< the robot's range per joint (contains the patient's), rad
  Eigen::VectorXd robot_upper;       ///< its upper ends, rad
  double encoder_jump = 0.05;        ///< largest physical change of q in one cycle, rad
  double force_jump = INFINITY;      ///< largest physical change of a cuff force in one cycle, N
  Eigen::VectorXd force_limit;       ///< per cuff sensor, |F| > 0, N
  Eigen::VectorXd moment_limit;      ///< per cuff sensor, |T| > 0 (inf none), N m
  Eigen::MatrixXd full_scale;        ///< 6 x sensors, reading saturated at |value| >= full scale
  double bias_drift_limit = 10.0;    ///< N, on the force low-passed over bias_time_constant
  double bias_time_constant = 10.0;  ///< s
  double oscillation_limit = INFINITY;  ///< N, RMS cuff force in the oscillation band (inf: off)
  double oscillation_low_hz = 1.5;      ///< the band's high-pass corner, Hz
  double oscillation_high_hz = 8.0;     ///< the band's low-pass corner, Hz (> low)
  double oscillation_window = 0.25;     ///< s, time constant of the band force's mean square
  int oscillation_swings = 2;           ///< swings across +-oscillation_limit needed, >= 1
  Eigen::VectorXd oscillation_hold_stiffness;  ///< K_o per actuated joint, >= 0 (empty: 0), N m/rad
  Eigen::VectorXd oscillation_hold_damping;  ///< D_o per actuated joint, >= 0 (empty: hold_damping)
  double oscillation_hold_corner_hz = 0;     ///< f_o, in [0, oscillation_low_hz), Hz (see above)
  Eigen::Vector3d workspace_lower = Eigen::Vector3d::Constant(-1.0);  ///< task-space references, m
  Eigen::Vector3d workspace_upper = Eigen::Vector3d::Constant(1.0);
  int stale_cycles = 0;            ///< updates without a new sample tolerated
  int command_timeout_cycles = 0;  ///< updates without a new command tolerated
  double overrun_tolerance = 0.5;  ///< a period above dt (1 + tolerance) is an overrun
  int overrun_limit = 2;           ///< consecutive overruns tolerated in degraded
  int saturation_limit = 5;        ///< consecutive cycles of clamped torque tolerated
  Eigen::VectorXd hold_damping;    ///< D per actuated joint, >= 0, N m s/rad
  double yield_gain = 0;           ///< k of the yielding safe stop, >= 0 (0: never yields)
  Eigen::VectorXd rom_stiffness;   ///< per actuated joint, >= 0, N m/rad: the yield's bound
  double brake_zone = 0;          ///< z, rad before each patient bound where the yield brakes, >= 0
  Eigen::VectorXd brake_damping;  ///< B per actuated joint, >= 0, N m s/rad (see the header)
  double brake_time = 0.2;        ///< s of damped hold before the velocity must be in limit
  double switch_time = 0.05;      ///< s, bumpless blend after a switch or reset
  double holding_brake_delay = 0.05;  ///< s from the emergency stop to the holding brakes, >= 0
  int fault_capacity = 64;            ///< records kept: the first half of it, the newest the rest
};

struct FaultRecord {
  std::uint64_t cycle = 0;  ///< update() count, from 1
  double time = 0;          ///< time stamp of that update, s
  FaultKind kind = FaultKind::count_;
  int index = -1;  ///< joint, sensor or axis (see FaultKind)
  double value = 0, limit = 0;
  SafetyLevel action = SafetyLevel::running;  ///< level the fault asks for
};

class SafetySupervisor;

/// The caller fills these preallocated buffers in place each cycle.
struct SafetyInput {
  explicit SafetyInput(const SafetySupervisor& supervisor);
  double time = 0;                    ///< time stamp of this cycle, s
  std::uint64_t sensor_counter = 0;   ///< incremented by the driver per new sample
  std::uint64_t command_counter = 0;  ///< incremented by the controller per new command
  Eigen::VectorXd q, dq;              ///< joints, rad, rad/s
  Eigen::Matrix3Xd force, moment;     ///< per sensor, sensor frame, N, N m
  Eigen::VectorXd tau_command;        ///< controller output per actuated joint, N m
  Eigen::VectorXd gravity;            ///< g(q) per actuated joint, N m (e.g. Dynamics::gravity)
  /// 6 sensors x joints: rows 6i..6i+5 are J_i, the Jacobian of sensor i's frame origin in the
  /// sensor frame's own axes ([v; w] = J_i dq, pinocchio's LOCAL), so that J_i^T [F_i; T_i] is
  /// the joint torque of sensor i's wrench. Read by the yielding safe stop and the brake-failure
  /// check (who drives a joint).
  Eigen::MatrixXd sensor_jacobian;
  bool has_reference = false;                             ///< x_reference is given this cycle
  Eigen::Vector3d x_reference = Eigen::Vector3d::Zero();  ///< task-space reference, base, m
  int controller_id = 0;                                  ///< controller / gain set in charge
  bool emergency = false;                                 ///< an external emergency stop request
};

struct SafetyOutput {
  explicit SafetyOutput(const SafetySupervisor& supervisor);
  Eigen::VectorXd tau;  ///< to the actuators, N m
  SafetyLevel level = SafetyLevel::running;
  std::uint32_t active = 0;       ///< bit k: FaultKind k seen this cycle
  bool yielding = false;          ///< the safe stop yields (see the header)
  bool oscillation_hold = false;  ///< the safe stop holds against an interaction oscillation
  bool phases_shorted = false;    ///< emergency stop: drives off, motor phases shorted
  bool holding_brake = false;     ///< emergency stop for holding_brake_delay: brakes engaged
};

struct SafetyState {
  explicit SafetyState(const SafetySupervisor& supervisor);
  SafetyLevel level = SafetyLevel::running;
  std::uint64_t cycle = 0;
  double last_time = 0;  ///< last valid time stamp, s
  std::uint64_t last_sensor_counter = 0, last_command_counter = 0;
  int stale = 0, command_age = 0, overruns = 0, saturated = 0;
  double hold_since = 0;  ///< time stamp the damped hold began (safe stop, or the yield's end), s
  double emergency_since = 0;     ///< time stamp of entering emergency stop, s
  bool yielding = false;          ///< in the yielding safe stop
  bool patient_stop = false;      ///< the safe stop began yielding, no force-data fault since
  bool oscillation_hold = false;  ///< in the oscillation hold (see the header)
  Eigen::VectorXd q_hold;         ///< joints when the oscillation hold began, rad
  Eigen::VectorXd hold_slow;      ///< v_s: the oscillation hold's low-passed dq, rad/s
  Eigen::VectorXd q_previous;     ///< last finite q
  Eigen::VectorXd tau_previous;   ///< last output
  Eigen::VectorXd blend_from;     ///< output held at the last switch
  int blend_cycle;                ///< updates since the last switch (capped)
  int controller_id = 0;
  bool primed = false;               ///< a previous update exists (timing, jumps, rates)
  Eigen::Matrix3Xd force_mean;       ///< low-passed force per sensor, N
  Eigen::Matrix3Xd force_previous;   ///< last finite force per sensor, N
  Eigen::Matrix3Xd band_input;       ///< last finite force the oscillation band saw, N
  Eigen::Matrix3Xd band_high;        ///< its high-passed force, N
  Eigen::Matrix3Xd band_force;       ///< the band force (high-passed, then low-passed), N
  Eigen::VectorXd band_power;        ///< mean square of |band force| per sensor, N^2
  Eigen::Matrix3Xd band_side;        ///< per axis: +1 above +limit last, -1 below -limit, 0 neither
  Eigen::Matrix3Xd band_swings;      ///< per axis: consecutive swings from one side to the other
  Eigen::Matrix3Xd band_swing_time;  ///< per axis: time stamp of the last swing, s
  std::uint32_t previous_active = 0;
  std::array<SafetyLevel, kFaultKinds> previous_action;  ///< per kind, while it stays active
  std::vector<FaultRecord> ring;                         ///< capacity fault_capacity
  std::uint64_t recorded = 0;                            ///< faults recorded in total
  /// Record i, oldest first, of the min(recorded, capacity) kept (the first capacity / 2
  /// recorded, then the newest).
  const FaultRecord& fault(std::size_t i) const;
  std::size_t faults() const;
};

class SafetySupervisor {
 public:
  /// Validates every limit (sizes, signs, patient range inside the robot's); throws
  /// std::invalid_argument naming the field and the numbers.
  explicit SafetySupervisor(SafetyParams params);

  void update(const SafetyInput& input, SafetyState& state, SafetyOutput& output) const noexcept;
  /// Unlatches: back to running, counters cleared, the output blending from the last one.
  void reset(SafetyState& state) const noexcept;

  Eigen::Index joints() const { return params_.velocity_limit.size(); }
  Eigen::Index actuated() const { return params_.torque_limit.size(); }
  Eigen::Index sensors() const { return params_.force_limit.size(); }
  const SafetyParams& params() const { return params_; }

 private:
  /// s(d_f) k sum_i J_i^T w_i - (1 - s(d_v)) B dq + tau_rom per actuated joint into tau (see the
  /// header); false when it is not finite.
  bool yield_torque(const SafetyInput& input, Eigen::VectorXd& tau) const noexcept;
  /// The safe stop's torque (damped gravity hold, plus the yield while yielding) into tau.
  void hold_torque(const SafetyInput& input, SafetyState& state,
                   Eigen::VectorXd& tau) const noexcept;
  SafetyParams params_;
};

}  // namespace exoctl
