#pragma once
// The device protocol's UDP transport (IPv4; the tests use the loopback, 127.0.0.1).
//
//   UdpSocket      one non-blocking datagram socket: bound at construction (port 0: the system
//                  picks one, port() reports it), connected to its peer so that send() needs no
//                  address and the kernel drops datagrams from anyone else.
//   StateReceiver  the controller side of one cycle: reads the state datagrams of the cycle,
//                  hands each to the LinkMonitor (fresh, lost gap, duplicated, reordered, late,
//                  corrupt) and keeps the newest fresh state. In lockstep a cycle ends with the
//                  device's tick, not at a deadline.
//   UdpLink        the exoctl protocol as a Link (link.hpp): the handshake, the receiver, the
//                  command's codec.
//
// Lateness is judged by sequence, not by clock: the device sends one state per period, so the
// first fresh state pairs a sequence number with a cycle, and a fresh state whose number belongs
// to an earlier cycle than the one reading it arrived after its cycle's deadline (late). The
// pairing holds for the run (a state read ahead of its cycle, by a cycle that woke late, is on
// time); it assumes the two clocks drift apart by less than a period over a run.
//
// Construction and connect() may allocate and throw (std::system_error); the per-cycle calls
// (send, receive, StateReceiver::read_cycle) are noexcept and allocation-free.

#include <cstddef>
#include <cstdint>
#include <ctime>
#include <string>
#include <vector>

#include "exoctl/device/clock.hpp"
#include "exoctl/device/link.hpp"
#include "exoctl/device/link_monitor.hpp"
#include "exoctl/device/protocol.hpp"

namespace exoctl::device {

class UdpSocket {
 public:
  enum class Receive {
    datagram,  ///< one datagram, `size` bytes, in the buffer
    oversize,  ///< a datagram longer than the buffer (discarded; no valid packet is that long)
    none,      ///< nothing waiting
    error,     ///< the socket reported an error (e.g. the peer's port is closed)
  };

  /// Binds to `ip`:`port` (IPv4, dotted quad); port 0 lets the system choose. Throws
  /// std::invalid_argument on an address that is not an IPv4 one.
  explicit UdpSocket(std::uint16_t port = 0, const std::string& ip = "127.0.0.1");
  ~UdpSocket();
  UdpSocket(const UdpSocket&) = delete;
  UdpSocket& operator=(const UdpSocket&) = delete;

  /// The bound port.
  std::uint16_t port() const noexcept { return port_; }
  /// Sends to, and receives only from, `ip`:`peer_port` (again: another peer).
  void connect(std::uint16_t peer_port, const std::string& ip = "127.0.0.1");
  /// Accepts datagrams from anyone again (a device waiting for its next controller).
  void disconnect();

  /// One datagram to the peer; false when the kernel did not take it whole.
  bool send(const std::uint8_t* data, std::size_t size) noexcept;
  /// The next waiting datagram, never blocking.
  Receive receive(std::uint8_t* buffer, std::size_t capacity, std::size_t& size) noexcept;
  /// receive() that also reports the sender (IPv4 address, port), for a socket not connected.
  Receive receive_from(std::uint8_t* buffer, std::size_t capacity, std::size_t& size,
                       std::string& ip, std::uint16_t& port);
  /// Blocks until a datagram waits or CLOCK_MONOTONIC reaches `deadline`; true if one waits.
  bool wait_readable(const timespec& deadline) noexcept;

 private:
  int fd_ = -1;
  std::uint16_t port_ = 0;
};

class StateReceiver {
 public:
  /// States of `shape` on `socket` (connected to the device), judged by `monitor`.
  StateReceiver(UdpSocket& socket, const Shape& shape, LinkMonitor& monitor);

  /// One cycle's reading: takes every datagram waiting and, until the newest fresh state is the
  /// cycle's own or a later one's (a late one is kept, but the cycle's may follow it), waits for
  /// more until `deadline` (CLOCK_MONOTONIC). Closes the
  /// monitor's cycle and returns its events (LinkEvent bits). state() holds the newest fresh
  /// state; a cycle without one leaves the last.
  std::uint32_t read_cycle(const timespec& deadline) noexcept;

  /// read_cycle() in lockstep: the cycle's packets until the device's tick; false when none came
  /// by `give_up` (the device is gone), and the cycle is closed as silent.
  bool read_until_tick(const timespec& give_up, std::uint32_t& events) noexcept;

  /// Whether read_cycle() has ever received a fresh state.
  bool has_state() const noexcept { return has_state_; }
  const StatePacket& state() const noexcept { return state_; }
  /// The read_cycle() call state() is due in: its sequence under the pairing of the first fresh
  /// state (valid once has_state()).
  std::uint32_t due_cycle() const noexcept { return state_.sequence - sequence_offset_; }

 private:
  // Classifies one datagram; a fresh state (late or not) becomes state(). A tick is not a state:
  // true when the datagram was one.
  bool take(std::size_t size, bool oversize) noexcept;
  // Closes the cycle: its events.
  std::uint32_t end_cycle() noexcept;
  // The newest fresh state is this cycle's or a later one's.
  bool in_hand() const noexcept {
    return has_state_ && static_cast<std::int32_t>(due_cycle() - cycle_) >= 0;
  }

  UdpSocket& socket_;
  Shape shape_;
  LinkMonitor& monitor_;
  std::uint32_t cycle_ = 0;            // read_cycle() calls so far (mod 2^32)
  std::uint32_t sequence_offset_ = 0;  // sequence - cycle of the pairing (valid once has_state_)
  std::vector<std::uint8_t> buffer_;   // one state packet
  StatePacket incoming_, state_;
  bool has_state_ = false;
};

struct UdpLinkParams {
  std::string ip = "127.0.0.1";  ///< the device's IPv4 address
  std::uint16_t port = 0;
  int tolerance_cycles = 10;         ///< silent cycles in a row tolerated (LinkMonitor)
  double give_up = kLockstepGiveUp;  ///< s without the device's tick before it is gone (lockstep)
};

class UdpLink final : public Link {
 public:
  /// A link to the device at p.ip:p.port with the shape of `expected`; std::invalid_argument on a
  /// bad address.
  UdpLink(const UdpLinkParams& p, const Shape& shape);
  Description handshake(const Description& expected, double timeout_s) override;
  bool first_state(TimeSource& time, double timeout_s, timespec& arrived) noexcept override;
  std::uint32_t read_cycle(const CycleTimes& cycle, Measurement& measurement) noexcept override;
  bool has_state() const noexcept override { return receiver_.has_state(); }
  std::uint32_t due_cycle() const noexcept override { return receiver_.due_cycle(); }
  bool link_down() const noexcept override { return monitor_.link_down() || gone_; }
  bool send(const CommandPacket& command) noexcept override;
  const LinkCounters& counters() const noexcept override { return monitor_.counters(); }
  LinkStatus status() const noexcept override;

 private:
  UdpLinkParams p_;
  Shape shape_;
  UdpSocket socket_;
  LinkMonitor monitor_;
  StateReceiver receiver_;
  std::vector<std::uint8_t> command_bytes_;
  bool lockstep_ = false, gone_ = false;
};

}  // namespace exoctl::device
