#pragma once
// The UDP device protocol, version 3 (docs/device-protocol.md is the reference; this header
// follows it field by field). Every packet: a 16-byte header, a fixed payload per type and robot
// (joint, actuator and sensor counts fixed by the handshake), and the CRC-32 (IEEE 802.3, zlib's
// crc32) of all bytes before it. Every field little-endian; reals are IEEE-754 binary64.
//
//   header   u32 magic "EXOC" | u16 version | u16 type | u32 payload bytes | u32 sequence
//   hello    (controller -> device) and welcome (device -> controller): the description
//            char[32] robot name | u16 joints | u16 actuators | u16 sensors | u16 flags
//            (bit 0 lockstep) | u32 period, ns | u32 x 3 settings: CRC-32 of the scenario's
//            resolved [scenario], [plant] and [task] sections (0: not checked)
//   refuse   (device -> controller): char[96] the reason, one line
//   state    (device -> controller): f64 the sample's time on the device's clock, s | u32 status
//            | u32 last command sequence | f64 the last period's round trip, s (NaN: none)
//            | joints x (q rad, dq rad/s) | sensors x (Fx Fy Fz N, Tx Ty Tz N m) in the sensor
//            frame | actuators x applied torque N m
//   command  (controller -> device): u32 state sequence answered | u32 mode | actuators x torque N
//   m tick     (device -> controller, lockstep only): no payload; its sequence is the device's
//            period, every packet of which was sent before it
//
// encode_* write into a caller's buffer and decode_* read from one: noexcept, allocation-free.

#include <Eigen/Core>
#include <array>
#include <cstddef>
#include <cstdint>
#include <limits>
#include <string>

namespace exoctl::device {

constexpr std::uint32_t kMagic = 0x434F5845;  // "EXOC" in the wire's byte order
constexpr std::uint16_t kProtocolVersion = 3;
constexpr std::size_t kHeaderBytes = 16, kCrcBytes = 4, kNameBytes = 32, kReasonBytes = 96;

enum class PacketType : std::uint16_t {
  hello = 1,
  welcome = 2,
  refuse = 3,
  state = 4,
  command = 5,
  tick = 6,
};

/// s a lockstep peer may stay silent before it is taken as gone. Lockstep is a simulation mode
/// (no wall clock, no patient): this bound only ends a run whose peer died, so it is long enough
/// that a loaded machine's stall is never mistaken for a death (the device tests run in lockstep
/// beside other work).
inline constexpr double kLockstepGiveUp = 30.0;

/// Flags of a description.
enum DescriptionFlag : std::uint16_t {
  kLockstep = 1u << 0,  ///< the device steps once per command, with no wall clock (--lockstep)
};

/// The scenario sections whose settings the handshake compares, in the description's order.
constexpr std::size_t kSettingsSections = 3;
constexpr std::array<const char*, kSettingsSections> kSettingsSectionNames = {"scenario", "plant",
                                                                              "task"};

/// Status word of a state packet.
enum StatusBit : std::uint32_t {
  kStatusWatchdogHold = 1u << 0,  ///< the device's watchdog holds (no valid command in time)
  kStatusDriveFault = 1u << 1,    ///< a drive reports a fault
};

/// Mode of a command packet.
enum class CommandMode : std::uint32_t { torque = 0, hold = 1 };

struct Description {
  std::array<char, kNameBytes> robot{};  ///< NUL-padded
  std::uint16_t joints = 0, actuators = 0, sensors = 0;
  std::uint16_t flags = 0;  ///< DescriptionFlag bits
  std::uint32_t period_ns = 0;
  std::array<std::uint32_t, kSettingsSections>
      settings{};  ///< per kSettingsSectionNames; 0: unchecked
};

/// Dimensions fixed by the handshake.
struct Shape {
  Eigen::Index joints = 0, actuators = 0, sensors = 0;
};

struct StatePacket {
  std::uint32_t sequence = 0;
  double time = 0;  ///< s, when the sample was taken, on the device's clock
  std::uint32_t status = 0;
  std::uint32_t command_sequence = 0;  ///< the last command the device applied
  /// s, the device's round trip of the last period: its state sent to the command answering it
  /// received; NaN when none came within the command window
  double round_trip = std::numeric_limits<double>::quiet_NaN();
  Eigen::VectorXd q, dq;                            ///< joints, rad, rad/s
  Eigen::Matrix<double, 6, Eigen::Dynamic> wrench;  ///< per sensor [F; T], sensor frame, N, N m
  Eigen::VectorXd tau_applied;                      ///< actuators, N m
};

struct CommandPacket {
  std::uint32_t sequence = 0;
  std::uint32_t state_sequence = 0;  ///< the state this command answers
  CommandMode mode = CommandMode::torque;
  Eigen::VectorXd tau;  ///< actuators, N m
};

enum class DecodeError {
  none,
  too_short,  ///< fewer bytes than a header and a CRC
  bad_crc,    ///< the CRC does not match (corrupt)
  bad_magic,
  bad_version,
  wrong_type,    ///< not the type asked for
  wrong_length,  ///< payload length differs from the type's for this shape
  bad_field,     ///< a field holds what version 2 does not define (docs/device-protocol.md)
};
const char* decode_error_name(DecodeError error) noexcept;

/// Bytes of a whole packet of each type.
std::size_t description_bytes() noexcept;
std::size_t refuse_bytes() noexcept;
std::size_t state_bytes(const Shape& shape) noexcept;
std::size_t command_bytes(const Shape& shape) noexcept;
std::size_t tick_bytes() noexcept;

/// CRC-32 (IEEE) of `size` bytes.
std::uint32_t crc32(const std::uint8_t* data, std::size_t size) noexcept;

/// The packet's type when its header and CRC are valid (error none), for dispatching.
DecodeError peek_type(const std::uint8_t* data, std::size_t size, PacketType& type) noexcept;

// Each encode_* writes the packet's bytes (the *_bytes() of its type) and returns that count.
std::size_t encode_description(PacketType type, std::uint32_t sequence,
                               const Description& description, std::uint8_t* out) noexcept;
std::size_t encode_refuse(std::uint32_t sequence, const char* reason, std::uint8_t* out) noexcept;
std::size_t encode_tick(std::uint32_t sequence, std::uint8_t* out) noexcept;
/// The packet's vectors must have the shape's sizes.
std::size_t encode_state(const StatePacket& packet, const Shape& shape, std::uint8_t* out) noexcept;
std::size_t encode_command(const CommandPacket& packet, const Shape& shape,
                           std::uint8_t* out) noexcept;

DecodeError decode_description(const std::uint8_t* data, std::size_t size, PacketType type,
                               std::uint32_t& sequence, Description& description) noexcept;
DecodeError decode_tick(const std::uint8_t* data, std::size_t size,
                        std::uint32_t& sequence) noexcept;
/// `reason` receives kReasonBytes characters, NUL-terminated.
DecodeError decode_refuse(const std::uint8_t* data, std::size_t size, char* reason) noexcept;
/// The packet's vectors must be sized for the shape already (see make_state).
DecodeError decode_state(const std::uint8_t* data, std::size_t size, const Shape& shape,
                         StatePacket& packet) noexcept;
DecodeError decode_command(const std::uint8_t* data, std::size_t size, const Shape& shape,
                           CommandPacket& packet) noexcept;

/// Zeroed packets sized for the shape.
StatePacket make_state(const Shape& shape);
CommandPacket make_command(const Shape& shape);

}  // namespace exoctl::device

namespace exoctl::device {

/// Fills a description; throws std::invalid_argument when the name does not fit (31 characters)
/// or a count exceeds 65535.
Description describe(const std::string& robot, Eigen::Index joints, Eigen::Index actuators,
                     Eigen::Index sensors, std::uint32_t period_ns);
/// The handshake's check: empty when `device` matches what the controller `expected`, else one
/// line naming the first field that differs and both values.
std::string mismatch(const Description& expected, const Description& device);

}  // namespace exoctl::device
