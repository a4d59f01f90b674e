#include "exoctl/device/canopen.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <limits>

#include "byte_order.hpp"
#include "exoctl/params.hpp"

namespace exoctl::device::canopen {

namespace {

constexpr double kTwoPi = 6.283185307179586;

std::string hex(std::uint32_t value, int digits) {
  char text[16];
  std::snprintf(text, sizeof text, "0x%0*X", digits, value);
  return text;
}

std::string object(std::uint16_t index, std::uint8_t sub) {
  char text[16];
  std::snprintf(text, sizeof text, "0x%04X:%02X", index, sub);
  return text;
}

std::string node_name(int node) { return "node " + std::to_string(node); }

CanFrame sdo_request(std::uint8_t command, std::uint16_t index, std::uint8_t sub) noexcept {
  CanFrame f;
  f.len = 8;
  f.data[0] = command;
  put_le(f.data + 1, index, 2);
  f.data[3] = sub;
  return f;
}

timespec after_s(double s) noexcept {
  return add_ns(monotonic_now(), static_cast<std::int64_t>(s * 1e9));
}

}  // namespace

PowerState decode_statusword(std::uint16_t sw) noexcept {
  switch (sw & 0x4F) {
    case 0x00:
      return PowerState::not_ready;
    case 0x40:
      return PowerState::switch_on_disabled;
    case 0x08:
      return PowerState::fault;
    case 0x0F:
      return PowerState::fault_reaction_active;
    default:
      break;
  }
  switch (sw & 0x6F) {
    case 0x21:
      return PowerState::ready_to_switch_on;
    case 0x23:
      return PowerState::switched_on;
    case 0x27:
      return PowerState::operation_enabled;
    case 0x07:
      return PowerState::quick_stop_active;
    default:
      return PowerState::unknown;
  }
}

const char* power_state_name(PowerState state) noexcept {
  switch (state) {
    case PowerState::not_ready:
      return "not ready to switch on";
    case PowerState::switch_on_disabled:
      return "switch on disabled";
    case PowerState::ready_to_switch_on:
      return "ready to switch on";
    case PowerState::switched_on:
      return "switched on";
    case PowerState::operation_enabled:
      return "operation enabled";
    case PowerState::quick_stop_active:
      return "quick stop active";
    case PowerState::fault_reaction_active:
      return "fault reaction active";
    case PowerState::fault:
      return "fault";
    case PowerState::unknown:
      break;
  }
  return "no CiA 402 state";
}

const char* sdo_abort_name(std::uint32_t code) noexcept {
  switch (code) {
    case 0x05030000:
      return "toggle bit not alternated";
    case 0x05040000:
      return "SDO protocol timed out";
    case 0x05040001:
      return "command specifier not valid or unknown";
    case 0x05040005:
      return "out of memory";
    case 0x06010000:
      return "unsupported access to an object";
    case 0x06010001:
      return "attempt to read a write-only object";
    case 0x06010002:
      return "attempt to write a read-only object";
    case 0x06020000:
      return "object does not exist in the object dictionary";
    case 0x06040041:
      return "object cannot be mapped to the PDO";
    case 0x06040042:
      return "the mapped objects would exceed the PDO length";
    case 0x06040043:
      return "general parameter incompatibility";
    case 0x06040047:
      return "general internal incompatibility in the device";
    case 0x06060000:
      return "access failed due to a hardware error";
    case 0x06070010:
      return "data type does not match, length of service parameter does not match";
    case 0x06070012:
      return "data type does not match, length of service parameter too high";
    case 0x06070013:
      return "data type does not match, length of service parameter too low";
    case 0x06090011:
      return "sub-index does not exist";
    case 0x06090030:
      return "invalid value for parameter";
    case 0x06090031:
      return "value of parameter written too high";
    case 0x06090032:
      return "value of parameter written too low";
    case 0x06090036:
      return "maximum value is less than minimum value";
    case 0x060A0023:
      return "resource not available: SDO connection";
    case 0x08000000:
      return "general error";
    case 0x08000020:
      return "data cannot be transferred or stored to the application";
    case 0x08000021:
      return "data cannot be transferred or stored because of local control";
    case 0x08000022:
      return "data cannot be transferred or stored because of the present device state";
    case 0x08000023:
      return "no object dictionary is present";
    case 0x08000024:
      return "no data available";
    default:
      return "unknown abort code";
  }
}

const char* bus_event_name(BusEventKind kind) noexcept {
  switch (kind) {
    case BusEventKind::drive_fault:
      return "drive-fault";
    case BusEventKind::emcy:
      return "emcy";
    case BusEventKind::heartbeat_timeout:
      return "heartbeat-timeout";
    case BusEventKind::left_operation:
      return "left-operation-enabled";
    case BusEventKind::missed_tpdo:
      return "missed-tpdo";
    case BusEventKind::late_tpdo:
      return "late-tpdo";
  }
  return "unknown";
}

// ------------------------------------------------------------------------------ refusals

std::string device_type_refusal(const DriveConfig& d, std::uint32_t type) {
  if (d.device_type != 0 ? type == d.device_type : (type & 0xFFFF) == 402) return "";
  return "0x1000 device type is " + hex(type, 8) + ", the file says " +
         (d.device_type != 0 ? hex(d.device_type, 8) : "a CiA 402 drive (0x....0192)");
}

std::string identity_refusal(const DriveConfig& d, std::uint32_t vendor, std::uint32_t product) {
  if (d.vendor_id != 0 && vendor != d.vendor_id)
    return "0x1018:01 vendor id is " + hex(vendor, 8) + ", the file says " + hex(d.vendor_id, 8);
  if (d.product_code != 0 && product != d.product_code) {
    return "0x1018:02 product code is " + hex(product, 8) + ", the file says " +
           hex(d.product_code, 8);
  }
  return "";
}

std::string rated_torque_refusal(const DriveConfig& d, std::uint32_t rated) {
  const auto rated_file = static_cast<std::uint32_t>(std::lround(d.rated_torque * 1000));
  if (rated == rated_file) return "";
  return "0x6076 motor rated torque is " + std::to_string(rated) + " mN m, the file says " +
         std::to_string(rated_file) + " mN m";
}

std::string modes_refusal(const DriveConfig& d, std::uint32_t modes) {
  const std::uint32_t bit = d.mode == kModeCst ? 1u << 9 : 1u << 7;
  if (modes & bit) return "";
  return "0x6502 supported drive modes " + hex(modes, 8) + " lacks " +
         (d.mode == kModeCst ? "cst (10, bit 9)" : "csp (8, bit 7)");
}

// ------------------------------------------------------------------------------------ units

DriveUnits::DriveUnits(const DriveConfig& d)
    : rad_per_increment(d.direction * kTwoPi / (d.counts_per_rev * d.gear_ratio)),
      nm_per_per_mille(d.direction * d.gear_ratio * d.rated_torque / 1000.0),
      zero(d.zero_offset),
      torque_limit(d.torque_limit),
      position_min(d.position_min),
      position_max(d.position_max) {}

double DriveUnits::position(std::int32_t increments) const noexcept {
  return zero + rad_per_increment * increments;
}

double DriveUnits::velocity(std::int32_t increments_s) const noexcept {
  return rad_per_increment * increments_s;
}

double DriveUnits::torque(std::int16_t per_mille) const noexcept {
  return nm_per_per_mille * per_mille;
}

std::int16_t DriveUnits::torque_target(double tau) const noexcept {
  // NaN (a controller's failure) commands no torque.
  const double limited = std::isfinite(tau) ? std::clamp(tau, -torque_limit, torque_limit) : 0.0;
  const double per_mille = std::round(limited / nm_per_per_mille);
  return static_cast<std::int16_t>(std::clamp(per_mille, -32768.0, 32767.0));
}

std::int32_t DriveUnits::position_target(double q) const noexcept {
  const double limited = std::isfinite(q) ? std::clamp(q, position_min, position_max) : zero;
  const double increments = std::round((limited - zero) / rad_per_increment);
  return static_cast<std::int32_t>(std::clamp(increments, -2147483648.0, 2147483647.0));
}

std::uint16_t DriveUnits::max_torque_per_mille() const noexcept {
  const double per_mille = std::floor(torque_limit / std::abs(nm_per_per_mille));
  return static_cast<std::uint16_t>(std::clamp(per_mille, 0.0, 65535.0));
}

// -------------------------------------------------------------------------------------- SDO

SdoClient::SdoClient(CanBus& bus, double timeout_s, std::function<void(const CanFrame&)> other)
    : bus_(bus), timeout_s_(timeout_s), other_(std::move(other)) {}

CanFrame SdoClient::exchange(int node, const CanFrame& request, std::uint16_t index,
                             std::uint8_t sub, const char* what) {
  CanFrame out = request;
  out.id = kSdoRx + static_cast<std::uint32_t>(node);
  bus_.send(out);
  const timespec deadline = after_s(timeout_s_);
  for (;;) {
    CanFrame f;
    while (bus_.receive(f)) {
      if (f.id != kSdoTx + static_cast<std::uint32_t>(node) || f.len < 1) {
        if (other_) other_(f);
        continue;
      }
      if (f.data[0] == 0x80) {
        const std::uint32_t code = get_le(f.data + 4, 4);
        throw SdoError(node_name(node) + ": SDO " + what + " of " + object(index, sub) +
                           " aborted: " + hex(code, 8) + " " + sdo_abort_name(code),
                       code);
      }
      return f;
    }
    if (!bus_.wait_readable(deadline)) {
      throw SdoError(node_name(node) + ": no SDO answer to the " + what + " of " +
                         object(index, sub) + " within " + params::number(timeout_s_) +
                         " s (is the drive on the bus?)",
                     0);
    }
  }
}

std::vector<std::uint8_t> SdoClient::upload(int node, std::uint16_t index, std::uint8_t sub) {
  auto protocol = [&](const std::string& why) {
    return SdoError(node_name(node) + ": SDO upload of " + object(index, sub) + ": " + why, 0);
  };
  const CanFrame reply = exchange(node, sdo_request(0x40, index, sub), index, sub, "upload");
  const std::uint8_t command = reply.data[0];
  if ((command & 0xE0) != 0x40 || get_le(reply.data + 1, 2) != index || reply.data[3] != sub)
    throw protocol("unexpected answer " + hex(command, 2));
  if (command & 0x02) {  // expedited: the data in the answer
    const std::size_t n = (command & 0x01) ? 4 - ((command >> 2) & 0x03) : 4;
    return {reply.data + 4, reply.data + 4 + n};
  }
  const bool sized = command & 0x01;
  const std::uint32_t size = sized ? get_le(reply.data + 4, 4) : 0;
  std::vector<std::uint8_t> out;
  for (std::uint8_t toggle = 0;; toggle ^= 1) {
    CanFrame request;
    request.len = 8;
    request.data[0] = static_cast<std::uint8_t>(0x60 | toggle << 4);
    const CanFrame segment = exchange(node, request, index, sub, "upload");
    const std::uint8_t c = segment.data[0];
    if ((c & 0xE0) != 0x00) throw protocol("unexpected segment " + hex(c, 2));
    if (((c >> 4) & 1) != toggle) throw protocol("toggle bit not alternated");
    const std::size_t n = 7 - ((c >> 1) & 0x07);
    out.insert(out.end(), segment.data + 1, segment.data + 1 + n);
    if (c & 0x01) break;
    if (out.size() > (1u << 20)) throw protocol("more than 1 MiB");
  }
  if (sized && out.size() != size)
    throw protocol(std::to_string(out.size()) + " bytes, announced " + std::to_string(size));
  return out;
}

void SdoClient::download(int node, std::uint16_t index, std::uint8_t sub, const std::uint8_t* data,
                         std::size_t size) {
  auto protocol = [&](const std::string& why) {
    return SdoError(node_name(node) + ": SDO download of " + object(index, sub) + ": " + why, 0);
  };
  if (size >= 1 && size <= 4) {  // expedited, size indicated
    CanFrame request = sdo_request(static_cast<std::uint8_t>(0x23 | (4 - size) << 2), index, sub);
    std::memcpy(request.data + 4, data, size);
    const CanFrame reply = exchange(node, request, index, sub, "download");
    if (reply.data[0] != 0x60) throw protocol("unexpected answer " + hex(reply.data[0], 2));
    return;
  }
  CanFrame initiate = sdo_request(0x21, index, sub);
  put_le(initiate.data + 4, static_cast<std::uint32_t>(size), 4);
  const CanFrame reply = exchange(node, initiate, index, sub, "download");
  if (reply.data[0] != 0x60) throw protocol("unexpected answer " + hex(reply.data[0], 2));
  std::size_t sent = 0;
  for (std::uint8_t toggle = 0; sent < size || size == 0; toggle ^= 1) {
    const std::size_t n = std::min<std::size_t>(7, size - sent);
    const bool last = sent + n == size;
    CanFrame segment;
    segment.len = 8;
    segment.data[0] = static_cast<std::uint8_t>(toggle << 4 | (7 - n) << 1 | (last ? 1 : 0));
    std::memcpy(segment.data + 1, data + sent, n);
    const CanFrame answer = exchange(node, segment, index, sub, "download");
    if (answer.data[0] != (0x20 | toggle << 4)) throw protocol("unexpected segment answer");
    sent += n;
    if (last) break;
  }
}

std::uint32_t SdoClient::upload_u32(int node, std::uint16_t index, std::uint8_t sub) {
  const std::vector<std::uint8_t> bytes = upload(node, index, sub);
  if (bytes.empty() || bytes.size() > 4) {
    throw SdoError(node_name(node) + ": " + object(index, sub) + " has " +
                       std::to_string(bytes.size()) + " bytes, expected 1 to 4",
                   0);
  }
  return get_le(bytes.data(), bytes.size());
}

void SdoClient::download_u32(int node, std::uint16_t index, std::uint8_t sub, std::uint32_t value,
                             std::size_t bytes) {
  std::uint8_t data[4];
  put_le(data, value, 4);
  download(node, index, sub, data, bytes);
}

// ------------------------------------------------------------------------------------- link

CanopenLink::CanopenLink(std::unique_ptr<CanBus> bus, const BusConfig& bus_config,
                         std::vector<DriveConfig> drives, const Shape& shape)
    : bus_(std::move(bus)),
      config_(bus_config),
      drives_(std::move(drives)),
      shape_(shape),
      sdo_(*bus_, bus_config.sdo_timeout, [this](const CanFrame& f) { dispatch(f); }),
      monitor_(bus_config.tolerance_cycles),
      readings_(drives_.size()),
      tpdo_in_(drives_.size(), 0),
      nmt_state_(drives_.size(), 0xFF),
      heartbeat_cycle_(drives_.size(), 0),
      heartbeat_timeout_cycles_(drives_.size(), 0),
      booted_(drives_.size(), 0),
      reported_(drives_.size(), 0),
      controlword_(drives_.size(), 0),
      position_target_(drives_.size(), 0.0),
      events_(kMaxEvents) {
  params::require(!drives_.empty(), "the bus needs at least one drive");
  params::require(config_.sync_period > 0, "the SYNC period must be > 0 s");
  params::require(config_.sdo_timeout > 0, "the SDO timeout must be > 0 s");
  params::require(config_.tpdo_window > 0 && config_.tpdo_window < 1,
                  "the TPDO window must be in (0, 1) of the period");
  drive_of_node_.fill(-1);
  for (std::size_t i = 0; i < drives_.size(); ++i) {
    const DriveConfig& d = drives_[i];
    const std::string who = "drive '" + d.joint + "' (node " + std::to_string(d.node) + ")";
    params::require(d.node >= 1 && d.node <= 127, who + ": the node id must be in [1, 127]");
    params::require(drive_of_node_[static_cast<std::size_t>(d.node)] < 0,
                    who + ": another drive has this node id");
    params::require(d.mode == kModeCst || d.mode == kModeCsp, who + ": mode must be 10 or 8");
    params::require(d.joint_index >= 0 && d.joint_index < shape_.joints,
                    who + ": its joint index is outside the robot's joints");
    params::require(d.actuator < shape_.actuators, who + ": its actuator is outside the robot's");
    params::require(d.mode == kModeCst || d.actuator < 0,
                    who + ": mode csp on an actuated joint (the controllers command torque: cst)");
    params::require(d.gear_ratio > 0 && d.counts_per_rev > 0 && d.rated_torque > 0,
                    who + ": gear ratio, counts per revolution and rated torque must be > 0");
    params::require(d.direction == 1 || d.direction == -1, who + ": direction must be 1 or -1");
    params::require(d.heartbeat_timeout > d.heartbeat_period && d.heartbeat_period > 0,
                    who + ": the heartbeat timeout must exceed its period (> 0)");
    drive_of_node_[static_cast<std::size_t>(d.node)] = static_cast<int>(i);
    units_.emplace_back(d);
    heartbeat_timeout_cycles_[i] =
        static_cast<std::uint64_t>(std::ceil(d.heartbeat_timeout / config_.sync_period - 1e-9));
  }
}

void CanopenLink::record(int node, BusEventKind kind, std::uint32_t code) noexcept {
  if (event_count_ == kMaxEvents) {
    ++bus_counters_.events_dropped;
    return;
  }
  events_[event_count_++] = {cycle_, node, kind, code};
}

std::vector<BusEvent> CanopenLink::events() const {
  return {events_.begin(), events_.begin() + static_cast<long>(event_count_)};
}

void CanopenLink::nmt(std::uint8_t command, int node) noexcept {
  CanFrame f;
  f.id = kNmt;
  f.len = 2;
  f.data[0] = command;
  f.data[1] = static_cast<std::uint8_t>(node);
  bus_->send(f);
}

void CanopenLink::dispatch(const CanFrame& f) noexcept {
  if (f.id == kLockstepLoss) {  // not a bus frame: the device sim's (canopen.hpp)
    loss_reported_ = loss_reported_ || (config_.lockstep && collecting_);
    return;
  }
  ++bus_counters_.frames_received;
  const std::uint32_t function = f.id & 0x780, node = f.id & 0x7F;
  const int i = drive_of_node_[node];
  if (i < 0 || node == 0) return;  // another node's, or SYNC / NMT
  const auto d = static_cast<std::size_t>(i);
  DriveReading& r = readings_[d];
  if (function == kTpdo1 || function == kTpdo2) {
    if (!collecting_) {  // after its cycle's deadline: late, and not used
      ++bus_counters_.tpdos_late;
      if (running_) record(static_cast<int>(node), BusEventKind::late_tpdo, f.id);
      return;
    }
    if (f.len != 6) return;
    if (function == kTpdo1) {
      r.statusword = static_cast<std::uint16_t>(get_le(f.data, 2));
      r.position = static_cast<std::int32_t>(get_le(f.data + 2, 4));
      tpdo_in_[d] |= 1;
    } else {
      r.velocity = static_cast<std::int32_t>(get_le(f.data, 4));
      r.torque = static_cast<std::int16_t>(get_le(f.data + 4, 2));
      tpdo_in_[d] |= 2;
    }
  } else if (function == kHeartbeat && f.len >= 1) {
    nmt_state_[d] = f.data[0];
    heartbeat_cycle_[d] = cycle_;
    if (f.data[0] == 0x00) booted_[d] = 1;
  } else if (function == kEmcy && f.len >= 3) {
    const std::uint32_t code = get_le(f.data, 2);
    if (code == 0) return;  // "error reset or no error"
    ++bus_counters_.emcy;
    record(static_cast<int>(node), BusEventKind::emcy,
           code | static_cast<std::uint32_t>(f.data[2]) << 16);
    if (running_) faulted_ = true;
  }
}

bool CanopenLink::all_in() const noexcept {
  return std::all_of(tpdo_in_.begin(), tpdo_in_.end(), [](std::uint8_t in) { return in == 3; });
}

bool CanopenLink::collect(const timespec& deadline) noexcept {
  for (;;) {
    CanFrame f;
    while (bus_->receive(f)) dispatch(f);
    if (all_in()) return true;
    if (loss_reported_) return false;
    if (!bus_->wait_readable(deadline)) return false;
  }
}

void CanopenLink::send_sync() noexcept {
  std::fill(tpdo_in_.begin(), tpdo_in_.end(), 0);
  CanFrame f;
  f.id = kSync;
  f.len = 0;
  collecting_ = true;
  loss_reported_ = false;
  if (bus_->send(f)) ++bus_counters_.frames_sent;
  ++bus_counters_.syncs;
  ++cycle_;
}

bool CanopenLink::send_rpdos(bool quick_stop, const CommandPacket* command) noexcept {
  bool all = true;
  for (std::size_t i = 0; i < drives_.size(); ++i) {
    const DriveConfig& d = drives_[i];
    CanFrame f;
    f.id = kRpdo1 + static_cast<std::uint32_t>(d.node);
    const std::uint16_t cw = quick_stop ? static_cast<std::uint16_t>(kQuickStop) : controlword_[i];
    put_le(f.data, cw, 2);
    if (d.mode == kModeCst) {
      const double tau =
          command != nullptr && d.actuator >= 0 && !quick_stop ? command->tau[d.actuator] : 0.0;
      put_le(f.data + 2, static_cast<std::uint16_t>(units_[i].torque_target(tau)), 2);
      f.len = 4;
    } else {
      put_le(f.data + 2, static_cast<std::uint32_t>(units_[i].position_target(position_target_[i])),
             4);
      f.len = 6;
    }
    const bool sent = bus_->send(f);
    if (sent) ++bus_counters_.frames_sent;
    all = all && sent;
  }
  return all;
}

void CanopenLink::configure(std::size_t i) {
  const DriveConfig& d = drives_[i];
  const int n = d.node;
  const std::string who = "node " + std::to_string(n) + " ('" + d.joint + "')";
  auto refuse = [&](const std::string& why) { throw std::runtime_error(who + ": " + why); };
  auto check = [&](const std::string& why) {
    if (!why.empty()) refuse(why);
  };
  check(device_type_refusal(d, sdo_.upload_u32(n, 0x1000, 0)));
  // The identity's objects are read only when the file gives them (a drive may lack 0x1018:02).
  const std::uint32_t vendor = d.vendor_id != 0 ? sdo_.upload_u32(n, 0x1018, 1) : 0;
  const std::uint32_t product = d.product_code != 0 ? sdo_.upload_u32(n, 0x1018, 2) : 0;
  check(identity_refusal(d, vendor, product));
  check(rated_torque_refusal(d, sdo_.upload_u32(n, 0x6076, 0)));
  check(modes_refusal(d, sdo_.upload_u32(n, 0x6502, 0)));
  const std::uint32_t target = d.mode == kModeCst ? 0x60710010 : 0x607A0020;
  struct Pdo {
    std::uint16_t communication, mapping;
    std::uint32_t cob_id;
    std::array<std::uint32_t, 2> entries;
  };
  const std::array<Pdo, 3> pdos = {{
      {0x1400, 0x1600, kRpdo1 + static_cast<std::uint32_t>(n), {0x60400010, target}},
      {0x1800, 0x1A00, kTpdo1 + static_cast<std::uint32_t>(n), {0x60410010, 0x60640020}},
      {0x1801, 0x1A01, kTpdo2 + static_cast<std::uint32_t>(n), {0x606C0020, 0x60770010}},
  }};
  for (const Pdo& p : pdos) {
    sdo_.download_u32(n, p.communication, 1, 0x80000000u | p.cob_id);  // invalid while mapped
    sdo_.download_u32(n, p.mapping, 0, 0, 1);
    for (std::size_t k = 0; k < p.entries.size(); ++k)
      sdo_.download_u32(n, p.mapping, static_cast<std::uint8_t>(k + 1), p.entries[k]);
    sdo_.download_u32(n, p.mapping, 0, static_cast<std::uint32_t>(p.entries.size()), 1);
    sdo_.download_u32(n, p.communication, 2, 1, 1);  // on every SYNC
    sdo_.download_u32(n, p.communication, 1, p.cob_id);
  }
  // Read back: a drive may take a write and keep another value (a fixed mapping).
  auto expect = [&](std::uint16_t index, std::uint8_t sub, std::uint32_t mask,
                    std::uint32_t written) {
    const std::uint32_t got = sdo_.upload_u32(n, index, sub) & mask;
    if (got != written) {
      refuse(object(index, sub) + " reads back " + hex(got, 8) + " after " + hex(written, 8) +
             " was written");
    }
  };
  for (const Pdo& p : pdos) {
    expect(p.mapping, 0, 0xFF, static_cast<std::uint32_t>(p.entries.size()));
    for (std::size_t k = 0; k < p.entries.size(); ++k)
      expect(p.mapping, static_cast<std::uint8_t>(k + 1), 0xFFFFFFFF, p.entries[k]);
    expect(p.communication, 1, 0x800007FF, p.cob_id);  // bits 29-30: frame format, RTR
    expect(p.communication, 2, 0xFF, 1);
  }
  sdo_.download_u32(n, 0x1006, 0,
                    static_cast<std::uint32_t>(std::lround(config_.sync_period * 1e6)));
  sdo_.download_u32(n, 0x1017, 0, static_cast<std::uint32_t>(std::lround(d.heartbeat_period * 1e3)),
                    2);
  sdo_.download_u32(n, 0x6072, 0, units_[i].max_torque_per_mille(), 2);
  sdo_.download_u32(n, 0x6060, 0, static_cast<std::uint32_t>(d.mode), 1);
  std::uint32_t shown = 0;
  for (int attempt = 0; attempt < 10; ++attempt) {  // a drive may take a few ms to switch
    shown = sdo_.upload_u32(n, 0x6061, 0) & 0xFF;
    if (shown == static_cast<std::uint32_t>(d.mode)) return;
  }
  refuse("0x6061 modes of operation display is " + std::to_string(static_cast<std::int8_t>(shown)) +
         " after 0x6060 = " + std::to_string(d.mode));
}

void CanopenLink::enable() {
  // The power state machine over the PDOs, one SYNC a period: fault reset (a rising edge of bit
  // 7), shutdown, switch on, enable operation. Targets: no torque; a csp drive its own position.
  const timespec give_up = after_s(config_.enable_timeout);
  const auto period_ns = static_cast<std::int64_t>(config_.sync_period * 1e9);
  std::fill(controlword_.begin(), controlword_.end(), static_cast<std::uint16_t>(kShutdown));
  bool first = true;
  for (timespec next = monotonic_now();; next = add_ns(next, period_ns)) {
    device::sleep_until(next);
    send_sync();
    const timespec window = add_ns(monotonic_now(), period_ns / 2);
    collect(config_.lockstep ? give_up : (after(window, give_up) ? give_up : window));
    collecting_ = false;
    bool enabled = all_in();
    for (std::size_t i = 0; i < drives_.size(); ++i) {
      if (tpdo_in_[i] != 3) continue;
      if (first || controlword_[i] != kEnableOperation)
        position_target_[i] = units_[i].position(readings_[i].position);
      const PowerState state = decode_statusword(readings_[i].statusword);
      enabled = enabled && state == PowerState::operation_enabled;
      switch (state) {
        case PowerState::fault:
          controlword_[i] = controlword_[i] == kFaultReset ? kDisableVoltage : kFaultReset;
          break;
        case PowerState::switch_on_disabled:
          controlword_[i] = kShutdown;
          break;
        case PowerState::quick_stop_active:  // transition 12 to switch on disabled
          controlword_[i] = kDisableVoltage;
          break;
        case PowerState::ready_to_switch_on:
          controlword_[i] = kSwitchOn;
          break;
        case PowerState::switched_on:
        case PowerState::operation_enabled:
          controlword_[i] = kEnableOperation;
          break;
        default:
          break;
      }
    }
    first = false;
    if (enabled) return;
    if (!after(give_up, monotonic_now())) {
      for (std::size_t i = 0; i < drives_.size(); ++i) {
        const DriveConfig& d = drives_[i];
        const std::string who = "node " + std::to_string(d.node) + " ('" + d.joint + "')";
        if (tpdo_in_[i] != 3) {
          throw std::runtime_error(who + ": no TPDO (" + hex(kTpdo1 + d.node, 3) + ", " +
                                   hex(kTpdo2 + d.node, 3) + ") after SYNC within " +
                                   params::number(config_.enable_timeout) + " s of NMT start");
        }
        const std::uint16_t sw = readings_[i].statusword;
        if (decode_statusword(sw) != PowerState::operation_enabled) {
          throw std::runtime_error(who + ": 0x6041 statusword " + hex(sw, 4) + " (" +
                                   power_state_name(decode_statusword(sw)) +
                                   "), not operation enabled within " +
                                   params::number(config_.enable_timeout) + " s");
        }
      }
    }
    send_rpdos(false, nullptr);
  }
}

void CanopenLink::bring_up(bool enable_drives) {
  running_ = faulted_ = gone_ = has_state_ = quick_stopped_ = false;
  std::fill(controlword_.begin(), controlword_.end(), static_cast<std::uint16_t>(kDisableVoltage));
  std::fill(booted_.begin(), booted_.end(), 0);
  for (const DriveConfig& d : drives_) nmt(kNmtResetCommunication, d.node);
  const timespec give_up = after_s(config_.boot_timeout);
  auto all_booted = [this] {
    return std::all_of(booted_.begin(), booted_.end(), [](std::uint8_t b) { return b != 0; });
  };
  while (!all_booted() && bus_->wait_readable(give_up)) {
    CanFrame f;
    while (bus_->receive(f)) dispatch(f);
  }
  for (std::size_t i = 0; i < drives_.size(); ++i) {
    if (!booted_[i]) {
      const DriveConfig& d = drives_[i];
      throw std::runtime_error("node " + std::to_string(d.node) + " ('" + d.joint +
                               "'): no boot-up (" + hex(kHeartbeat + d.node, 3) + ") within " +
                               params::number(config_.boot_timeout) +
                               " s of NMT reset communication: is the drive on the bus?");
    }
  }
  for (std::size_t i = 0; i < drives_.size(); ++i) configure(i);
  for (const DriveConfig& d : drives_) nmt(kNmtStart, d.node);
  if (enable_drives)
    enable();
  else
    quick_stopped_ = true;
  // The heartbeat consumer starts now; counted in SYNC periods from here.
  std::fill(heartbeat_cycle_.begin(), heartbeat_cycle_.end(), cycle_);
  std::fill(reported_.begin(), reported_.end(), 0);
  first_cycle_ = cycle_;
  has_state_ = running_ = true;
}

Description CanopenLink::handshake(const Description& expected, double) {
  const auto period_ns = static_cast<std::uint32_t>(std::lround(config_.sync_period * 1e9));
  if (expected.period_ns != period_ns) {
    throw std::runtime_error("the hardware file's SYNC period is " + std::to_string(period_ns) +
                             " ns, the controller's period " + std::to_string(expected.period_ns) +
                             " ns");
  }
  Eigen::Index actuated = 0;
  for (const DriveConfig& d : drives_) actuated += d.actuator >= 0;
  if (actuated != expected.actuators) {
    throw std::runtime_error("the hardware file has " + std::to_string(actuated) +
                             " cst drives on actuated joints, the robot " +
                             std::to_string(expected.actuators) + " actuators");
  }
  bring_up(true);
  Description device = expected;
  if (config_.lockstep) device.flags |= kLockstep;
  return device;
}

bool CanopenLink::first_state(TimeSource& time, double, timespec& arrived) noexcept {
  // Every drive's TPDOs were in hand when it reached Operation Enabled (the bring-up's last SYNC).
  arrived = time.now();
  return has_state_;
}

void CanopenLink::check() noexcept {
  for (std::size_t i = 0; i < drives_.size(); ++i) {
    const int node = drives_[i].node;
    if (tpdo_in_[i] & 1) {
      const std::uint16_t sw = readings_[i].statusword;
      const PowerState state = decode_statusword(sw);
      if ((sw & 0x0008) && !(reported_[i] & 1)) {
        reported_[i] |= 1;
        record(node, BusEventKind::drive_fault, sw);
        faulted_ = true;
      }
      if (state != PowerState::operation_enabled && !quick_stopped_ && !(reported_[i] & 2)) {
        reported_[i] |= 2;
        record(node, BusEventKind::left_operation, sw);
        faulted_ = true;
      }
    }
    if (tpdo_in_[i] != 3) {
      ++bus_counters_.tpdos_missed;
      record(node, BusEventKind::missed_tpdo,
             kTpdo1 + static_cast<std::uint32_t>(node) + ((tpdo_in_[i] & 1) ? 0x100 : 0));
    }
    if (cycle_ - heartbeat_cycle_[i] > heartbeat_timeout_cycles_[i] && !(reported_[i] & 4)) {
      reported_[i] |= 4;
      ++bus_counters_.heartbeat_timeouts;
      record(node, BusEventKind::heartbeat_timeout, nmt_state_[i]);
      faulted_ = true;
    }
  }
}

std::uint32_t CanopenLink::read_cycle(const CycleTimes& cycle, Measurement& m) noexcept {
  // What came since the last cycle's deadline: EMCY and heartbeats count, TPDOs are late.
  collecting_ = false;
  CanFrame f;
  while (bus_->receive(f)) dispatch(f);
  send_sync();
  bool any = false;
  if (gone_) {
    collecting_ = false;
  } else {
    const timespec deadline = cycle.bounded ? cycle.deadline : after_s(config_.give_up);
    collect(deadline);
    collecting_ = false;
    for (const std::uint8_t in : tpdo_in_) any = any || in != 0;
    if (!cycle.bounded && !any && !loss_reported_) gone_ = true;
  }
  check();
  if (all_in()) monitor_.on_state(static_cast<std::uint32_t>(cycle_), false);
  std::uint32_t events = monitor_.end_cycle();
  for (std::size_t i = 0; i < drives_.size(); ++i) {
    if (tpdo_in_[i] != 3) continue;
    const DriveConfig& d = drives_[i];
    m.q[d.joint_index] = units_[i].position(readings_[i].position);
    m.dq[d.joint_index] = units_[i].velocity(readings_[i].velocity);
    if (d.actuator >= 0) m.tau_applied[d.actuator] = units_[i].torque(readings_[i].torque);
  }
  if (!(events & kLinkSilent))
    m.time = static_cast<double>(cycle_ - first_cycle_ - 1) * config_.sync_period;
  if (faulted_ || gone_) events |= kLinkDown;
  return events;
}

bool CanopenLink::send(const CommandPacket& command) noexcept {
  const bool quick_stop = faulted_ || gone_ || command.mode == CommandMode::hold;
  quick_stopped_ = quick_stopped_ || quick_stop;
  return send_rpdos(quick_stop, &command);
}

void CanopenLink::set_position_target(std::size_t drive, double q) noexcept {
  if (drive < position_target_.size()) position_target_[drive] = q;
}

LinkStatus CanopenLink::status() const noexcept {
  return {static_cast<std::uint32_t>(cycle_), faulted_ ? kStatusDriveFault : 0u,
          std::numeric_limits<double>::quiet_NaN()};
}

}  // namespace exoctl::device::canopen
