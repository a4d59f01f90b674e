// The device protocol's codec: the CRC is the standard one, every field survives a round trip
// bit for bit, any single flipped bit is caught, and the header's checks name what is wrong.
#include <gtest/gtest.h>

#include <cmath>
#include <cstring>
#include <vector>

#include "exoctl/device/protocol.hpp"
#include "no_malloc.hpp"

namespace {

using namespace exoctl::device;
using exoctl::testing::NoMallocScope;

const Shape kShape{5, 4, 1};  // the L-Exos: 5 joints, 4 drives, the handle sensor

TEST(Protocol, Crc32IsTheIeeeCheckValue) {
  const char* check = "123456789";  // the CRC-32/ISO-HDLC check string
  EXPECT_EQ(crc32(reinterpret_cast<const std::uint8_t*>(check), 9), 0xCBF43926u);
}

// The CRC made valid again after a field is changed.
void reseal(std::vector<std::uint8_t>& b) {
  const std::uint32_t crc = crc32(b.data(), b.size() - 4);
  for (int i = 0; i < 4; ++i) b[b.size() - 4 + i] = static_cast<std::uint8_t>(crc >> (8 * i));
}

StatePacket sample_state() {
  StatePacket s = make_state(kShape);
  s.sequence = 0xA1B2C3D4;
  s.time = 8.20492721379e-300;  // eight different bytes: their order shows
  s.status = kStatusWatchdogHold;
  s.command_sequence = 77;
  s.round_trip = 41.25e-6;
  s.q << 0.1, -0.2, 0.3, 1.0, std::nextafter(0.2, 1.0);
  s.dq << -1e-300, 2, 3, 4, -5;
  s.wrench.col(0) << 1, -2, 3, 0.5, -0.25, 1e9;
  s.tau_applied << -30, 30, 19.999, -0.0;
  return s;
}

TEST(Protocol, StateRoundTripIsExactAndLittleEndian) {
  const StatePacket sent = sample_state();
  std::vector<std::uint8_t> bytes(state_bytes(kShape));
  // 16 header + 8 + 4 + 4 + 8 + 8 (2 * 5 + 6 + 4) + 4 CRC
  ASSERT_EQ(bytes.size(), 16u + 24u + 160u + 4u);
  StatePacket got = make_state(kShape);
  {
    NoMallocScope scope;
    EXPECT_EQ(encode_state(sent, kShape, bytes.data()), bytes.size());
    EXPECT_EQ(decode_state(bytes.data(), bytes.size(), kShape, got), DecodeError::none);
    EXPECT_EQ(scope.allocations(), 0u);
  }
  EXPECT_EQ(bytes[0], 'E');
  EXPECT_EQ(bytes[3], 'C');
  EXPECT_EQ(bytes[12], 0xD4);  // the sequence's low byte first
  std::uint64_t time_bits;
  std::memcpy(&time_bits, &sent.time, sizeof time_bits);
  EXPECT_EQ(bytes[16], static_cast<std::uint8_t>(time_bits));  // the time's low byte first
  EXPECT_EQ(bytes[23], static_cast<std::uint8_t>(time_bits >> 56));
  EXPECT_EQ(got.sequence, sent.sequence);
  EXPECT_EQ(got.time, sent.time);
  EXPECT_EQ(got.status, sent.status);
  EXPECT_EQ(got.command_sequence, sent.command_sequence);
  EXPECT_EQ(got.round_trip, sent.round_trip);
  EXPECT_EQ(got.q, sent.q);
  EXPECT_EQ(got.dq, sent.dq);
  EXPECT_EQ(got.wrench, sent.wrench);
  EXPECT_EQ(got.tau_applied, sent.tau_applied);
  EXPECT_TRUE(std::signbit(got.tau_applied[3]));
}

TEST(Protocol, CommandRoundTripIsExact) {
  CommandPacket sent = make_command(kShape);
  sent.sequence = 9;
  sent.state_sequence = 8;
  sent.mode = CommandMode::hold;
  sent.tau << 1.5, -2.25, 1e-12, -20;
  std::vector<std::uint8_t> bytes(command_bytes(kShape));
  ASSERT_EQ(bytes.size(), 16u + 8u + 32u + 4u);
  encode_command(sent, kShape, bytes.data());
  CommandPacket got = make_command(kShape);
  ASSERT_EQ(decode_command(bytes.data(), bytes.size(), kShape, got), DecodeError::none);
  EXPECT_EQ(got.sequence, 9u);
  EXPECT_EQ(got.state_sequence, 8u);
  EXPECT_EQ(got.mode, CommandMode::hold);
  EXPECT_EQ(got.tau, sent.tau);
}

TEST(Protocol, EveryFlippedBitIsCaught) {
  std::vector<std::uint8_t> bytes(state_bytes(kShape));
  encode_state(sample_state(), kShape, bytes.data());
  StatePacket got = make_state(kShape);
  for (std::size_t bit = 0; bit < 8 * bytes.size(); ++bit) {
    bytes[bit / 8] ^= static_cast<std::uint8_t>(1u << (bit % 8));
    ASSERT_EQ(decode_state(bytes.data(), bytes.size(), kShape, got), DecodeError::bad_crc)
        << "bit " << bit;
    bytes[bit / 8] ^= static_cast<std::uint8_t>(1u << (bit % 8));
  }
  EXPECT_EQ(decode_state(bytes.data(), bytes.size(), kShape, got), DecodeError::none);
}

TEST(Protocol, HeaderChecksNameTheProblem) {
  StatePacket got = make_state(kShape);
  std::vector<std::uint8_t> bytes(state_bytes(kShape));
  encode_state(sample_state(), kShape, bytes.data());
  EXPECT_EQ(decode_state(bytes.data(), 19, kShape, got),
            DecodeError::too_short);  // header + CRC is 20
  EXPECT_EQ(decode_state(bytes.data(), bytes.size() - 1, kShape, got), DecodeError::bad_crc);
  // A well-formed packet of another shape or type (CRC valid).
  const Shape other{5, 4, 2};
  std::vector<std::uint8_t> wide(state_bytes(other));
  StatePacket two = make_state(other);
  encode_state(two, other, wide.data());
  EXPECT_EQ(decode_state(wide.data(), wide.size(), kShape, got), DecodeError::wrong_length);
  std::vector<std::uint8_t> command(command_bytes(kShape));
  encode_command(make_command(kShape), kShape, command.data());
  EXPECT_EQ(decode_state(command.data(), command.size(), kShape, got), DecodeError::wrong_type);
  // Version 2 (whose state had the device time in ns) and 4, and a wrong magic, re-sealed with a
  // valid CRC.
  for (std::uint8_t version : {2, 4}) {
    bytes[4] = version;
    reseal(bytes);
    EXPECT_EQ(decode_state(bytes.data(), bytes.size(), kShape, got), DecodeError::bad_version)
        << int{version};
  }
  bytes[4] = 3;
  bytes[0] = 'X';
  reseal(bytes);
  EXPECT_EQ(decode_state(bytes.data(), bytes.size(), kShape, got), DecodeError::bad_magic);
}

// Found by fuzz_protocol (benchmarks/fuzz/regressions/protocol): fields holding what the protocol
// does not define were accepted; each is now rejected whole, the caller's packet untouched.
TEST(Protocol, ACommandModeOtherThanTorqueOrHoldIsRejected) {
  CommandPacket sent = make_command(kShape);
  sent.mode = CommandMode::hold;  // 1, the largest defined
  std::vector<std::uint8_t> bytes(command_bytes(kShape));
  encode_command(sent, kShape, bytes.data());
  CommandPacket got = make_command(kShape);
  got.sequence = 77;
  ASSERT_EQ(decode_command(bytes.data(), bytes.size(), kShape, got), DecodeError::none);
  EXPECT_EQ(got.mode, CommandMode::hold);
  bytes[20] = 2;  // the mode's low byte (header 16 + state sequence 4)
  reseal(bytes);
  got.sequence = 77;
  EXPECT_EQ(decode_command(bytes.data(), bytes.size(), kShape, got), DecodeError::bad_field);
  EXPECT_EQ(got.sequence, 77u);
  EXPECT_STREQ(decode_error_name(DecodeError::bad_field), "bad_field");
}

TEST(Protocol, ADescriptionCarriesItsFlagsAndSettingsAndNoUndefinedFlag) {
  Description sent = describe("l-exos", 5, 4, 1, 300000);
  sent.flags = kLockstep;
  sent.settings = {0x11223344u, 0xFFFFFFFFu, 1u};
  std::vector<std::uint8_t> bytes(description_bytes());
  // 16 header + 32 name + 4 x u16 + u32 period + 3 x u32 settings + 4 CRC
  ASSERT_EQ(bytes.size(), 16u + 32u + 8u + 4u + 12u + 4u);
  encode_description(PacketType::hello, 1, sent, bytes.data());
  EXPECT_EQ(bytes[16 + 38], 1);     // the flags' low byte
  EXPECT_EQ(bytes[16 + 44], 0x44);  // the first hash's low byte
  Description got;
  std::uint32_t sequence = 0;
  ASSERT_EQ(decode_description(bytes.data(), bytes.size(), PacketType::hello, sequence, got),
            DecodeError::none);
  EXPECT_EQ(got.flags, kLockstep);
  EXPECT_EQ(got.settings, sent.settings);
  bytes[16 + 38] = 2;  // bit 1: not defined in version 3
  reseal(bytes);
  EXPECT_EQ(decode_description(bytes.data(), bytes.size(), PacketType::hello, sequence, got),
            DecodeError::bad_field);
  bytes[16 + 38] = 0;
  reseal(bytes);
  EXPECT_EQ(decode_description(bytes.data(), bytes.size(), PacketType::hello, sequence, got),
            DecodeError::none);
  EXPECT_EQ(got.flags, 0);
}

TEST(Protocol, ATickIsAHeaderAndItsCrc) {
  std::vector<std::uint8_t> bytes(tick_bytes());
  ASSERT_EQ(bytes.size(), 20u);
  {
    NoMallocScope scope;
    EXPECT_EQ(encode_tick(0xA1B2C3D4u, bytes.data()), 20u);
    EXPECT_EQ(scope.allocations(), 0u);
  }
  std::uint32_t sequence = 0;
  ASSERT_EQ(decode_tick(bytes.data(), bytes.size(), sequence), DecodeError::none);
  EXPECT_EQ(sequence, 0xA1B2C3D4u);
  EXPECT_EQ(bytes[6], 6);      // the type, 6
  EXPECT_EQ(bytes[12], 0xD4);  // the sequence, low byte first
  StatePacket state = make_state(kShape);
  EXPECT_EQ(decode_state(bytes.data(), bytes.size(), kShape, state), DecodeError::wrong_type);
  bytes[8] = 1;  // a payload length that a tick has not
  reseal(bytes);
  EXPECT_EQ(decode_tick(bytes.data(), bytes.size(), sequence), DecodeError::wrong_length);
}

TEST(Protocol, ADescriptionMustHoldAOneLineNameAndDefinedFlags) {
  std::vector<std::uint8_t> bytes(description_bytes());
  Description got;
  std::uint32_t sequence = 5;
  encode_description(PacketType::hello, 1, describe(std::string(31, 'x'), 5, 4, 1, 300000),
                     bytes.data());
  ASSERT_EQ(decode_description(bytes.data(), bytes.size(), PacketType::hello, sequence, got),
            DecodeError::none);
  EXPECT_EQ(std::string(got.robot.data()), std::string(31, 'x'));
  const std::vector<std::uint8_t> valid = bytes;
  bytes[16 + 31] = 'x';  // 32 characters: no NUL left
  reseal(bytes);
  sequence = 5;
  EXPECT_EQ(decode_description(bytes.data(), bytes.size(), PacketType::hello, sequence, got),
            DecodeError::bad_field);
  EXPECT_EQ(sequence, 5u);
  bytes = valid;
  bytes[16 + 3] = '\n';  // a second line in the name
  reseal(bytes);
  EXPECT_EQ(decode_description(bytes.data(), bytes.size(), PacketType::hello, sequence, got),
            DecodeError::bad_field);
  bytes = valid;
  bytes[16 + 3] = 0x7f;  // DEL, the first byte past printable ASCII
  reseal(bytes);
  EXPECT_EQ(decode_description(bytes.data(), bytes.size(), PacketType::hello, sequence, got),
            DecodeError::bad_field);
  bytes = valid;
  bytes[16 + 3] = 0x7e;  // '~', the last printable one
  reseal(bytes);
  EXPECT_EQ(decode_description(bytes.data(), bytes.size(), PacketType::hello, sequence, got),
            DecodeError::none);
  bytes = valid;
  bytes[55] = 1;  // the flags' high byte (offset 54): bit 8, not defined
  reseal(bytes);
  EXPECT_EQ(decode_description(bytes.data(), bytes.size(), PacketType::hello, sequence, got),
            DecodeError::bad_field);
}

TEST(Protocol, ARefusalMustBeOneLineOfTextPaddedWithNuls) {
  std::vector<std::uint8_t> bytes(refuse_bytes());
  char reason[kReasonBytes];
  encode_refuse(2, std::string(kReasonBytes - 1, 'r').c_str(),
                bytes.data());  // the longest that fits
  ASSERT_EQ(decode_refuse(bytes.data(), bytes.size(), reason), DecodeError::none);
  EXPECT_EQ(std::string(reason), std::string(kReasonBytes - 1, 'r'));
  bytes[16 + kReasonBytes - 1] = 'r';  // no NUL left
  reseal(bytes);
  reason[0] = 'S';
  EXPECT_EQ(decode_refuse(bytes.data(), bytes.size(), reason), DecodeError::bad_field);
  EXPECT_EQ(reason[0], 'S');
  encode_refuse(2, "short", bytes.data());
  bytes[16 + 10] = 'x';  // a byte after the terminating NUL
  reseal(bytes);
  EXPECT_EQ(decode_refuse(bytes.data(), bytes.size(), reason), DecodeError::bad_field);
}

TEST(Protocol, HandshakeMismatchNamesTheFirstDifferingField) {
  const Description lexos = describe("l-exos", 5, 4, 1, 300000);
  std::vector<std::uint8_t> bytes(description_bytes());
  encode_description(PacketType::welcome, 1, lexos, bytes.data());
  Description got;
  std::uint32_t sequence = 0;
  ASSERT_EQ(decode_description(bytes.data(), bytes.size(), PacketType::welcome, sequence, got),
            DecodeError::none);
  EXPECT_EQ(sequence, 1u);
  EXPECT_EQ(mismatch(lexos, got), "");
  EXPECT_EQ(decode_description(bytes.data(), bytes.size(), PacketType::hello, sequence, got),
            DecodeError::wrong_type);
  EXPECT_EQ(mismatch(lexos, describe("exo-ul7", 5, 4, 1, 300000)),
            "the device is robot exo-ul7, the scenario's is l-exos");
  EXPECT_EQ(mismatch(lexos, describe("l-exos", 5, 4, 2, 300000)),
            "the device has 2 force sensors, the scenario 1");
  EXPECT_EQ(mismatch(lexos, describe("l-exos", 5, 4, 1, 300001)),
            "the device's control period is 300001 ns, the scenario's 300000 ns");
  Description lockstep = lexos;
  lockstep.flags = kLockstep;
  EXPECT_EQ(mismatch(lexos, lockstep),
            "the device runs in lockstep and the runner does not (--lockstep on both sides)");
  EXPECT_EQ(mismatch(lockstep, lexos),
            "the runner runs in lockstep and the device does not (--lockstep on both sides)");
  Description settings = lexos, other = lexos;
  settings.settings = {1, 2, 3};
  EXPECT_EQ(mismatch(settings, lexos), "");  // 0: not checked
  other.settings = {1, 5, 3};
  EXPECT_EQ(mismatch(settings, other),
            "the device's [plant] settings differ: give both sides the same --set");
  other.settings = {4, 5, 6};
  const std::string all = mismatch(settings, other);
  EXPECT_EQ(
      all,
      "the device's [scenario], [plant], [task] settings differ: give both sides the same --set");
  EXPECT_LT(all.size(), kReasonBytes);  // it fits a refusal
  EXPECT_THROW(describe(std::string(32, 'x'), 5, 4, 1, 1), std::invalid_argument);
  EXPECT_NO_THROW(describe(std::string(31, 'x'), 5, 4, 1, 1));  // 31 characters + NUL fit
  char reason[kReasonBytes];
  std::vector<std::uint8_t> refuse(refuse_bytes());
  encode_refuse(2, "the device is robot exo-ul7, the scenario's is l-exos", refuse.data());
  ASSERT_EQ(decode_refuse(refuse.data(), refuse.size(), reason), DecodeError::none);
  EXPECT_STREQ(reason, "the device is robot exo-ul7, the scenario's is l-exos");
}

}  // namespace
