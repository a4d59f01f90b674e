#include "exoctl/sim/simulation.hpp"

#include <Eigen/Geometry>
#include <chrono>
#include <cmath>
#include <stdexcept>

#include "exoctl/params.hpp"

namespace exoctl::sim {

namespace {

using RowMatrix3 = Eigen::Matrix<double, 3, 3, Eigen::RowMajor>;

Eigen::Map<const Eigen::Vector3d> vec3(const mjtNum* p) {
  return Eigen::Map<const Eigen::Vector3d>(p);
}
Eigen::Matrix3d mat3(const mjtNum* p) { return Eigen::Map<const RowMatrix3>(p); }

Eigen::Vector3d rotation_vector(const Eigen::Matrix3d& R) {
  const Eigen::AngleAxisd aa(R);
  return aa.angle() * aa.axis();
}

double quantize(double value, double step) {
  return step > 0 ? std::round(value / step) * step : value;
}

}  // namespace

Simulation::Simulation(const mjModel* model, mjData* data, SimulationParams params)
    : m_(model),
      d_(data),
      p_(std::move(params)),
      rng_(p_.seed),
      step_(static_cast<Eigen::Index>(p_.robot_dofs.size()), p_.actuated, p_.control_period) {
  params::require(m_ != nullptr && d_ != nullptr, "model and data must be given");
  params::require_positive("control_period", p_.control_period);
  const double ratio = p_.control_period / m_->opt.timestep;
  substeps_ = static_cast<int>(std::lround(ratio));
  params::require(substeps_ >= 1 && std::abs(ratio - substeps_) < 1e-9,
                  "control_period " + params::number(p_.control_period) +
                      " s must be a whole number of timesteps of " +
                      params::number(m_->opt.timestep) + " s");
  const auto nr = static_cast<Eigen::Index>(p_.robot_dofs.size());
  params::require(nr > 0, "robot_dofs must name at least one joint");
  for (int dof : p_.robot_dofs) params::require(dof >= 0 && dof < m_->nv, "robot dof out of range");
  params::require(static_cast<int>(p_.actuated.size()) == m_->nu,
                  "actuated must list one robot joint per actuator (" + std::to_string(m_->nu) +
                      "), got " + std::to_string(p_.actuated.size()));
  if (p_.gear_ratio.size() == 0) p_.gear_ratio = Eigen::VectorXd::Ones(nr);
  if (p_.coulomb_friction.size() == 0) p_.coulomb_friction = Eigen::VectorXd::Zero(nr);
  params::require_size("gear_ratio", p_.gear_ratio, nr);
  params::require_size("coulomb_friction", p_.coulomb_friction, nr);
  for (auto* brake :
       {&p_.short_circuit_damping, &p_.holding_brake_torque, &p_.holding_brake_stiffness}) {
    if (brake->size() == 0) *brake = Eigen::VectorXd::Zero(m_->nu);
  }
  params::require_size("short_circuit_damping", p_.short_circuit_damping, m_->nu);
  params::require_size("holding_brake_torque", p_.holding_brake_torque, m_->nu);
  params::require_size("holding_brake_stiffness", p_.holding_brake_stiffness, m_->nu);
  params::require_positive("short_circuit_damping", p_.short_circuit_damping, true);
  params::require_positive("holding_brake_torque", p_.holding_brake_torque, true);
  params::require_positive("holding_brake_stiffness", p_.holding_brake_stiffness, true);
  brake_anchor_ = Eigen::VectorXd::Zero(m_->nu);
  const auto nh = static_cast<Eigen::Index>(p_.human.dofs.size());
  if (p_.human.tremor_gain.size() == 0) p_.human.tremor_gain = Eigen::VectorXd::Zero(nh);
  params::require_size("human tremor_gain", p_.human.tremor_gain, nh);
  if (p_.human.voluntary) {
    params::require(p_.human.hand_body >= 0 && p_.human.hand_body < m_->nbody,
                    "human hand_body out of range");
    params::require_positive("K_m", p_.human.K_m);
    params::require_positive("T_m", p_.human.T_m);
    params::require_positive("xi_m", p_.human.xi_m);
    params::require_nonnegative("endpoint_damping", p_.human.endpoint_damping);
    const double K = p_.human.K_m, T = p_.human.T_m, xi = p_.human.xi_m;
    // f / e = K_m / (T^2 s^2 + 2 xi T s + 1) is the impedance filter 1 / (M s^2 + B s + D).
    ImpedanceFilterParams filter{
        p_.control_period,
        Eigen::Vector3d::Constant(T * T / K),
        Eigen::Vector3d::Constant(2 * xi * T / K),
        Eigen::Vector3d::Constant(1 / K),
        {Eigen::Vector3d::Zero(), Eigen::Vector3d::Constant(INFINITY),
         Eigen::Vector3d::Constant(-INFINITY), Eigen::Vector3d::Constant(INFINITY)}};
    human_impedance_.emplace(filter);
    human_impedance_->reset(Eigen::Vector3d::Zero(), human_state_);
  }
  for (const auto& c : p_.couplings) {
    params::require(c.robot_body > 0 && c.robot_body < m_->nbody && c.human_body > 0 &&
                        c.human_body < m_->nbody,
                    "coupling bodies out of range");
  }
  for (const auto& s : p_.sensors) {
    params::require(s.force_address >= 0 && s.force_address + 3 <= m_->nsensordata,
                    "sensor address out of range");
  }
  params::require(p_.delay_samples >= 0, "delay_samples must be >= 0");
  params::require(
      p_.velocity_filter_order >= 1 && p_.velocity_filter_order <= 4,
      "velocity_filter_order must be 1..4, got " + std::to_string(p_.velocity_filter_order));
  human_torque_ = Eigen::VectorXd::Zero(nh);
  q_measured_previous_ = Eigen::VectorXd::Zero(nr);
  dq_filtered_ = Eigen::MatrixXd::Zero(nr, p_.velocity_filter_order);
  tare_.assign(p_.sensors.size(), Eigen::Matrix<double, 6, 1>::Zero());
  true_wrench_.assign(p_.sensors.size(), Eigen::Matrix<double, 6, 1>::Zero());
  coupling_wrench_.assign(p_.couplings.size(), Eigen::Matrix<double, 6, 1>::Zero());
  const auto ns = static_cast<Eigen::Index>(p_.sensors.size());
  const Measurement blank(nr, ns, m_->nu);
  delay_line_.assign(static_cast<std::size_t>(p_.delay_samples) + 1, blank);
  faulted_ = blank;
  stuck_ = blank;
  hand_jacobian_ = Eigen::Matrix<double, 3, Eigen::Dynamic>::Zero(3, m_->nv);
}

std::vector<LogLayout::Channel> Simulation::channels(const Controller& controller) const {
  return layout(controller).channels();
}

LogLayout Simulation::layout(const Controller& controller) const {
  LogLayout out;
  const int nr = static_cast<int>(p_.robot_dofs.size()), na = m_->nu,
            nh = static_cast<int>(p_.human.dofs.size());
  auto vec = [](const auto& source) {
    return [&source](double* v) { Eigen::Map<Eigen::VectorXd>(v, source.size()) = source; };
  };
  // A point of the model in base coordinates, zero where the scenario has none.
  auto point = [this](int body, const Eigen::Vector3d& offset) {
    return [this, body, &offset](double* v) {
      Eigen::Map<Eigen::Vector3d> out(v);
      out.setZero();
      if (body >= 0) out = vec3(d_->xpos + 3 * body) + mat3(d_->xmat + 9 * body) * offset;
    };
  };
  out.add("time", 1, "s", "", [this](double* v) { *v = cycle_time_; });
  out.add("q", nr, "rad", "joint", [this](double* v) {
    for (std::size_t j = 0; j < p_.robot_dofs.size(); ++j) v[j] = d_->qpos[p_.robot_dofs[j]];
  });
  out.add("dq", nr, "rad/s", "joint", [this](double* v) {
    for (std::size_t j = 0; j < p_.robot_dofs.size(); ++j) v[j] = d_->qvel[p_.robot_dofs[j]];
  });
  step_.declare_channels(out, controller);
  out.add("tau_applied", na, "N m", "actuated joint", [this](double* v) {
    for (int a = 0; a < m_->nu; ++a) v[a] = d_->actuator_force[a];
  });
  if (nh > 0) {
    out.add("human/q", nh, "rad", "human joint", [this](double* v) {
      for (std::size_t j = 0; j < p_.human.dofs.size(); ++j) v[j] = d_->qpos[p_.human.dofs[j]];
    });
  }
  for (std::size_t i = 0; i < p_.sensors.size(); ++i) {
    const std::string name =
        i < p_.sensor_names.size() ? p_.sensor_names[i] : "sensor" + std::to_string(i);
    const auto col = static_cast<Eigen::Index>(i);
    // The newest sample (before the delay line and the injected faults).
    out.add("sensors/" + name + "/wrench_measured", 6, "N, N m", "sensor", [this, col](double* v) {
      const Measurement& latest =
          delay_line_[(delay_head_ + delay_line_.size() - 1) % delay_line_.size()];
      Eigen::Map<Eigen::Vector3d> force(v), torque(v + 3);
      force = latest.force.col(col);
      torque = latest.torque.col(col);
    });
    out.add("sensors/" + name + "/wrench_true", 6, "N, N m", "sensor", vec(true_wrench_[i]));
  }
  for (std::size_t c = 0; c < p_.couplings.size(); ++c) {
    const std::string name =
        c < p_.coupling_names.size() ? p_.coupling_names[c] : "coupling" + std::to_string(c);
    out.add("couplings/" + name + "/wrench_on_robot", 6, "N, N m",
            "base (about the robot attachment point)", vec(coupling_wrench_[c]));
  }
  out.add("task/position", 3, "m", "base", [this](double* v) {
    Eigen::Map<Eigen::Vector3d> position(v);
    position.setZero();
    if (p_.task_site >= 0) position = vec3(d_->site_xpos + 3 * p_.task_site);
  });
  out.add("human/target", 3, "m", "base", [this](double* v) {
    Eigen::Map<Eigen::Vector3d> target(v);
    target.setZero();
    const Eigen::Index columns = p_.human.target.cols();
    if (columns > 0)
      target = p_.human.target.col(
          std::min<Eigen::Index>(static_cast<Eigen::Index>(control_step_), columns - 1));
  });
  out.add("human/hand_position", 3, "m", "base", point(p_.human.hand_body, p_.human.hand_point));
  out.add("human/muscle_force", 3, "N", "base", [this](double* v) {
    Eigen::Map<Eigen::Vector3d> force(v);
    force.setZero();
    if (human_impedance_) force = muscle_force_;
  });
  if (!faults_.empty()) {
    out.add("faults/injected", 1, "bit mask of FaultInjection::Kind", "",
            [this](double* v) { *v = injected_; });
  }
  return out;
}

void Simulation::set_supervisor(SafetySupervisor supervisor, pinocchio::Model robot) {
  params::require(p_.sensor_names.size() == p_.sensors.size(),
                  "every force sensor needs a name (its frame in the model)");
  step_.set_supervisor(std::move(supervisor), std::move(robot), p_.sensor_names);
}

void Simulation::set_faults(std::vector<FaultInjection> faults) {
  const auto nr = static_cast<int>(p_.robot_dofs.size()), ns = static_cast<int>(p_.sensors.size());
  const auto nh = static_cast<int>(p_.human.dofs.size());
  for (std::size_t i = 0; i < faults.size(); ++i) {
    const FaultInjection& f = faults[i];
    const std::string name = "fault " + std::to_string(i);
    params::require(std::isfinite(f.time) && f.time >= 0,
                    name + ": time must be >= 0, got " + params::number(f.time));
    params::require(!std::isnan(f.duration) && f.duration > 0,
                    name + ": duration must be > 0, got " + params::number(f.duration));
    params::require_finite(name + ": param", f.param);
    using K = FaultInjection::Kind;
    const bool sensor =
        f.kind == K::sensor_nan || f.kind == K::force_spike || f.kind == K::bias_drift;
    const bool joint = f.kind == K::encoder_nan || f.kind == K::encoder_jump;
    const int count = sensor ? ns : joint ? nr : f.kind == K::spasm ? nh : 1;
    params::require(f.index >= 0 && f.index < std::max(count, 1) &&
                        (count > 0 || !(sensor || joint || f.kind == K::spasm)),
                    name + ": index " + std::to_string(f.index) + " out of range [0, " +
                        std::to_string(count) + ")");
    if (f.kind == K::loop_overrun)
      params::require(f.param >= 0,
                      name + ": overrun must be >= 0 s, got " + params::number(f.param));
    if (f.kind == K::co_contraction)
      params::require(f.param > 0,
                      name + ": the stiffness factor must be > 0, got " + params::number(f.param));
  }
  faults_ = std::move(faults);
}

void Simulation::inject_measurement_faults(double time, const Measurement& measured) {
  using K = FaultInjection::Kind;
  faulted_ = measured;
  injected_ = 0;
  bool stuck = false;
  for (const FaultInjection& f : faults_) {
    if (!fault_active(f, time)) continue;
    injected_ |= 1u << static_cast<int>(f.kind);
    switch (f.kind) {
      case K::sensor_nan:
        faulted_.force(0, f.index) = NAN;
        break;
      case K::encoder_nan:
        faulted_.q[f.index] = NAN;
        break;
      case K::stuck_sensor:
        stuck = true;
        break;
      case K::force_spike:
        faulted_.force(2, f.index) += f.param;
        break;
      case K::encoder_jump:
        faulted_.q[f.index] += f.param;
        break;
      case K::bias_drift:
        faulted_.force(2, f.index) += f.param * (time - f.time);
        break;
      default:
        break;
    }
  }
  if (stuck) {
    faulted_ = stuck_;  // the driver repeats its last sample
  } else {
    stuck_ = faulted_;
    ++sensor_counter_;
  }
}

void Simulation::apply_substep_forces() {
  mju_zero(d_->xfrc_applied, 6 * m_->nbody);
  mju_zero(d_->qfrc_applied, m_->nv);
  for (std::size_t c = 0; c < p_.couplings.size(); ++c) {
    const Coupling& k = p_.couplings[c];
    const Eigen::Matrix3d Rr = mat3(d_->xmat + 9 * k.robot_body),
                          Rh = mat3(d_->xmat + 9 * k.human_body);
    const Eigen::Vector3d pr = vec3(d_->xpos + 3 * k.robot_body) + Rr * k.robot_point;
    const Eigen::Vector3d ph = vec3(d_->xpos + 3 * k.human_body) + Rh * k.human_point;
    mjtNum vel_r[6], vel_h[6];
    mj_objectVelocity(m_, d_, mjOBJ_BODY, k.robot_body, vel_r, 0);
    mj_objectVelocity(m_, d_, mjOBJ_BODY, k.human_body, vel_h, 0);
    const Eigen::Vector3d wr = vec3(vel_r), wh = vec3(vel_h);
    const Eigen::Vector3d vr = vec3(vel_r + 3) + wr.cross(pr - vec3(d_->xpos + 3 * k.robot_body));
    const Eigen::Vector3d vh = vec3(vel_h + 3) + wh.cross(ph - vec3(d_->xpos + 3 * k.human_body));
    const Eigen::Vector3d force = k.stiffness * (ph - pr) + k.damping * (vh - vr);
    const Eigen::Vector3d torque =
        k.rotational_stiffness *
            rotation_vector(Rh * rest_rotation_[c].transpose() * Rr.transpose()) +
        k.rotational_damping * (wh - wr);
    coupling_wrench_[c] << force, torque;
    Eigen::Map<Eigen::Matrix<double, 6, 1>> on_robot(d_->xfrc_applied + 6 * k.robot_body);
    Eigen::Map<Eigen::Matrix<double, 6, 1>> on_human(d_->xfrc_applied + 6 * k.human_body);
    on_robot.head<3>() += force;
    on_robot.tail<3>() += torque + (pr - vec3(d_->xipos + 3 * k.robot_body)).cross(force);
    on_human.head<3>() -= force;
    on_human.tail<3>() -= torque + (ph - vec3(d_->xipos + 3 * k.human_body)).cross(force);
  }
  for (std::size_t j = 0; j < p_.human.dofs.size(); ++j) {
    d_->qfrc_applied[p_.human.dofs[j]] += human_torque_[static_cast<Eigen::Index>(j)];
  }
  for (std::size_t j = 0; j < p_.robot_dofs.size(); ++j) {
    const int dof = p_.robot_dofs[j];
    d_->qfrc_applied[dof] -= p_.coulomb_friction[static_cast<Eigen::Index>(j)] *
                             std::tanh(d_->qvel[dof] / p_.coulomb_velocity);
  }
  apply_drive_brakes();
}

// The emergency stop as the drives do it (SimulationParams::short_circuit_damping,
// holding_brake_*).
void Simulation::apply_drive_brakes() {
  if (!holding_brake_) brake_anchored_ = false;
  for (Eigen::Index a = 0; a < m_->nu; ++a) {
    const int dof =
        p_.robot_dofs[static_cast<std::size_t>(p_.actuated[static_cast<std::size_t>(a)])];
    if (phases_shorted_) d_->qfrc_applied[dof] -= p_.short_circuit_damping[a] * d_->qvel[dof];
    if (!holding_brake_) continue;
    if (!brake_anchored_) brake_anchor_[a] = d_->qpos[dof];
    const double stiffness = p_.holding_brake_stiffness[a], slip = p_.holding_brake_torque[a];
    double tau = -stiffness * (d_->qpos[dof] - brake_anchor_[a]);
    if (std::abs(tau) > slip) {  // slipping: the anchor follows, the brake gives its slip torque
      tau = std::copysign(slip, tau);
      brake_anchor_[a] = d_->qpos[dof] + tau / stiffness;
    }
    d_->qfrc_applied[dof] += tau;
  }
  if (holding_brake_) brake_anchored_ = true;
}

void Simulation::sample(double time) {
  Measurement& slot = delay_line_[delay_head_];
  slot.time = time;
  const auto nr = static_cast<Eigen::Index>(p_.robot_dofs.size());
  const double alpha = p_.velocity_cutoff_hz > 0
                           ? 1 - std::exp(-2 * M_PI * p_.velocity_cutoff_hz * p_.control_period)
                           : 1.0;
  for (Eigen::Index j = 0; j < nr; ++j) {
    const int dof = p_.robot_dofs[static_cast<std::size_t>(j)];
    const double step =
        p_.counts_per_revolution > 0 ? 2 * M_PI / (p_.counts_per_revolution * p_.gear_ratio[j]) : 0;
    const double q = quantize(d_->qpos[dof], step);
    const double raw_velocity = started_ ? (q - q_measured_previous_[j]) / p_.control_period : 0.0;
    q_measured_previous_[j] = q;
    double velocity = raw_velocity;
    for (Eigen::Index k = 0; k < dq_filtered_.cols(); ++k) {
      dq_filtered_(j, k) += alpha * (velocity - dq_filtered_(j, k));
      velocity = dq_filtered_(j, k);
    }
    slot.q[j] = q;
    slot.dq[j] = velocity;
  }
  for (int a = 0; a < m_->nu; ++a) slot.tau_applied[a] = started_ ? d_->actuator_force[a] : 0.0;
  for (std::size_t i = 0; i < p_.sensors.size(); ++i) {
    const ForceSensorModel& s = p_.sensors[i];
    Eigen::Matrix<double, 6, 1> wrench = Eigen::Matrix<double, 6, 1>::Zero();
    // MuJoCo reports the force of the parent (robot link) on the child (cuff): negate it.
    for (int a = 0; a < 3; ++a) wrench[a] = -d_->sensordata[s.force_address + a];
    if (s.torque_address >= 0) {
      for (int a = 0; a < 3; ++a) wrench[3 + a] = -d_->sensordata[s.torque_address + a];
    }
    true_wrench_[i] = wrench;
    const int axes = s.torque_address >= 0 ? 6 : 3;
    for (int a = 0; a < axes; ++a) {
      double v = wrench[a] + s.bias[a] + s.noise_std[a] * normal_(rng_);
      const double fs = s.full_scale[a];
      if (s.adc_bits > 0) v = quantize(v, fs / std::ldexp(1.0, s.adc_bits - 1));
      wrench[a] = std::min(std::max(v, -fs), fs);
    }
    if (!started_ && s.tare) tare_[i] = wrench;
    wrench -= tare_[i];
    slot.force.col(static_cast<Eigen::Index>(i)) = wrench.head<3>();
    slot.torque.col(static_cast<Eigen::Index>(i)) = wrench.tail<3>();
  }
  delay_head_ = (delay_head_ + 1) % delay_line_.size();
  if (!started_) {
    for (auto& m : delay_line_) m = slot;  // the line starts full of the first sample
  }
}

void Simulation::update_human(std::size_t step) {
  const auto nh = static_cast<Eigen::Index>(p_.human.dofs.size());
  human_torque_.setZero();
  if (p_.human.voluntary && p_.human.target.cols() > 0) {
    const HumanModel& h = p_.human;
    const Eigen::Index column =
        std::min<Eigen::Index>(static_cast<Eigen::Index>(step), h.target.cols() - 1);
    const Eigen::Matrix3d R = mat3(d_->xmat + 9 * h.hand_body);
    const Eigen::Vector3d hand = vec3(d_->xpos + 3 * h.hand_body) + R * h.hand_point;
    const Eigen::Vector3d error = h.target.col(column) - hand;
    human_impedance_->update(error, human_state_, human_force_);
    mj_jac(m_, d_, hand_jacobian_.data(), nullptr, hand.data(), h.hand_body);
    const Eigen::Vector3d target_rate =
        column > 0
            ? Eigen::Vector3d((h.target.col(column) - h.target.col(column - 1)) / p_.control_period)
            : Eigen::Vector3d::Zero();
    hand_velocity_.setZero();
    for (Eigen::Index j = 0; j < m_->nv; ++j) hand_velocity_ += hand_jacobian_.col(j) * d_->qvel[j];
    // K_m scales f / e = K_m / (T^2 s^2 + 2 xi T s + 1) as a whole: a co-contraction scales the
    // filter's force.
    double stiffening = 1;
    for (const FaultInjection& f : faults_) {
      if (f.kind == FaultInjection::Kind::co_contraction && fault_active(f, cycle_time_))
        stiffening *= f.param;
    }
    muscle_force_ =
        stiffening * human_force_.x_desired + h.endpoint_damping * (target_rate - hand_velocity_);
    for (Eigen::Index j = 0; j < nh; ++j) {
      human_torque_[j] = hand_jacobian_.col(h.dofs[static_cast<std::size_t>(j)]).dot(muscle_force_);
    }
  }
  if (p_.human.tremor_amplitude > 0) {
    const double dt = p_.control_period;
    // Ornstein-Uhlenbeck wander with a 1 s correlation time, kept in [-1, 1].
    tremor_wander_ += -tremor_wander_ * dt + std::sqrt(2 * dt) * normal_(rng_);
    tremor_wander_ = std::min(1.0, std::max(-1.0, tremor_wander_));
    tremor_phase_ +=
        2 * M_PI * (p_.human.tremor_hz + p_.human.tremor_wander_hz * tremor_wander_) * dt;
    human_torque_ += p_.human.tremor_amplitude * std::sin(tremor_phase_) * p_.human.tremor_gain;
  }
}

RunResult Simulation::run(Controller& controller, std::size_t steps) {
  step_.check(controller);
  RunResult result;
  const LogLayout layout = this->layout(controller);
  log_ = Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>::Zero(
      static_cast<Eigen::Index>(steps), layout.width());
  const Eigen::Index na = m_->nu;
  if (!started_) {
    mj_forward(m_, d_);
    rest_rotation_.clear();
    for (const auto& k : p_.couplings) {
      rest_rotation_.push_back(mat3(d_->xmat + 9 * k.robot_body).transpose() *
                               mat3(d_->xmat + 9 * k.human_body));
    }
    sample(d_->time);
    started_ = true;
    controller.reset(delay_line_[delay_head_]);
    sampled_ = true;
  }
  const auto start = std::chrono::steady_clock::now();
  for (std::size_t k = 0; k < steps; ++k) {
    cycle_time_ = d_->time;
    if (!sampled_) sample(cycle_time_);
    sampled_ = false;
    inject_measurement_faults(cycle_time_, delay_line_[delay_head_]);  // oldest = delay_samples ago
    const Measurement& measurement = faulted_;
    update_human(control_step_);  // the step since the start: runs continue one another
    bool command_lost = false;
    double overrun = 0, saturation = 0;
    for (const FaultInjection& f : faults_) {
      if (!fault_active(f, cycle_time_)) continue;
      using K = FaultInjection::Kind;
      if (f.kind == K::spasm) human_torque_[f.index] += f.param;
      if (f.kind == K::command_loss) command_lost = true;
      if (f.kind == K::loop_overrun) overrun += f.param;
      if (f.kind == K::actuator_saturation) saturation = f.param;
      injected_ |= 1u << static_cast<int>(f.kind);
    }
    if (!command_lost)
      step_.command(controller, measurement);  // a lost command: the bus repeats the last one
    if (saturation != 0) {
      Eigen::VectorXd& tau_controller = step_.tau_controller();
      for (Eigen::Index a = 0; a < na; ++a) {
        const double range = std::max(std::abs(m_->actuator_ctrlrange[2 * a]),
                                      std::abs(m_->actuator_ctrlrange[2 * a + 1]));
        const double limit = m_->actuator_ctrllimited[a] ? range
                             : step_.supervisor() ? step_.supervisor()->params().torque_limit[a]
                                                  : 1.0;
        tau_controller[a] = saturation * limit * (tau_controller[a] < 0 ? -1.0 : 1.0);
      }
    }
    // An overrun: the physics runs on with the previous command before this one arrives.
    for (long s = 0, extra = std::lround(overrun / m_->opt.timestep); s < extra; ++s) {
      mj_step1(m_, d_);
      apply_substep_forces();
      mj_step2(m_, d_);
    }
    const Eigen::VectorXd& tau = step_.supervise(measurement, d_->time, sensor_counter_);
    if (const SafetyOutput* safety = step_.safety_output()) {
      phases_shorted_ = safety->phases_shorted;
      holding_brake_ = safety->holding_brake;
    }
    for (Eigen::Index a = 0; a < na; ++a) d_->ctrl[a] = tau[a];
    layout.write(log_.row(static_cast<Eigen::Index>(k)).data());

    for (int s = 0; s < substeps_; ++s) {
      mj_step1(m_, d_);
      apply_substep_forces();
      mj_step2(m_, d_);
    }
    result.steps = k + 1;
    ++control_step_;
    bool finite = true;
    double fastest = 0;
    for (int i = 0; i < m_->nv; ++i) {
      finite = finite && std::isfinite(d_->qvel[i]) && std::isfinite(d_->qpos[i]);
      fastest = std::max(fastest, std::abs(d_->qvel[i]));
    }
    if (!finite || fastest > p_.divergence_velocity) {
      result.diverged = true;
      result.reason = !finite ? "non-finite state"
                              : "joint speed " + params::number(fastest) + " rad/s above " +
                                    params::number(p_.divergence_velocity) + " rad/s";
      break;
    }
  }
  result.wall_seconds =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  result.time = d_->time;
  log_.conservativeResize(static_cast<Eigen::Index>(result.steps), Eigen::NoChange);
  return result;
}

double Simulation::raw_step_rate(const mjModel* model, const mjData* data, std::size_t steps) {
  mjData* copy = mj_copyData(nullptr, model, data);
  const auto start = std::chrono::steady_clock::now();
  for (std::size_t k = 0; k < steps; ++k) mj_step(model, copy);
  const double seconds =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  mj_deleteData(copy);
  return static_cast<double>(steps) / seconds;
}

}  // namespace exoctl::sim
