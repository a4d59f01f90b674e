#pragma once
// Human-in-the-loop plant on MuJoCo and the closed loop that drives a controller of the core.
//
// Physics (every sub-step, after mj_step1 so positions and velocities are current):
//   couplings  F = K (p_h - p_r) + B (v_h - v_r),  tau = K_r log(R_h R_0^T R_r^T) + B_r (w_h - w_r)
//              on the robot's cuff body at p_r, the opposite on the human at p_h (zero-length
//              spring-dampers between the cuff and the arm segment; R_0 the rest rotation)
//   human      J_hand^T f_m, voluntary: f_m = K_m / (T_m^2 s^2 + 2 xi_m T_m s + 1) (r - x_hand)
//                the human impedance of seed 000 Fig. 4, + B_e (rdot - xdot_hand), the arm's
//                intrinsic endpoint viscosity (updated at the control period)
//              + tremor: A sin(phase), d(phase)/dt = 2 pi (f_0 + f_w w(t)), w an OU process in [-1,
//              1] The passive joint stiffness and damping are MuJoCo's own (joint
//              stiffness/damping, damping integrated implicitly).
//   robot      ctrl = tau_cmd (MuJoCo clamps at ctrlrange); Coulomb friction -tau_c tanh(dq / v_c);
//              viscous friction B_0 (seed 003 Eq. 3) and rotor inertia are the MJCF joint damping
//              and armature.
// Sensing (sample-and-hold at the control period, optional delay of whole samples):
//   F/T sensors  the wrench the cuff side exerts on the robot link, in the sensor frame
//                (-MuJoCo force/torque sensor data), + bias + Gaussian noise, ADC quantization of
//                full scale / 2^(bits-1), clamped at full scale; optional tare at reset
//   encoders     q quantized to 2 pi / (counts per revolution x gear ratio); dq a first-order
//                low-pass of the backward difference of the quantized q
// Control: each period one SupervisedStep of the core (step.hpp: measurement -> controller ->
// optional SafetySupervisor with its inputs from the robot's own model -> ctrl), the same step a
// device runner calls; faults injected at given times into what the controller and
// the supervisor see (sensor NaN, stuck sensor, force spike, encoder glitch, bias drift), into the
// command (saturation, command loss), into the loop timing (overrun: the physics runs on with the
// old command) and into the human (a spasm: a joint torque burst against the robot).
// Divergence: a non-finite state or |dq| above a bound stops the run and reports the time.
// All randomness comes from one seeded std::mt19937_64: a seed gives a bit-identical run.

#include <mujoco/mujoco.h>

#include <Eigen/Core>
#include <cmath>
#include <cstdint>
#include <optional>
#include <random>
#include <string>
#include <vector>

#include "exoctl/admittance.hpp"
#include "exoctl/dynamics.hpp"
#include "exoctl/kinematics.hpp"
#include "exoctl/log_layout.hpp"
#include "exoctl/safety.hpp"
#include "exoctl/step.hpp"

namespace exoctl::sim {

struct Coupling {
  int robot_body = -1, human_body = -1;
  Eigen::Vector3d robot_point = Eigen::Vector3d::Zero();    ///< in the robot body's frame, m
  Eigen::Vector3d human_point = Eigen::Vector3d::Zero();    ///< in the human body's frame, m
  double stiffness = 0, damping = 0;                        ///< N/m, N s/m
  double rotational_stiffness = 0, rotational_damping = 0;  ///< N m/rad, N m s/rad
};

struct ForceSensorModel {
  int force_address = -1;   ///< index of Fx in sensordata
  int torque_address = -1;  ///< index of Tx, -1 for a 3-axis sensor
  Eigen::Matrix<double, 6, 1> full_scale = Eigen::Matrix<double, 6, 1>::Constant(1e9);
  Eigen::Matrix<double, 6, 1> noise_std = Eigen::Matrix<double, 6, 1>::Zero();
  Eigen::Matrix<double, 6, 1> bias = Eigen::Matrix<double, 6, 1>::Zero();
  int adc_bits = 0;   ///< 0: no quantization
  bool tare = false;  ///< subtract the reading taken at reset
};

struct HumanModel {
  std::vector<int> dofs;  ///< human dof indices in qvel (= qpos: hinge joints)
  bool voluntary = false;
  int hand_body = -1;
  Eigen::Vector3d hand_point = Eigen::Vector3d::Zero();
  // Set by the caller; exoctl.params declares their defaults (one source).
  double K_m = 0, T_m = 0, xi_m = 0;  ///< N/m, s, -
  double endpoint_damping = 0;        ///< B_e, N s/m
  Eigen::Matrix3Xd target;            ///< intended hand position per control step, 3 x steps, m
  double tremor_hz = 0, tremor_amplitude = 0, tremor_wander_hz = 0;  ///< Hz, N m, Hz
  Eigen::VectorXd tremor_gain;  ///< per human dof, multiplies the tremor torque
};

struct SimulationParams {
  double control_period = 0;    ///< s, > 0; the model's timestep must divide it
  std::vector<int> robot_dofs;  ///< measured robot joints (qpos = dof indices)
  std::vector<int> actuated;    ///< positions in robot_dofs driven by ctrl[0..], in order
  std::vector<Coupling> couplings;
  std::vector<ForceSensorModel> sensors;
  double counts_per_revolution = 0;  ///< 0: no quantization
  Eigen::VectorXd gear_ratio;        ///< per robot joint
  double velocity_cutoff_hz = 0;     ///< 0: raw backward difference
  int velocity_filter_order = 1;     ///< identical first-order stages in cascade, 1..4
  Eigen::VectorXd coulomb_friction;  ///< per robot joint, N m
  // The drives in an emergency stop (SafetyOutput::phases_shorted, holding_brake), per actuator;
  // empty: none. Shorted phases damp the joint (back-EMF, -b dq); an engaged holding brake is a
  // torsional spring about where it engaged up to its slip torque, then slips (the anchor follows).
  Eigen::VectorXd short_circuit_damping;    ///< b, N m s/rad, >= 0
  Eigen::VectorXd holding_brake_torque;     ///< slip torque, N m, >= 0
  Eigen::VectorXd holding_brake_stiffness;  ///< N m/rad, >= 0
  double coulomb_velocity = 0.01;           ///< rad/s of the tanh smoothing
  HumanModel human;
  int delay_samples = 0;
  std::uint64_t seed = 0;
  double divergence_velocity = 100;                       ///< rad/s
  int task_site = -1;                                     ///< logged end-effector site
  std::vector<std::string> sensor_names, coupling_names;  ///< for the log's channel names
};

/// A fault injected while time is in [time, time + duration).
struct FaultInjection {
  enum class Kind {
    sensor_nan,           ///< force sensor `index` reads NaN
    encoder_nan,          ///< joint `index` reads NaN
    stuck_sensor,         ///< the sample in effect at `time` is delivered again, counter frozen
    force_spike,          ///< `param` N added to Fz of sensor `index`
    encoder_jump,         ///< `param` rad added to joint `index`
    bias_drift,           ///< Fz of sensor `index` drifts by `param` N/s
    actuator_saturation,  ///< command driven to `param` x the actuator's ctrl range, same sign
    command_loss,         ///< the controller stops answering: the last command is repeated
    loop_overrun,         ///< each cycle takes `param` s longer, with the previous command applied
    spasm,                ///< `param` N m on human dof `index` (position in HumanModel::dofs)
    co_contraction,       ///< the voluntary person's K_m times `param` (> 0): the arm stiffens
  };
  Kind kind = Kind::sensor_nan;
  double time = 0, duration = INFINITY;  ///< s
  double param = 0;
  int index = 0;
};

struct RunResult {
  std::size_t steps = 0;  ///< control steps completed
  bool diverged = false;
  double time = 0;  ///< simulated time at the end, s
  double wall_seconds = 0;
  std::string reason;
};

class Simulation {
 public:
  /// model and data stay owned by the caller and must outlive the Simulation.
  Simulation(const mjModel* model, mjData* data, SimulationParams params);

  /// Runs `steps` control periods from the current state; one log row per step.
  RunResult run(Controller& controller, std::size_t steps);

  /// The log's channels for runs of `controller`: the step's (SupervisedStep::declare_channels)
  /// and the plant's.
  std::vector<LogLayout::Channel> channels(const Controller& controller) const;
  /// steps x width, row-major, one row per control step of the last run.
  const Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>& log() const {
    return log_;
  }
  int substeps() const { return substeps_; }

  /// Puts `supervisor` between the controller and the actuators; `robot` is the robot's model
  /// (joints in robot_dofs order, a frame per sensor named as in sensor_names) for the hold's
  /// g(q) and the yield's sensor Jacobians. Adds the supervisor/* log channels.
  void set_supervisor(SafetySupervisor supervisor, pinocchio::Model robot);
  /// Faults for the next runs (times are simulated times); adds the faults/injected channel.
  void set_faults(std::vector<FaultInjection> faults);
  /// The supervisor's state (its fault ring), nullptr without a supervisor.
  const SafetyState* safety_state() const { return step_.safety_state(); }

  /// mj_step calls per second of wall time for `steps` plain steps of the same model (a copy of
  /// the current state, so the simulation itself is not advanced).
  static double raw_step_rate(const mjModel* model, const mjData* data, std::size_t steps);

 private:
  void apply_substep_forces();
  void sample(double time);
  void update_human(std::size_t step);
  /// Every channel, declared once with its writer (the step's and the plant's).
  LogLayout layout(const Controller& controller) const;
  bool fault_active(const FaultInjection& f, double time) const {
    return time >= f.time - 1e-12 && time < f.time + f.duration - 1e-12;
  }
  void inject_measurement_faults(double time, const Measurement& measured);
  void apply_drive_brakes();

  const mjModel* m_;
  mjData* d_;
  SimulationParams p_;
  int substeps_;
  std::mt19937_64 rng_;
  std::normal_distribution<double> normal_{0.0, 1.0};
  std::vector<Eigen::Matrix3d> rest_rotation_;  // R_r^T R_h at the start, per coupling
  Eigen::VectorXd human_torque_;                // held between control steps
  std::size_t control_step_ = 0;                // control steps since the start, over all runs
  Eigen::VectorXd q_measured_previous_;
  Eigen::MatrixXd dq_filtered_;  // (robot joints, filter stages)
  std::vector<Eigen::Matrix<double, 6, 1>> tare_;
  std::vector<Measurement> delay_line_;
  std::size_t delay_head_ = 0;
  bool started_ = false;
  double tremor_phase_ = 0, tremor_wander_ = 0;
  std::optional<ImpedanceFilter> human_impedance_;
  ImpedanceFilterState human_state_{3};
  ReferenceOutput human_force_{3};
  Eigen::Matrix<double, 3, Eigen::Dynamic, Eigen::RowMajor> hand_jacobian_;  // MuJoCo's layout
  bool sampled_ = false;  // the current state was sampled already (at start)
  Eigen::Vector3d hand_velocity_ = Eigen::Vector3d::Zero(), muscle_force_ = Eigen::Vector3d::Zero();
  Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor> log_;
  // Per-row scratch: true sensor wrenches (robot side), coupling forces on the robot.
  std::vector<Eigen::Matrix<double, 6, 1>> true_wrench_;
  std::vector<Eigen::Matrix<double, 6, 1>> coupling_wrench_;
  // Control and fault injection.
  SupervisedStep step_;
  double cycle_time_ = 0;  // time stamp of the current cycle, s (logged)
  std::vector<FaultInjection> faults_;
  Measurement faulted_, stuck_;  // what the controller sees; the frozen sample
  bool stuck_taken_ = false;
  std::uint64_t sensor_counter_ = 0;
  std::uint32_t injected_ = 0;  // bit k: FaultInjection::Kind k active this step
  // The drives' emergency stop, from the supervisor's last output (apply_substep_forces).
  bool phases_shorted_ = false, holding_brake_ = false, brake_anchored_ = false;
  Eigen::VectorXd brake_anchor_;  // per actuator, rad: where each brake holds
};

}  // namespace exoctl::sim
