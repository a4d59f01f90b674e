#include "exoctl/device/netft.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <stdexcept>

#include "byte_order.hpp"

namespace exoctl::device::netft {

namespace {

std::int32_t to_counts(double v) noexcept {
  if (!std::isfinite(v)) return 0;
  return static_cast<std::int32_t>(std::clamp(std::round(v), -2147483648.0, 2147483647.0));
}

}  // namespace

void encode_request(std::uint16_t command, std::uint32_t samples, std::uint8_t* out) noexcept {
  put_be(out, kRequestHeader, 2);
  put_be(out + 2, command, 2);
  put_be(out + 4, samples, 4);
}

bool decode_request(const std::uint8_t* data, std::size_t size, std::uint16_t& command) noexcept {
  if (size != kRequestBytes || get_be(data, 2) != kRequestHeader) return false;
  command = static_cast<std::uint16_t>(get_be(data + 2, 2));
  return true;
}

void encode_record(const Record& r, std::uint8_t* out) noexcept {
  put_be(out, r.rdt_sequence, 4);
  put_be(out + 4, r.ft_sequence, 4);
  put_be(out + 8, r.status, 4);
  for (std::size_t i = 0; i < 6; ++i)
    put_be(out + 12 + 4 * i, static_cast<std::uint32_t>(r.counts[i]), 4);
}

bool decode_record(const std::uint8_t* data, std::size_t size, Record& r) noexcept {
  if (size != kRecordBytes) return false;
  r.rdt_sequence = get_be(data, 4);
  r.ft_sequence = get_be(data + 4, 4);
  r.status = get_be(data + 8, 4);
  for (std::size_t i = 0; i < 6; ++i)
    r.counts[i] = static_cast<std::int32_t>(get_be(data + 12 + 4 * i, 4));
  return true;
}

void SensorUnits::wrench(const std::array<std::int32_t, 6>& c, Eigen::Vector3d& force,
                         Eigen::Vector3d& torque) const noexcept {
  const Eigen::Vector3d f(c[0] / config.counts_per_force, c[1] / config.counts_per_force,
                          c[2] / config.counts_per_force);
  const Eigen::Vector3d t(c[3] / config.counts_per_torque, c[4] / config.counts_per_torque,
                          c[5] / config.counts_per_torque);
  force = config.rotation * f;
  torque = config.rotation * t + config.position.cross(force);
}

std::array<std::int32_t, 6> SensorUnits::counts(const Eigen::Vector3d& force,
                                                const Eigen::Vector3d& torque) const noexcept {
  const Eigen::Vector3d f = config.rotation.transpose() * force;
  const Eigen::Vector3d t = config.rotation.transpose() * (torque - config.position.cross(force));
  std::array<std::int32_t, 6> out{};
  for (int i = 0; i < 3; ++i) {
    out[static_cast<std::size_t>(i)] = to_counts(f[i] * config.counts_per_force);
    out[static_cast<std::size_t>(i + 3)] = to_counts(t[i] * config.counts_per_torque);
  }
  return out;
}

const char* sensor_event_name(SensorEventKind kind) noexcept {
  switch (kind) {
    case SensorEventKind::status_error:
      return "status-error";
    case SensorEventKind::sequence_gap:
      return "sequence-gap";
    case SensorEventKind::silent:
      return "silent";
  }
  return "unknown";
}

NetFtLink::NetFtLink(const SensorConfig& config, const Shape& shape)
    : socket_(0, "127.0.0.1"), units_(config), shape_(shape), monitor_(config.tolerance_cycles) {
  if (config.sensor < 0 || config.sensor >= shape.sensors)
    throw std::invalid_argument("sensor '" + config.name + "': no such force sensor");
  if (!(config.counts_per_force > 0 && config.counts_per_torque > 0))
    throw std::invalid_argument("sensor '" + config.name + "': counts per unit must be > 0");
  socket_.connect(config.port, config.ip);
  events_.reserve(kMaxEvents);
}

void NetFtLink::note(SensorEventKind kind, std::uint32_t code) noexcept {
  if (events_.size() < kMaxEvents) events_.push_back({cycle_ - 1, kind, code});  // the run's cycle
}

std::vector<SensorEvent> NetFtLink::events() const { return events_; }

bool NetFtLink::drain() noexcept {
  std::uint8_t buffer[kRecordBytes + 1];
  std::size_t size = 0;
  bool fresh = false;
  for (;;) {
    const UdpSocket::Receive r = socket_.receive(buffer, sizeof buffer, size);
    if (r == UdpSocket::Receive::none || r == UdpSocket::Receive::error) break;
    if (r == UdpSocket::Receive::oversize || !decode_record(buffer, size, incoming_)) {
      monitor_.on_corrupt();
      continue;
    }
    const std::uint64_t lost_before = monitor_.counters().lost;
    if (monitor_.on_state(incoming_.rdt_sequence, false) != LinkMonitor::Arrival::fresh) continue;
    if (monitor_.counters().lost != lost_before) {
      note(SensorEventKind::sequence_gap,
           static_cast<std::uint32_t>(monitor_.counters().lost - lost_before));
    }
    record_ = incoming_;
    fresh = true;
  }
  return fresh;
}

Description NetFtLink::handshake(const Description& expected, double timeout_s) {
  std::uint8_t request[kRequestBytes];
  encode_request(kStartStreaming, 0, request);
  const std::string where = "sensor '" + units_.config.name + "' (ATI Net F/T at udp://" +
                            units_.config.ip + ":" + std::to_string(units_.config.port) + ")";
  if (!socket_.send(request, sizeof request))
    throw std::runtime_error(where + ": the start request was not sent");
  streaming_ = true;
  const timespec give_up = add_ns(monotonic_now(), static_cast<std::int64_t>(timeout_s * 1e9));
  while (!drain()) {
    if (!socket_.wait_readable(give_up)) {
      throw std::runtime_error(where + ": no RDT record within " + std::to_string(timeout_s) +
                               " s of the start request");
    }
  }
  if (units_.config.tare) units_.wrench(record_.counts, bias_force_, bias_torque_);
  has_state_ = true;
  return expected;
}

bool NetFtLink::first_state(TimeSource& time, double, timespec& arrived) noexcept {
  arrived = time.now();
  return has_state_;
}

std::uint32_t NetFtLink::read_cycle(const CycleTimes& cycle, Measurement& m) noexcept {
  ++cycle_;
  // What is waiting: in lockstep the device sim sent this cycle's record before the drives'
  // TPDOs that ended the pacing link's wait; paced, the cycle's deadline is now (the pacing link
  // waited) unless this link waits on its own.
  bool fresh = drain();
  if (!fresh && cycle.bounded) {
    while (!fresh && socket_.wait_readable(cycle.deadline)) fresh = drain();
  }
  const auto column = static_cast<Eigen::Index>(units_.config.sensor);
  if (fresh) {
    Eigen::Vector3d force, torque;
    units_.wrench(record_.counts, force, torque);
    if (record_.status != 0) {
      note(SensorEventKind::status_error, record_.status);
      force.setConstant(std::numeric_limits<double>::quiet_NaN());
      torque.setConstant(std::numeric_limits<double>::quiet_NaN());
    }
    m.force.col(column) = force - bias_force_;
    m.torque.col(column) = torque - bias_torque_;
  } else {
    note(SensorEventKind::silent, 0);
  }
  return monitor_.end_cycle();
}

LinkStatus NetFtLink::status() const noexcept {
  return {record_.rdt_sequence, record_.status, std::numeric_limits<double>::quiet_NaN()};
}

void NetFtLink::stop() noexcept {
  if (!streaming_) return;
  std::uint8_t request[kRequestBytes];
  encode_request(kStopStreaming, 0, request);
  socket_.send(request, sizeof request);
  streaming_ = false;
}

NetFtBox::NetFtBox(const SensorConfig& config, std::uint16_t port, const std::string& ip)
    : socket_(port, ip), units_(config) {}

bool NetFtBox::poll() {
  bool started = false;
  std::uint8_t buffer[64];
  std::size_t size = 0;
  std::string ip;
  std::uint16_t port = 0;
  for (;;) {
    const UdpSocket::Receive r = socket_.receive_from(buffer, sizeof buffer, size, ip, port);
    if (r == UdpSocket::Receive::none) return started;
    if (r != UdpSocket::Receive::datagram) continue;
    std::uint16_t command = 0;
    if (!decode_request(buffer, size, command)) continue;
    if (command == kStartStreaming) {
      socket_.connect(port, ip);
      streaming_ = started = true;
    } else if (command == kStopStreaming) {
      streaming_ = false;
      socket_.disconnect();
    }
  }
}

void NetFtBox::send(const Eigen::Vector3d& force, const Eigen::Vector3d& torque,
                    std::uint32_t status, bool saturate, bool mute) {
  ++ft_sequence_;
  if (!streaming_ || mute) return;
  Record r;
  r.rdt_sequence = ++rdt_sequence_;
  r.ft_sequence = ft_sequence_;
  r.status = status;
  r.counts = units_.counts(force, torque);
  if (saturate) {
    for (std::int32_t& c : r.counts)
      c = c < 0 ? std::numeric_limits<std::int32_t>::min()
                : std::numeric_limits<std::int32_t>::max();
  }
  std::uint8_t out[kRecordBytes];
  encode_record(r, out);
  if (socket_.send(out, sizeof out)) ++records_sent_;
}

}  // namespace exoctl::device::netft
