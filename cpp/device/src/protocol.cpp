#include "exoctl/device/protocol.hpp"

#include <zlib.h>

#include <cstring>
#include <stdexcept>

#include "byte_order.hpp"

namespace exoctl::device {

namespace {

// Little-endian writes and reads that move p past the field.
void put_u16(std::uint8_t*& p, std::uint16_t v) noexcept {
  put_le(p, v, 2);
  p += 2;
}
void put_u32(std::uint8_t*& p, std::uint32_t v) noexcept {
  put_le(p, v, 4);
  p += 4;
}
void put_f64(std::uint8_t*& p, double v) noexcept {
  std::uint64_t bits;
  std::memcpy(&bits, &v, sizeof bits);
  put_le(p, bits, 8);
  p += 8;
}
std::uint16_t get_u16(const std::uint8_t*& p) noexcept {
  p += 2;
  return get_le<std::uint16_t>(p - 2);
}
std::uint32_t get_u32(const std::uint8_t*& p) noexcept {
  p += 4;
  return get_le(p - 4);
}
double get_f64(const std::uint8_t*& p) noexcept {
  const std::uint64_t bits = get_le<std::uint64_t>(p);
  p += 8;
  double v;
  std::memcpy(&v, &bits, sizeof v);
  return v;
}

constexpr std::size_t kDescriptionPayload = kNameBytes + 4 * 2 + 4 + 4 * kSettingsSections;

std::size_t state_payload(const Shape& s) noexcept {
  return 8 + 4 + 4 + 8 + 8 * static_cast<std::size_t>(2 * s.joints + 6 * s.sensors + s.actuators);
}
std::size_t command_payload(const Shape& s) noexcept {
  return 4 + 4 + 8 * static_cast<std::size_t>(s.actuators);
}

std::uint8_t* put_header(std::uint8_t* p, PacketType type, std::size_t payload,
                         std::uint32_t sequence) noexcept {
  put_u32(p, kMagic);
  put_u16(p, kProtocolVersion);
  put_u16(p, static_cast<std::uint16_t>(type));
  put_u32(p, static_cast<std::uint32_t>(payload));
  put_u32(p, sequence);
  return p;
}

std::size_t put_crc(std::uint8_t* begin, std::uint8_t* p) noexcept {
  const auto size = static_cast<std::size_t>(p - begin);
  put_u32(p, crc32(begin, size));
  return size + kCrcBytes;
}

// Checks the CRC, then the header against the type and payload length; on success `p` points at
// the payload and `sequence` holds the header's sequence number.
DecodeError open_packet(const std::uint8_t* data, std::size_t size, PacketType type,
                        std::size_t payload, const std::uint8_t*& p,
                        std::uint32_t& sequence) noexcept {
  PacketType found;
  const DecodeError error = peek_type(data, size, found);
  if (error != DecodeError::none) return error;
  if (found != type) return DecodeError::wrong_type;
  p = data + 8;
  if (get_u32(p) != payload || size != kHeaderBytes + payload + kCrcBytes)
    return DecodeError::wrong_length;
  sequence = get_u32(p);
  return DecodeError::none;
}

// A text field as encode_* write it: one line of printable ASCII, then NULs to the field's end
// (at least one).
bool is_text(const std::uint8_t* p, std::size_t size) noexcept {
  std::size_t i = 0;
  while (i < size && p[i] >= 0x20 && p[i] < 0x7f) ++i;
  if (i == size) return false;
  for (; i < size; ++i) {
    if (p[i] != 0) return false;
  }
  return true;
}

}  // namespace

const char* decode_error_name(DecodeError error) noexcept {
  switch (error) {
    case DecodeError::none:
      return "none";
    case DecodeError::too_short:
      return "too_short";
    case DecodeError::bad_crc:
      return "bad_crc";
    case DecodeError::bad_magic:
      return "bad_magic";
    case DecodeError::bad_version:
      return "bad_version";
    case DecodeError::wrong_type:
      return "wrong_type";
    case DecodeError::wrong_length:
      return "wrong_length";
    case DecodeError::bad_field:
      return "bad_field";
  }
  return "unknown";
}

std::size_t description_bytes() noexcept { return kHeaderBytes + kDescriptionPayload + kCrcBytes; }
std::size_t refuse_bytes() noexcept { return kHeaderBytes + kReasonBytes + kCrcBytes; }
std::size_t state_bytes(const Shape& shape) noexcept {
  return kHeaderBytes + state_payload(shape) + kCrcBytes;
}
std::size_t command_bytes(const Shape& shape) noexcept {
  return kHeaderBytes + command_payload(shape) + kCrcBytes;
}
std::size_t tick_bytes() noexcept { return kHeaderBytes + kCrcBytes; }

std::uint32_t crc32(const std::uint8_t* data, std::size_t size) noexcept {
  return static_cast<std::uint32_t>(::crc32(::crc32(0L, Z_NULL, 0), data, static_cast<uInt>(size)));
}

DecodeError peek_type(const std::uint8_t* data, std::size_t size, PacketType& type) noexcept {
  if (size < kHeaderBytes + kCrcBytes) return DecodeError::too_short;
  const std::uint8_t* crc = data + size - kCrcBytes;
  if (get_u32(crc) != crc32(data, size - kCrcBytes)) return DecodeError::bad_crc;
  const std::uint8_t* p = data;
  if (get_u32(p) != kMagic) return DecodeError::bad_magic;
  if (get_u16(p) != kProtocolVersion) return DecodeError::bad_version;
  type = static_cast<PacketType>(get_u16(p));
  return DecodeError::none;
}

std::size_t encode_description(PacketType type, std::uint32_t sequence, const Description& d,
                               std::uint8_t* out) noexcept {
  std::uint8_t* p = put_header(out, type, kDescriptionPayload, sequence);
  std::memcpy(p, d.robot.data(), kNameBytes);
  p += kNameBytes;
  put_u16(p, d.joints);
  put_u16(p, d.actuators);
  put_u16(p, d.sensors);
  put_u16(p, d.flags);
  put_u32(p, d.period_ns);
  for (std::uint32_t hash : d.settings) put_u32(p, hash);
  return put_crc(out, p);
}

std::size_t encode_refuse(std::uint32_t sequence, const char* reason, std::uint8_t* out) noexcept {
  std::uint8_t* p = put_header(out, PacketType::refuse, kReasonBytes, sequence);
  std::memset(p, 0, kReasonBytes);
  std::strncpy(reinterpret_cast<char*>(p), reason, kReasonBytes - 1);
  p += kReasonBytes;
  return put_crc(out, p);
}

std::size_t encode_tick(std::uint32_t sequence, std::uint8_t* out) noexcept {
  return put_crc(out, put_header(out, PacketType::tick, 0, sequence));
}

std::size_t encode_state(const StatePacket& s, const Shape& shape, std::uint8_t* out) noexcept {
  std::uint8_t* p = put_header(out, PacketType::state, state_payload(shape), s.sequence);
  put_f64(p, s.time);
  put_u32(p, s.status);
  put_u32(p, s.command_sequence);
  put_f64(p, s.round_trip);
  for (Eigen::Index j = 0; j < shape.joints; ++j) {
    put_f64(p, s.q[j]);
    put_f64(p, s.dq[j]);
  }
  for (Eigen::Index i = 0; i < shape.sensors; ++i) {
    for (int a = 0; a < 6; ++a) put_f64(p, s.wrench(a, i));
  }
  for (Eigen::Index a = 0; a < shape.actuators; ++a) put_f64(p, s.tau_applied[a]);
  return put_crc(out, p);
}

std::size_t encode_command(const CommandPacket& c, const Shape& shape, std::uint8_t* out) noexcept {
  std::uint8_t* p = put_header(out, PacketType::command, command_payload(shape), c.sequence);
  put_u32(p, c.state_sequence);
  put_u32(p, static_cast<std::uint32_t>(c.mode));
  for (Eigen::Index a = 0; a < shape.actuators; ++a) put_f64(p, c.tau[a]);
  return put_crc(out, p);
}

DecodeError decode_description(const std::uint8_t* data, std::size_t size, PacketType type,
                               std::uint32_t& sequence, Description& d) noexcept {
  const std::uint8_t* p = nullptr;
  std::uint32_t header_sequence = 0;
  const DecodeError error = open_packet(data, size, type, kDescriptionPayload, p, header_sequence);
  if (error != DecodeError::none) return error;
  const std::uint8_t* flags = p + kNameBytes + 6;
  if (!is_text(p, kNameBytes) || (get_u16(flags) & ~std::uint16_t{kLockstep}) != 0)
    return DecodeError::bad_field;
  sequence = header_sequence;
  std::memcpy(d.robot.data(), p, kNameBytes);
  p += kNameBytes;
  d.joints = get_u16(p);
  d.actuators = get_u16(p);
  d.sensors = get_u16(p);
  d.flags = get_u16(p);
  d.period_ns = get_u32(p);
  for (std::uint32_t& hash : d.settings) hash = get_u32(p);
  return DecodeError::none;
}

DecodeError decode_tick(const std::uint8_t* data, std::size_t size,
                        std::uint32_t& sequence) noexcept {
  const std::uint8_t* p = nullptr;
  return open_packet(data, size, PacketType::tick, 0, p, sequence);
}

DecodeError decode_refuse(const std::uint8_t* data, std::size_t size, char* reason) noexcept {
  const std::uint8_t* p = nullptr;
  std::uint32_t sequence = 0;
  const DecodeError error = open_packet(data, size, PacketType::refuse, kReasonBytes, p, sequence);
  if (error != DecodeError::none) return error;
  if (!is_text(p, kReasonBytes)) return DecodeError::bad_field;
  std::memcpy(reason, p, kReasonBytes);
  return DecodeError::none;
}

DecodeError decode_state(const std::uint8_t* data, std::size_t size, const Shape& shape,
                         StatePacket& s) noexcept {
  const std::uint8_t* p = nullptr;
  const DecodeError error =
      open_packet(data, size, PacketType::state, state_payload(shape), p, s.sequence);
  if (error != DecodeError::none) return error;
  s.time = get_f64(p);
  s.status = get_u32(p);
  s.command_sequence = get_u32(p);
  s.round_trip = get_f64(p);
  for (Eigen::Index j = 0; j < shape.joints; ++j) {
    s.q[j] = get_f64(p);
    s.dq[j] = get_f64(p);
  }
  for (Eigen::Index i = 0; i < shape.sensors; ++i) {
    for (int a = 0; a < 6; ++a) s.wrench(a, i) = get_f64(p);
  }
  for (Eigen::Index a = 0; a < shape.actuators; ++a) s.tau_applied[a] = get_f64(p);
  return DecodeError::none;
}

DecodeError decode_command(const std::uint8_t* data, std::size_t size, const Shape& shape,
                           CommandPacket& c) noexcept {
  const std::uint8_t* p = nullptr;
  std::uint32_t sequence = 0;
  const DecodeError error =
      open_packet(data, size, PacketType::command, command_payload(shape), p, sequence);
  if (error != DecodeError::none) return error;
  const std::uint8_t* mode_field = p + 4;
  const std::uint32_t mode = get_u32(mode_field);
  if (mode != static_cast<std::uint32_t>(CommandMode::torque) &&
      mode != static_cast<std::uint32_t>(CommandMode::hold)) {
    return DecodeError::bad_field;
  }
  c.sequence = sequence;
  c.state_sequence = get_u32(p);
  c.mode = static_cast<CommandMode>(get_u32(p));
  for (Eigen::Index a = 0; a < shape.actuators; ++a) c.tau[a] = get_f64(p);
  return DecodeError::none;
}

StatePacket make_state(const Shape& shape) {
  StatePacket s;
  s.q = Eigen::VectorXd::Zero(shape.joints);
  s.dq = Eigen::VectorXd::Zero(shape.joints);
  s.wrench = Eigen::Matrix<double, 6, Eigen::Dynamic>::Zero(6, shape.sensors);
  s.tau_applied = Eigen::VectorXd::Zero(shape.actuators);
  return s;
}

CommandPacket make_command(const Shape& shape) {
  CommandPacket c;
  c.tau = Eigen::VectorXd::Zero(shape.actuators);
  return c;
}

Description describe(const std::string& robot, Eigen::Index joints, Eigen::Index actuators,
                     Eigen::Index sensors, std::uint32_t period_ns) {
  if (robot.empty() || robot.size() >= kNameBytes) {
    throw std::invalid_argument("robot name must have 1 to " + std::to_string(kNameBytes - 1) +
                                " characters, got " + std::to_string(robot.size()));
  }
  for (Eigen::Index count : {joints, actuators, sensors}) {
    if (count < 0 || count > 65535)
      throw std::invalid_argument("count " + std::to_string(count) + " outside [0, 65535]");
  }
  Description d;
  std::memcpy(d.robot.data(), robot.data(), robot.size());
  d.joints = static_cast<std::uint16_t>(joints);
  d.actuators = static_cast<std::uint16_t>(actuators);
  d.sensors = static_cast<std::uint16_t>(sensors);
  d.period_ns = period_ns;
  return d;
}

std::string mismatch(const Description& expected, const Description& device) {
  const std::string want(expected.robot.data()), got(device.robot.data());
  if (want != got) return "the device is robot " + got + ", the scenario's is " + want;
  auto differs = [](const char* field, std::uint32_t a, std::uint32_t b) {
    return std::string("the device has ") + std::to_string(b) + " " + field + ", the scenario " +
           std::to_string(a);
  };
  if (expected.joints != device.joints) return differs("joints", expected.joints, device.joints);
  if (expected.actuators != device.actuators)
    return differs("actuators", expected.actuators, device.actuators);
  if (expected.sensors != device.sensors)
    return differs("force sensors", expected.sensors, device.sensors);
  if (expected.period_ns != device.period_ns) {
    return "the device's control period is " + std::to_string(device.period_ns) +
           " ns, the scenario's " + std::to_string(expected.period_ns) + " ns";
  }
  const bool lockstep = expected.flags & kLockstep;
  if (lockstep != static_cast<bool>(device.flags & kLockstep)) {
    return lockstep
               ? "the runner runs in lockstep and the device does not (--lockstep on both sides)"
               : "the device runs in lockstep and the runner does not (--lockstep on both sides)";
  }
  std::string sections;
  for (std::size_t i = 0; i < kSettingsSections; ++i) {
    const std::uint32_t a = expected.settings[i], b = device.settings[i];
    if (a != 0 && b != 0 && a != b)
      sections += (sections.empty() ? "[" : ", [") + std::string(kSettingsSectionNames[i]) + "]";
  }
  if (!sections.empty()) {
    return "the device's " + sections + " settings differ: give both sides the same --set";
  }
  return "";
}

}  // namespace exoctl::device
