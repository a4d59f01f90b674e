#include "exoctl/device/canopen_drive.hpp"

#include <algorithm>
#include <cmath>
#include <cstring>

#include "byte_order.hpp"
#include "exoctl/params.hpp"

namespace exoctl::device::canopen {

namespace {

constexpr std::uint32_t key(std::uint16_t index, std::uint8_t sub) {
  return static_cast<std::uint32_t>(index) << 8 | sub;
}

bool mappable(std::uint16_t index) {
  switch (index) {
    case 0x6040:
    case 0x6041:
    case 0x6060:
    case 0x6061:
    case 0x6064:
    case 0x606C:
    case 0x6071:
    case 0x6077:
    case 0x607A:
      return true;
    default:
      return false;
  }
}

std::int32_t rounded(double v) {
  return static_cast<std::int32_t>(std::clamp(std::round(v), -2147483648.0, 2147483647.0));
}

}  // namespace

DriveServer::DriveServer(std::unique_ptr<CanBus> bus, std::vector<ServedDrive> drives,
                         double period_s)
    : DriveServer(*bus, std::move(drives), period_s) {
  owned_bus_ = std::move(bus);
  external_ = false;
}

DriveServer::DriveServer(CanBus& bus, std::vector<ServedDrive> drives, double period_s)
    : bus_(&bus), external_(true), default_period_(period_s) {
  params::require(period_s > 0, "the SYNC period must be > 0 s");
  for (ServedDrive& s : drives) {
    Drive d(s);
    const auto n = static_cast<std::uint32_t>(s.config.node);
    auto& od = d.od;
    od[key(0x1000, 0)] = {0x00020192, 4, false};
    od[key(0x1006, 0)] = {0, 4, true};
    od[key(0x1017, 0)] = {0, 2, true};
    od[key(0x1018, 0)] = {4, 1, false};
    od[key(0x1018, 1)] = {s.vendor_id, 4, false};
    od[key(0x1018, 2)] = {s.product_code, 4, false};
    od[key(0x1018, 3)] = {1, 4, false};
    od[key(0x1018, 4)] = {n, 4, false};
    for (std::uint16_t k = 0; k < 4; ++k) {
      // Every PDO invalid and unmapped until a master maps it.
      od[key(0x1400 + k, 0)] = {2, 1, false};
      od[key(0x1400 + k, 1)] = {0x80000000u | (0x200u + 0x100u * k + n), 4, true};
      od[key(0x1400 + k, 2)] = {255, 1, true};
      od[key(0x1800 + k, 0)] = {2, 1, false};
      od[key(0x1800 + k, 1)] = {0x80000000u | (0x180u + 0x100u * k + n), 4, true};
      od[key(0x1800 + k, 2)] = {255, 1, true};
      od[key(0x1600 + k, 0)] = {0, 1, true};
      od[key(0x1A00 + k, 0)] = {0, 1, true};
      for (std::uint8_t e = 1; e <= 8; ++e) {
        od[key(0x1600 + k, e)] = {0, 4, true};
        od[key(0x1A00 + k, e)] = {0, 4, true};
      }
    }
    od[key(0x6040, 0)] = {0, 2, true};
    od[key(0x6041, 0)] = {0, 2, false};
    od[key(0x6060, 0)] = {0, 1, true};
    od[key(0x6061, 0)] = {0, 1, false};
    od[key(0x6064, 0)] = {0, 4, false};
    od[key(0x606C, 0)] = {0, 4, false};
    od[key(0x6071, 0)] = {0, 2, true};
    od[key(0x6072, 0)] = {1000, 2, true};
    od[key(0x6076, 0)] = {static_cast<std::uint32_t>(std::lround(s.config.rated_torque * 1000)), 4,
                          false};
    od[key(0x6077, 0)] = {0, 2, false};
    od[key(0x607A, 0)] = {0, 4, true};
    od[key(0x6502, 0)] = {s.supported, 4, false};
    d.q = s.config.zero_offset;
    d.tpdo_syncs.assign(4, 0);
    drives_.push_back(std::move(d));
  }
}

void DriveServer::reply(std::uint32_t id, const std::uint8_t* data, std::uint8_t len) {
  CanFrame f;
  f.id = id;
  f.len = len;
  std::memcpy(f.data, data, len);
  bus_->send(f);
}

std::uint32_t DriveServer::read(Drive& d, std::uint32_t k, std::uint32_t& abort) const {
  abort = 0;
  auto it = d.od.find(k);
  if (it == d.od.end()) {
    const bool index_known = d.od.lower_bound(k & ~0xFFu) != d.od.end() &&
                             (d.od.lower_bound(k & ~0xFFu)->first >> 8) == (k >> 8);
    abort = index_known ? 0x06090011 : 0x06020000;
    return 0;
  }
  switch (k) {
    case key(0x6041, 0):
      return d.statusword;
    case key(0x6061, 0):
      return static_cast<std::uint8_t>(d.mode_display);
    case key(0x6064, 0):
      return static_cast<std::uint32_t>(
          rounded((d.q - d.served.config.zero_offset) / d.units.rad_per_increment));
    case key(0x606C, 0):
      return static_cast<std::uint32_t>(rounded(d.dq / d.units.rad_per_increment));
    case key(0x6077, 0):
      return static_cast<std::uint16_t>(
          static_cast<std::int16_t>(rounded(d.tau / d.units.nm_per_per_mille)));
    default:
      return it->second.value;
  }
}

std::uint32_t DriveServer::write(Drive& d, std::uint32_t k, std::uint32_t value) {
  auto it = d.od.find(k);
  if (it == d.od.end()) return (d.od.count(k & ~0xFFu) ? 0x06090011 : 0x06020000);
  if (!it->second.writable) return 0x06010002;
  const std::uint16_t index = static_cast<std::uint16_t>(k >> 8);
  const std::uint8_t sub = static_cast<std::uint8_t>(k & 0xFF);
  const bool mapping = (index >= 0x1600 && index <= 0x1603) || (index >= 0x1A00 && index <= 0x1A03);
  if (mapping && sub >= 1 && value != 0 && !mappable(static_cast<std::uint16_t>(value >> 16)))
    return 0x06040041;
  if (mapping && sub == 0 && value > 8) return 0x06090031;
  it->second.value = value;
  if (k == key(0x6040, 0)) power(d, static_cast<std::uint16_t>(value));
  if (k == key(0x6060, 0)) {
    d.mode = static_cast<std::int8_t>(value);
    const int bit = d.mode - 1;  // 0x6502: bit (mode - 1) for modes 1..10
    if (bit >= 0 && bit < 32 && (d.served.supported >> bit & 1)) d.mode_display = d.mode;
  }
  return 0;
}

void DriveServer::power(Drive& d, std::uint16_t cw) {
  const PowerState state = decode_statusword(d.statusword);
  const std::uint16_t previous = d.controlword;
  d.controlword = cw;
  if (state == PowerState::fault) {
    if ((cw & 0x80) && !(previous & 0x80)) d.statusword = 0x0240;  // fault reset (15)
    return;
  }
  const bool enabled = state == PowerState::operation_enabled;
  if (!(cw & 0x02)) {  // disable voltage (7, 9, 10, 12)
    d.statusword = 0x0240;
  } else if ((cw & 0x06) == 0x02) {  // quick stop (11), or 7 / 10 from the lower states
    d.statusword = enabled ? 0x0207 : 0x0240;
  } else if ((cw & 0x87) == 0x06) {  // shutdown (2, 6, 8)
    if (state != PowerState::quick_stop_active) d.statusword = 0x0221;
  } else if ((cw & 0x8F) == 0x07) {  // switch on (3, 5)
    if (state == PowerState::ready_to_switch_on || enabled) d.statusword = 0x0223;
  } else if ((cw & 0x8F) == 0x0F) {  // enable operation (4; 3 + 4 from ready)
    if (state == PowerState::switched_on || state == PowerState::ready_to_switch_on)
      d.statusword = 0x0227;
  }
}

void DriveServer::sdo(Drive& d, const CanFrame& f) {
  const std::uint8_t cmd = f.data[0];
  const auto index = static_cast<std::uint16_t>(get_le(f.data + 1, 2));
  const std::uint8_t sub = f.data[3];
  const std::uint32_t tx = 0x580u + static_cast<std::uint32_t>(d.served.config.node);
  std::uint8_t out[8] = {};
  auto answer = [&](std::uint8_t command) {
    out[0] = command;
    reply(tx, out, 8);
  };
  auto abort = [&](std::uint32_t code, std::uint16_t i, std::uint8_t s) {
    out[0] = 0x80;
    put_le(out + 1, i, 2);
    out[3] = s;
    put_le(out + 4, code, 4);
    reply(tx, out, 8);
    d.upload.clear();
    d.download.clear();
  };
  const std::uint8_t ccs = cmd >> 5;
  if (ccs == 2) {  // upload initiate
    std::memcpy(out + 1, f.data + 1, 3);
    if (key(index, sub) == key(0x1008, 0)) {
      const std::string name = "exoctl CiA 402 drive " + d.served.config.joint;
      d.upload.assign(name.begin(), name.end());
      d.upload_at = 0;
      d.toggle = 0;
      d.segmented_key = key(index, sub);
      put_le(out + 4, static_cast<std::uint32_t>(d.upload.size()), 4);
      return answer(0x41);  // segmented, size indicated
    }
    std::uint32_t code = 0;
    const std::uint32_t value = read(d, key(index, sub), code);
    if (code != 0) return abort(code, index, sub);
    const std::uint8_t bytes = d.od.at(key(index, sub)).bytes;
    put_le(out + 4, value, bytes);
    return answer(static_cast<std::uint8_t>(0x43 | (4 - bytes) << 2));
  }
  if (ccs == 3) {  // upload segment
    const std::uint8_t toggle = (cmd >> 4) & 1;
    if (d.upload.empty() || toggle != d.toggle)
      return abort(0x05030000, static_cast<std::uint16_t>(d.segmented_key >> 8),
                   static_cast<std::uint8_t>(d.segmented_key));
    const std::size_t n = std::min<std::size_t>(7, d.upload.size() - d.upload_at);
    std::memcpy(out + 1, d.upload.data() + d.upload_at, n);
    d.upload_at += n;
    const bool last = d.upload_at == d.upload.size();
    d.toggle ^= 1;
    answer(static_cast<std::uint8_t>(toggle << 4 | (7 - n) << 1 | (last ? 1 : 0)));
    if (last) d.upload.clear();
    return;
  }
  if (ccs == 1) {  // download initiate
    std::memcpy(out + 1, f.data + 1, 3);
    auto it = d.od.find(key(index, sub));
    if (it == d.od.end())
      return abort(d.od.count(key(index, 0)) ? 0x06090011 : 0x06020000, index, sub);
    if (cmd & 0x02) {  // expedited
      const std::size_t n = (cmd & 0x01) ? 4 - ((cmd >> 2) & 0x03) : 4;
      if ((cmd & 0x01) && n != it->second.bytes) return abort(0x06070010, index, sub);
      const std::uint32_t code = write(d, key(index, sub), get_le(f.data + 4, n));
      if (code != 0) return abort(code, index, sub);
      return answer(0x60);
    }
    d.segmented_key = key(index, sub);
    d.download_size = (cmd & 0x01) ? get_le(f.data + 4, 4) : 0;
    d.download.clear();
    d.toggle = 0;
    return answer(0x60);
  }
  if (ccs == 0) {  // download segment
    const std::uint8_t toggle = (cmd >> 4) & 1;
    const auto i = static_cast<std::uint16_t>(d.segmented_key >> 8);
    const auto s = static_cast<std::uint8_t>(d.segmented_key);
    if (toggle != d.toggle) return abort(0x05030000, i, s);
    const std::size_t n = 7 - ((cmd >> 1) & 0x07);
    d.download.insert(d.download.end(), f.data + 1, f.data + 1 + n);
    d.toggle ^= 1;
    if (cmd & 0x01) {
      const Entry& e = d.od.at(d.segmented_key);
      if (d.download.size() != e.bytes) return abort(0x06070010, i, s);
      const std::uint32_t code = write(d, d.segmented_key, get_le(d.download.data(), e.bytes));
      d.download.clear();
      if (code != 0) return abort(code, i, s);
    }
    return answer(static_cast<std::uint8_t>(0x20 | toggle << 4));
  }
  if (ccs == 4) {  // the client's abort
    d.upload.clear();
    d.download.clear();
    return;
  }
  abort(0x05040001, index, sub);
}

void DriveServer::handle(const CanFrame& f) { take(f); }

DriveServer::Frame DriveServer::take(const CanFrame& f) {
  if (f.id == kNmt && f.len >= 2) {
    for (Drive& d : drives_) {
      if (f.data[1] != 0 && f.data[1] != d.served.config.node) continue;
      const std::uint8_t c = f.data[0];
      if (c == kNmtStart) d.operational = true;
      if (c == kNmtStop || c == kNmtPreOperational) d.operational = false;
      if (c == 0x81 || c == kNmtResetCommunication) {
        d.operational = false;
        const std::uint8_t boot = 0x00;
        reply(kHeartbeat + static_cast<std::uint32_t>(d.served.config.node), &boot, 1);
      }
    }
    return Frame::other;
  }
  if (f.id == kSync) {
    sync();
    return Frame::sync;
  }
  for (Drive& d : drives_) {
    const auto n = static_cast<std::uint32_t>(d.served.config.node);
    if (f.id == kSdoRx + n && f.len == 8) {
      sdo(d, f);
      return Frame::other;
    }
    if (!d.operational) continue;
    for (std::uint16_t k = 0; k < 4; ++k) {
      const std::uint32_t cob = d.od.at(key(0x1400 + k, 1)).value;
      if (!(cob & 0x80000000u) && (cob & 0x7FF) == f.id) {
        d.rpdo_since_sync = true;
        if (external_) {
          apply_rpdo(d, f);
        } else {
          d.pending_rpdos.push_back(f);  // applied at the next SYNC (synchronous RPDO)
        }
        return Frame::rpdo;
      }
    }
  }
  return Frame::other;
}

void DriveServer::apply_rpdo(Drive& d, const CanFrame& f) {
  for (std::uint16_t k = 0; k < 4; ++k) {
    const std::uint32_t cob = d.od.at(key(0x1400 + k, 1)).value;
    if ((cob & 0x80000000u) || (cob & 0x7FF) != f.id) continue;
    std::size_t offset = 0;
    const std::uint32_t entries = d.od.at(key(0x1600 + k, 0)).value;
    for (std::uint32_t e = 1; e <= entries; ++e) {
      const std::uint32_t map = d.od.at(key(0x1600 + k, static_cast<std::uint8_t>(e))).value;
      const std::size_t bytes = (map & 0xFF) / 8;
      if (offset + bytes > f.len) break;
      write(d, key(static_cast<std::uint16_t>(map >> 16), static_cast<std::uint8_t>(map >> 8)),
            get_le(f.data + offset, bytes));
      offset += bytes;
    }
  }
}

void DriveServer::set_state(std::size_t i, double q, double dq, double tau) noexcept {
  drives_[i].q = q;
  drives_[i].dq = dq;
  drives_[i].tau = tau;
}

double DriveServer::target_torque(std::size_t i) const {
  const Drive& d = drives_[i];
  const auto per_mille = static_cast<std::int16_t>(d.od.at(key(0x6071, 0)).value);
  const auto limit = static_cast<std::int32_t>(d.od.at(key(0x6072, 0)).value);
  return d.units.torque(
      static_cast<std::int16_t>(std::clamp<std::int32_t>(per_mille, -limit, limit)));
}

void DriveServer::sync() {
  const std::uint64_t count = syncs_.load() + 1;
  const std::uint64_t faults = fault_requests_.exchange(0), mutes = mute_requests_.exchange(0);
  for (std::size_t i = 0; i < drives_.size(); ++i) {
    Drive& d = drives_[i];
    const auto n = static_cast<std::uint32_t>(d.served.config.node);
    if (mutes >> i & 1) d.heartbeat_muted = true;
    if (faults >> i & 1) {
      d.statusword = 0x0208;
      const std::uint8_t emcy[8] = {0x00, 0x54, 0x01, 0, 0, 0, 0, 0};  // 0x5400 power section
      reply(kEmcy + n, emcy, 8);
    }
    d.rpdo_since_sync = false;
    if (!d.operational) continue;
    // RPDOs latched since the last SYNC, in order.
    for (const CanFrame& f : d.pending_rpdos) apply_rpdo(d, f);
    d.pending_rpdos.clear();
    // The heartbeat, in SYNC time, before the TPDOs: a lockstep master ends its cycle on the
    // TPDOs, and must have this SYNC's heartbeat by then (loopback keeps the order).
    const std::uint32_t heartbeat_ms = d.od.at(key(0x1017, 0)).value;
    const std::uint32_t period_us = d.od.at(key(0x1006, 0)).value;
    const double h = period_us > 0 ? period_us * 1e-6 : default_period_;
    if (heartbeat_ms > 0 && !d.heartbeat_muted) {
      const auto every = std::max<std::uint64_t>(1, std::llround(heartbeat_ms * 1e-3 / h));
      if (count % every == 0) {
        const std::uint8_t state = 0x05;
        reply(kHeartbeat + n, &state, 1);
      }
    }
    // TPDOs: the state at this SYNC.
    for (std::uint16_t k = 0; k < 4; ++k) {
      const std::uint32_t cob = d.od.at(key(0x1800 + k, 1)).value;
      const std::uint32_t type = d.od.at(key(0x1800 + k, 2)).value;
      if ((cob & 0x80000000u) || type < 1 || type > 240) continue;
      if (++d.tpdo_syncs[k] < type) continue;
      d.tpdo_syncs[k] = 0;
      CanFrame t;
      t.id = cob & 0x7FF;
      const std::uint32_t entries = d.od.at(key(0x1A00 + k, 0)).value;
      for (std::uint32_t e = 1; e <= entries; ++e) {
        const std::uint32_t map = d.od.at(key(0x1A00 + k, static_cast<std::uint8_t>(e))).value;
        const std::size_t bytes = (map & 0xFF) / 8;
        if (t.len + bytes > 8) break;
        std::uint32_t abort = 0;
        put_le(t.data + t.len, read(d, map >> 8, abort), bytes);
        t.len = static_cast<std::uint8_t>(t.len + bytes);
      }
      bus_->send(t);
    }
    if (external_) continue;
    // The plant, one period.
    const bool enabled = decode_statusword(d.statusword) == PowerState::operation_enabled;
    d.tau = 0;
    if (enabled && d.mode_display == kModeCsp) {
      const double target =
          d.units.position(static_cast<std::int32_t>(d.od.at(key(0x607A, 0)).value));
      d.dq = (target - d.q) / h;
      d.q = target;
      continue;
    }
    if (enabled && d.mode_display == kModeCst) {
      const auto per_mille = static_cast<std::int16_t>(d.od.at(key(0x6071, 0)).value);
      const auto limit = static_cast<std::int32_t>(d.od.at(key(0x6072, 0)).value);
      d.tau = d.units.torque(
          static_cast<std::int16_t>(std::clamp<std::int32_t>(per_mille, -limit, limit)));
    }
    d.dq += h * (d.tau - d.served.damping * d.dq) / d.served.inertia;
    d.q += h * d.dq;
  }
  syncs_.store(count);
}

void DriveServer::serve(std::uint64_t syncs) {
  stop_.store(false);
  while (!stop_.load() && (syncs == 0 || syncs_.load() < syncs)) {
    bus_->wait_readable(add_ns(monotonic_now(), 10000000));  // stop() seen within 10 ms
    CanFrame f;
    while (bus_->receive(f)) handle(f);
  }
}

}  // namespace exoctl::device::canopen
