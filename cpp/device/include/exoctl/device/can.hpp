#pragma once
// CAN frames and the two ways exoctl reaches a CAN bus (docs/canopen.md):
//
//   UdpCanBus     CAN over UDP, to a CAN-Ethernet gateway (or the device sim, or a test's
//                 python-can interface): one datagram per CAN frame, the 16 bytes of Linux's
//                 `struct can_frame` in little-endian order:
//                   u32 can_id (bits 0-28 the identifier, bit 31 extended frame, bit 30 remote
//                   request, bit 29 error frame) | u8 data length 0..8 | u8 x 3 zero | u8 x 8 data
//                 Why this framing: it is SocketCAN's own record, so the two backends carry the
//                 same bytes and a gateway daemon on a Linux box (cannelloni-like, or a few lines
//                 over a raw CAN socket) forwards it unchanged; one frame per datagram makes a lost
//                 datagram exactly a lost frame, which is what the CANopen layer already tolerates
//                 (the SYNC of the next period, an SDO timeout), never half a batch; the size is
//                 fixed, so any other length is corrupt and counted. Commercial gateways batch
//                 frames in their own records (PEAK's PCAN-Gateway, Ixxat's): another
//                 encode/decode pair, not another master.
//   SocketCanBus  a raw AF_CAN socket on a Linux CAN interface (can0). Untested on the machine
//                 this was written on: its kernel has neither AF_CAN nor vcan (docs/canopen.md).
//
// send() and receive() are noexcept and allocation-free (the real-time cycle calls them);
// construction may throw std::system_error / std::invalid_argument.

#include <cstddef>
#include <cstdint>
#include <ctime>
#include <memory>
#include <string>

#include "exoctl/device/udp.hpp"

namespace exoctl::device {

struct CanFrame {
  std::uint32_t id = 0;  ///< 11-bit identifier (CANopen uses only base frames)
  std::uint8_t len = 0;  ///< data bytes, 0..8
  std::uint8_t data[8] = {};
};

constexpr std::size_t kCanDatagramBytes = 16;
constexpr std::uint32_t kCanExtendedFlag = 1u << 31, kCanRemoteFlag = 1u << 30,
                        kCanErrorFlag = 1u << 29;

/// The frame as one datagram of the UDP framing (kCanDatagramBytes).
void encode_can_datagram(const CanFrame& frame, std::uint8_t* out) noexcept;
/// false for what is not a base data frame of the framing (wrong size, length > 8, an extended,
/// remote or error frame: CANopen's objects are base data frames).
bool decode_can_datagram(const std::uint8_t* data, std::size_t size, CanFrame& frame) noexcept;

struct CanBusCounters {
  std::uint64_t sent = 0, received = 0, send_failed = 0, corrupt = 0;
};

class CanBus {
 public:
  virtual ~CanBus() = default;
  /// One frame onto the bus; false when the transport did not take it.
  virtual bool send(const CanFrame& frame) noexcept = 0;
  /// The next waiting frame, never blocking; false when none waits.
  virtual bool receive(CanFrame& frame) noexcept = 0;
  /// Blocks until a frame may wait or CLOCK_MONOTONIC reaches `deadline`.
  virtual bool wait_readable(const timespec& deadline) noexcept = 0;
  const CanBusCounters& counters() const noexcept { return counters_; }

 protected:
  CanBusCounters counters_;
};

class UdpCanBus final : public CanBus {
 public:
  /// Bound to 127.0.0.1 (or 0.0.0.0 for another gateway address) at `local_port` (0: the system
  /// picks), exchanging frames with the gateway at `gateway_ip`:`gateway_port` (0: not yet, see
  /// connect()).
  UdpCanBus(const std::string& gateway_ip, std::uint16_t gateway_port,
            std::uint16_t local_port = 0);
  /// Exchanges frames with `ip`:`port` from now on (the two ends of a loopback bus each bind
  /// port 0 first, then learn the other's port).
  void connect(const std::string& ip, std::uint16_t port) { socket_.connect(port, ip); }
  /// Forgets the peer: the next datagram's sender is the peer from then on (the device sim's bus
  /// waiting for a master, whose port it does not know).
  void follow_next_sender() {
    socket_.disconnect();
    following_ = true;
  }
  bool send(const CanFrame& frame) noexcept override;
  bool receive(CanFrame& frame) noexcept override;
  bool wait_readable(const timespec& deadline) noexcept override {
    return socket_.wait_readable(deadline);
  }
  std::uint16_t port() const noexcept { return socket_.port(); }

 private:
  UdpSocket socket_;
  bool following_ = false;
};

class SocketCanBus final : public CanBus {
 public:
  /// A raw CAN socket on `channel` (e.g. "can0"); std::system_error where the kernel has no
  /// AF_CAN (as here) or no such interface.
  explicit SocketCanBus(const std::string& channel);
  ~SocketCanBus() override;
  SocketCanBus(const SocketCanBus&) = delete;
  SocketCanBus& operator=(const SocketCanBus&) = delete;
  bool send(const CanFrame& frame) noexcept override;
  bool receive(CanFrame& frame) noexcept override;
  bool wait_readable(const timespec& deadline) noexcept override;

 private:
  int fd_ = -1;
};

}  // namespace exoctl::device
