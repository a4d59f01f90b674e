#pragma once
// fuzz_protocol's input layout, shared with the seed writer (protocol_seeds.cpp):
//   u8 joints | u8 actuators | u8 sensors (each mod kCountsBelow: the shape of the handshake)
//   | u8 flags (bit 0: seal, the target writes the right CRC first) | the datagram
#include <cstddef>
#include <cstdint>

#include "exoctl/device/protocol.hpp"

namespace exoctl::device {

constexpr std::size_t kProtocolInputPrefix = 4;
constexpr std::uint8_t kSealFlag = 1;
constexpr int kCountsBelow = 16;  // a state packet of at most 15 joints, actuators, sensors: 1.1 kB
/// The controller's expectation in the handshake: the L-Exos scenarios' 0.3 ms period.
constexpr std::uint32_t kExpectedPeriodNs = 300000;

inline Shape input_shape(const std::uint8_t* input) {
  return {input[0] % kCountsBelow, input[1] % kCountsBelow, input[2] % kCountsBelow};
}

}  // namespace exoctl::device
