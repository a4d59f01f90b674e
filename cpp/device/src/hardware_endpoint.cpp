#include "exoctl/device/hardware_endpoint.hpp"

#include <algorithm>
#include <cmath>

#include "exoctl/params.hpp"

namespace exoctl::device {

using canopen::DriveServer;
using canopen::PowerState;

const char* hardware_fault_name(HardwareFault::Kind kind) noexcept {
  switch (kind) {
    case HardwareFault::Kind::drive_fault:
      return "drive_fault";
    case HardwareFault::Kind::heartbeat_loss:
      return "heartbeat_loss";
    case HardwareFault::Kind::netft_stream_stop:
      return "netft_stream_stop";
    case HardwareFault::Kind::netft_status:
      return "netft_status";
    case HardwareFault::Kind::netft_saturation:
      return "netft_saturation";
  }
  return "unknown";
}

bool LossyCanBus::send(const CanFrame& frame) noexcept {
  const bool sdo = frame.id >= canopen::kSdoTx && frame.id < canopen::kSdoTx + 0x80;
  if (armed_ && !sdo && (silent_ || (loss_ > 0 && uniform_(rng_) < loss_))) {
    ++dropped_;
    const std::uint32_t function = frame.id & 0x780;
    if (function == canopen::kTpdo1 || function == canopen::kTpdo2) {
      ++tpdos_dropped_in_answer_;
      if (recorded_.size() < kMaxRecorded) recorded_.push_back({period_, frame.id});
    }
    return true;
  }
  return inner_.send(frame);
}

HardwareEndpoint::HardwareEndpoint(UdpCanBus& bus, std::vector<netft::NetFtBox*> boxes,
                                   HardwareEndpointParams p)
    : udp_(bus), bus_(bus, p.loss, p.seed), boxes_(std::move(boxes)), p_(std::move(p)) {
  params::require(p_.period > 0, "the SYNC period must be > 0 s");
  params::require(p_.loss >= 0 && p_.loss <= 1, "the frame loss must be a probability");
  params::require(p_.drop_at < 0 || p_.drop_duration > 0, "a bus silence needs a duration > 0");
  params::require(boxes_.size() == p_.sensors.size(), "one Net F/T box per sensor is needed");
  int actuators = 0;
  for (const auto& d : p_.drives) actuators += d.config.actuator >= 0;
  params::require(p_.hold_damping.size() == actuators, "one hold damping per actuator is needed");
  fault_done_.assign(p_.faults.size(), 0);
  server_ = std::make_unique<DriveServer>(bus_, p_.drives, p_.period);
  udp_.follow_next_sender();
}

void HardwareEndpoint::reset(const Measurement&) {}

void HardwareEndpoint::serve_boxes() {
  const double t = static_cast<double>(counters_.periods) * p_.period;
  for (std::size_t s = 0; s < boxes_.size(); ++s)
    if (boxes_[s]->poll() && measurement_ != nullptr) send_record(s, t);
}

void HardwareEndpoint::send_record(std::size_t s, double t) {
  const int index = static_cast<int>(s);
  const bool mute = fault_active(HardwareFault::Kind::netft_stream_stop, index, t);
  const std::uint32_t status =
      fault_active(HardwareFault::Kind::netft_status, index, t) ? 0x80000000u : 0u;
  const bool saturate = fault_active(HardwareFault::Kind::netft_saturation, index, t);
  const auto column = static_cast<Eigen::Index>(p_.sensors[s].sensor);
  boxes_[s]->send(measurement_->force.col(column), measurement_->torque.col(column), status,
                  saturate, mute);
}

void HardwareEndpoint::take_sync(double t) {
  // A period's SYNC: the boxes' records first, then the drives' TPDOs (DriveServer), all from
  // this thread, so on the loopback they arrive in that order: once a master has every TPDO of
  // the SYNC, the period's records are in too (the runner's sensor links read without waiting).
  // A box streams whether or not the drives are enabled (exoctl device check leaves them
  // disabled); before the plant starts its record is the first measurement's.
  for (std::size_t s = 0; s < boxes_.size(); ++s) send_record(s, t);
  bus_.begin_answer(counters_.periods, p_.drop_at >= 0 && t >= p_.drop_at - 1e-9 &&
                                           t < p_.drop_at + p_.drop_duration - 1e-9);
  CanFrame sync;
  sync.id = canopen::kSync;
  server_->take(sync);
  if (bus_.tpdos_dropped_in_answer() > 0) {
    CanFrame report;
    report.id = canopen::kLockstepLoss;
    report.len = 1;
    report.data[0] =
        static_cast<std::uint8_t>(std::min<std::uint32_t>(bus_.tpdos_dropped_in_answer(), 255));
    udp_.send(report);
  }
}

bool HardwareEndpoint::until_sync(const timespec* deadline) {
  for (;;) {
    CanFrame f;
    while (bus_.receive(f)) {
      if (f.id == canopen::kSync) return true;
      server_->take(f);
    }
    serve_boxes();
    if (watched_ != nullptr && watched_->load(std::memory_order_relaxed)) return false;
    // Woken at least every 10 ms: the boxes' requests and a stop are seen.
    timespec wake = add_ns(monotonic_now(), 10000000);
    if (deadline != nullptr && after(wake, *deadline)) wake = *deadline;
    if (!bus_.wait_readable(wake) && deadline != nullptr && !after(*deadline, monotonic_now()))
      return false;
  }
}

bool HardwareEndpoint::fault_active(HardwareFault::Kind kind, int index, double t) const noexcept {
  for (const HardwareFault& f : p_.faults) {
    if (f.kind == kind && f.index == index && t >= f.time - 1e-9 && t < f.time + f.duration - 1e-9)
      return true;
  }
  return false;
}

void HardwareEndpoint::apply_faults(double t) {
  // The drives' faults act at the SYNC that follows (DriveServer), which is this period's.
  for (std::size_t i = 0; i < p_.faults.size(); ++i) {
    const HardwareFault& f = p_.faults[i];
    if (fault_done_[i] || t < f.time - 1e-9) continue;
    if (f.kind != HardwareFault::Kind::drive_fault && f.kind != HardwareFault::Kind::heartbeat_loss)
      continue;
    fault_done_[i] = 1;
    for (std::size_t d = 0; d < server_->size(); ++d) {
      if (server_->config(d).node != f.index) continue;
      if (f.kind == HardwareFault::Kind::drive_fault)
        server_->fault(d);
      else
        server_->mute_heartbeat(d);
    }
  }
}

void HardwareEndpoint::compute(const Measurement& m, Eigen::Ref<Eigen::VectorXd> tau) noexcept {
  tau.setZero();
  if (counters_.master_gone) return;
  const std::size_t drives = server_->size();
  measurement_ = &m;
  for (std::size_t i = 0; i < drives; ++i) {
    const canopen::DriveConfig& c = server_->config(i);
    server_->set_state(i, m.q[c.joint_index], m.dq[c.joint_index],
                       c.actuator >= 0 ? m.tau_applied[c.actuator] : 0.0);
  }
  const double t = static_cast<double>(counters_.periods) * p_.period;
  // The SYNC of this period: before the plant starts, every SYNC is the bring-up's.
  for (;;) {
    if (started_) apply_faults(t);
    if (!sync_pending_ && !until_sync(nullptr)) {
      counters_.master_gone = true;
      return;
    }
    sync_pending_ = false;
    take_sync(t);
    ++counters_.syncs;
    if (started_) break;
    if (all_enabled_) {
      // The SYNC after every drive reported Operation Enabled: the plant's period 0. It was
      // answered already, so it is served again from the start of the count (heartbeats timed
      // from period 0) only for the faults; its TPDOs carried this measurement.
      started_ = true;
      bus_.arm();
      break;
    }
    bool enabled = true;
    for (std::size_t i = 0; i < drives; ++i)
      enabled = enabled && server_->power_state(i) == PowerState::operation_enabled;
    all_enabled_ = enabled;
    if (enabled) server_->restart_sync_count();
  }
  // The period's RPDOs: every operational drive's, or the next SYNC, or the master is gone.
  const timespec give_up = add_ns(monotonic_now(), static_cast<std::int64_t>(p_.give_up * 1e9));
  auto all_in = [&] {
    for (std::size_t i = 0; i < drives; ++i)
      if (server_->operational(i) && !server_->rpdo_since_sync(i)) return false;
    return true;
  };
  while (!all_in()) {
    CanFrame f;
    bool got = false;
    while (!sync_pending_ && bus_.receive(f)) {
      got = true;
      if (f.id == canopen::kSync)
        sync_pending_ = true;  // the next period's: served by the next compute()
      else
        server_->take(f);
    }
    if (sync_pending_) break;
    if (!got && !bus_.wait_readable(give_up)) {
      counters_.master_gone = true;
      break;
    }
  }
  if (sync_pending_) {
    for (std::size_t i = 0; i < drives; ++i)
      counters_.rpdos_missed += server_->operational(i) && !server_->rpdo_since_sync(i);
  }
  enabled_ = 0;
  rpdos_ = 0;
  for (std::size_t i = 0; i < drives; ++i) {
    const canopen::DriveConfig& c = server_->config(i);
    const PowerState state = server_->power_state(i);
    enabled_ += state == PowerState::operation_enabled;
    rpdos_ += server_->rpdo_since_sync(i);
    if (c.actuator < 0) continue;
    if (state == PowerState::operation_enabled && c.mode == canopen::kModeCst) {
      tau[c.actuator] = server_->target_torque(i);
    } else if (state == PowerState::quick_stop_active) {
      tau[c.actuator] = -p_.hold_damping[c.actuator] * m.dq[c.joint_index];
    }
  }
  ++counters_.periods;
  counters_.frames_dropped = bus_.dropped();
  counters_.records_sent = 0;
  for (const netft::NetFtBox* box : boxes_) counters_.records_sent += box->records_sent();
}

void HardwareEndpoint::declare_channels(LogLayout& layout, const std::string&) const {
  auto scalar = [](const double& source) { return [&source](double* v) { *v = source; }; };
  layout.add("device/enabled", 1, "drives in Operation Enabled", "", scalar(enabled_));
  layout.add("device/rpdos", 1, "drives whose RPDO came for the period", "", scalar(rpdos_));
}

}  // namespace exoctl::device
