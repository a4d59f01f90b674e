// libFuzzer target: the device protocol's decoders and handshake check (exoctl/device/protocol.hpp)
// fed arbitrary bytes, as a datagram off the network would be. Input layout (protocol_input.hpp):
// the shape fixed by the handshake, a "seal" flag (the target writes the right CRC into the
// datagram's last 4 bytes first: a mutated CRC almost never matches, and what lies behind the
// check must be fuzzed too), then the datagram, copied to a buffer of exactly its size so that
// ASan catches a read past either end.
// Properties, every input: peek_type agrees with the header as read here (zlib's CRC, magic,
// version); each decoder accepts only a packet of its own type that re-encodes to the very same
// bytes, and on a rejection leaves its output untouched (a packet is never partly used); an
// accepted command has a defined mode and an accepted refusal one line of text; mismatch() of a
// decoded description is empty exactly when every field equals the expected one, and one line.
#include <zlib.h>

#include <algorithm>
#include <array>
#include <cstddef>
#include <cstdint>
#include <cstring>
#include <string>
#include <type_traits>
#include <vector>

#include "exoctl/device/protocol.hpp"
#include "fuzz_check.hpp"
#include "protocol_input.hpp"

namespace {

using namespace exoctl::device;
using Bytes = std::vector<std::uint8_t>;

std::uint32_t le32(const Bytes& b, std::size_t at) {
  return std::uint32_t{b[at]} | std::uint32_t{b[at + 1]} << 8 | std::uint32_t{b[at + 2]} << 16 |
         std::uint32_t{b[at + 3]} << 24;
}

std::uint32_t zlib_crc(const Bytes& b, std::size_t size) {
  return static_cast<std::uint32_t>(
      ::crc32(::crc32(0L, Z_NULL, 0), b.data(), static_cast<uInt>(size)));
}

// The header's verdict, read independently of the codec.
DecodeError expected_peek(const Bytes& b) {
  if (b.size() < kHeaderBytes + kCrcBytes) return DecodeError::too_short;
  if (le32(b, b.size() - kCrcBytes) != zlib_crc(b, b.size() - kCrcBytes))
    return DecodeError::bad_crc;
  if (le32(b, 0) != kMagic) return DecodeError::bad_magic;
  if ((le32(b, 4) & 0xFFFF) != kProtocolVersion) return DecodeError::bad_version;
  return DecodeError::none;
}

std::uint16_t header_type(const Bytes& b) { return static_cast<std::uint16_t>(le32(b, 4) >> 16); }

// An accepted packet: its header is valid and of `type`, and encoding what was decoded gives the
// datagram back byte for byte.
void check_accepted(const Bytes& datagram, PacketType type, const Bytes& encoded) {
  EXOCTL_FUZZ_CHECK(expected_peek(datagram) == DecodeError::none);
  EXOCTL_FUZZ_CHECK(header_type(datagram) == static_cast<std::uint16_t>(type));
  EXOCTL_FUZZ_CHECK(encoded == datagram);
}

void check_rejected(DecodeError error) {
  EXOCTL_FUZZ_CHECK(std::string(decode_error_name(error)) != "unknown");
}

/// One line of printable text (what a refusal or the handshake's check prints on stderr).
bool one_line(const std::string& text) {
  return std::all_of(text.begin(), text.end(), [](char c) { return c >= 0x20 && c < 0x7f; });
}

constexpr std::uint32_t kSentinel32 = 0xA5A5A5A5u;
constexpr double kSentinelReal = -12345.6789;

Description sentinel_description() {
  Description d;
  d.robot.fill('S');
  d.joints = d.actuators = d.sensors = 0xA5A5;
  d.period_ns = kSentinel32;
  return d;
}

bool same(const Description& a, const Description& b) {
  return a.robot == b.robot && a.joints == b.joints && a.actuators == b.actuators &&
         a.sensors == b.sensors && a.period_ns == b.period_ns;
}

// Both ends' descriptions agree: the names as C strings, every count and the period.
bool agree(const Description& a, const Description& b) {
  return std::strcmp(a.robot.data(), b.robot.data()) == 0 && a.joints == b.joints &&
         a.actuators == b.actuators && a.sensors == b.sensors && a.period_ns == b.period_ns;
}

// Returns whether the datagram decoded as a description of `type`.
bool fuzz_description(const Bytes& datagram, PacketType type, const Shape& shape) {
  Description d = sentinel_description();
  std::uint32_t sequence = kSentinel32;
  const DecodeError error = decode_description(datagram.data(), datagram.size(), type, sequence, d);
  if (error != DecodeError::none) {
    check_rejected(error);
    EXOCTL_FUZZ_CHECK(same(d, sentinel_description()) && sequence == kSentinel32);
    return false;
  }
  EXOCTL_FUZZ_CHECK(std::memchr(d.robot.data(), '\0', kNameBytes) != nullptr);
  Bytes encoded(description_bytes());
  EXOCTL_FUZZ_CHECK(encode_description(type, sequence, d, encoded.data()) == encoded.size());
  check_accepted(datagram, type, encoded);
  // The handshake's check, against itself and against the L-Exos of the input's shape.
  const Description expected =
      describe("l-exos", shape.joints, shape.actuators, shape.sensors, kExpectedPeriodNs);
  for (const Description& want : {d, expected}) {
    const std::string verdict = mismatch(want, d);
    EXOCTL_FUZZ_CHECK(verdict.empty() == agree(want, d));
    EXOCTL_FUZZ_CHECK(one_line(verdict));
  }
  return true;
}

bool fuzz_refuse(const Bytes& datagram) {
  std::array<char, kReasonBytes> reason;
  reason.fill('S');
  const DecodeError error = decode_refuse(datagram.data(), datagram.size(), reason.data());
  if (error != DecodeError::none) {
    check_rejected(error);
    EXOCTL_FUZZ_CHECK(std::all_of(reason.begin(), reason.end(), [](char c) { return c == 'S'; }));
    return false;
  }
  EXOCTL_FUZZ_CHECK(std::memchr(reason.data(), '\0', kReasonBytes) != nullptr);
  EXOCTL_FUZZ_CHECK(one_line(reason.data()));
  // decode_refuse does not return the sequence number: encode with the header's.
  Bytes encoded(refuse_bytes());
  EXOCTL_FUZZ_CHECK(encode_refuse(le32(datagram, 12), reason.data(), encoded.data()) ==
                    encoded.size());
  check_accepted(datagram, PacketType::refuse, encoded);
  return true;
}

template <typename Packet>
void fill_sentinel(Packet& packet) {
  packet.sequence = kSentinel32;
  if constexpr (std::is_same_v<Packet, StatePacket>) {
    packet.time = kSentinelReal;
    packet.status = packet.command_sequence = kSentinel32;
    packet.q.setConstant(kSentinelReal);
    packet.dq.setConstant(kSentinelReal);
    packet.wrench.setConstant(kSentinelReal);
    packet.tau_applied.setConstant(kSentinelReal);
  } else {
    packet.state_sequence = kSentinel32;
    packet.mode = static_cast<CommandMode>(kSentinel32);
    packet.tau.setConstant(kSentinelReal);
  }
}

bool untouched(const StatePacket& s) {
  return s.sequence == kSentinel32 && s.time == kSentinelReal && s.status == kSentinel32 &&
         s.command_sequence == kSentinel32 && (s.q.array() == kSentinelReal).all() &&
         (s.dq.array() == kSentinelReal).all() && (s.wrench.array() == kSentinelReal).all() &&
         (s.tau_applied.array() == kSentinelReal).all();
}

bool untouched(const CommandPacket& c) {
  return c.sequence == kSentinel32 && c.state_sequence == kSentinel32 &&
         c.mode == static_cast<CommandMode>(kSentinel32) && (c.tau.array() == kSentinelReal).all();
}

bool fuzz_state(const Bytes& datagram, const Shape& shape) {
  StatePacket state = make_state(shape);
  fill_sentinel(state);
  const DecodeError error = decode_state(datagram.data(), datagram.size(), shape, state);
  if (error != DecodeError::none) {
    check_rejected(error);
    EXOCTL_FUZZ_CHECK(untouched(state));
    return false;
  }
  Bytes encoded(state_bytes(shape));
  EXOCTL_FUZZ_CHECK(encode_state(state, shape, encoded.data()) == encoded.size());
  check_accepted(datagram, PacketType::state, encoded);
  return true;
}

bool fuzz_command(const Bytes& datagram, const Shape& shape) {
  CommandPacket command = make_command(shape);
  fill_sentinel(command);
  const DecodeError error = decode_command(datagram.data(), datagram.size(), shape, command);
  if (error != DecodeError::none) {
    check_rejected(error);
    EXOCTL_FUZZ_CHECK(untouched(command));
    return false;
  }
  EXOCTL_FUZZ_CHECK(command.mode == CommandMode::torque || command.mode == CommandMode::hold);
  Bytes encoded(command_bytes(shape));
  EXOCTL_FUZZ_CHECK(encode_command(command, shape, encoded.data()) == encoded.size());
  check_accepted(datagram, PacketType::command, encoded);
  return true;
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  if (size < kProtocolInputPrefix) return 0;
  const Shape shape = input_shape(data);
  Bytes datagram(data + kProtocolInputPrefix,
                 data + size);  // exactly its size: ASan guards both ends
  if ((data[3] & kSealFlag) && datagram.size() >= kCrcBytes) {
    const std::uint32_t crc = zlib_crc(datagram, datagram.size() - kCrcBytes);
    for (std::size_t i = 0; i < kCrcBytes; ++i)
      datagram[datagram.size() - kCrcBytes + i] = static_cast<std::uint8_t>(crc >> (8 * i));
  }

  PacketType type{};
  const DecodeError peeked = peek_type(datagram.data(), datagram.size(), type);
  EXOCTL_FUZZ_CHECK(peeked == expected_peek(datagram));
  if (peeked == DecodeError::none)
    EXOCTL_FUZZ_CHECK(static_cast<std::uint16_t>(type) == header_type(datagram));

  const int accepted = fuzz_description(datagram, PacketType::hello, shape) +
                       fuzz_description(datagram, PacketType::welcome, shape) +
                       fuzz_refuse(datagram) + fuzz_state(datagram, shape) +
                       fuzz_command(datagram, shape);
  EXOCTL_FUZZ_CHECK(accepted <= 1);
  return 0;
}
