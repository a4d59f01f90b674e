#pragma once
// The device protocol's UDP transport (IPv4; the tests use the loopback, 127.0.0.1).
//
//   UdpSocket      one non-blocking datagram socket: bound at construction (port 0: the system
//                  picks one, port() reports it), connected to its peer so that send() needs no
//                  address and the kernel drops datagrams from anyone else.
//   StateReceiver  the controller side of one cycle: reads the state datagrams of the cycle,
//                  hands each to the LinkMonitor (fresh, lost gap, duplicated, reordered, late,
//                  corrupt) and keeps the newest fresh state.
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

  /// Whether read_cycle() has ever received a fresh state.
  bool has_state() const noexcept { return has_state_; }
  const StatePacket& state() const noexcept { return state_; }
  /// The read_cycle() call state() is due in: its sequence under the pairing of the first fresh
  /// state (valid once has_state()).
  std::uint32_t due_cycle() const noexcept { return state_.sequence - sequence_offset_; }

 private:
  // Classifies one datagram; a fresh state (late or not) becomes state().
  void take(std::size_t size, bool oversize) noexcept;

  UdpSocket& socket_;
  Shape shape_;
  LinkMonitor& monitor_;
  std::uint32_t cycle_ = 0;            // read_cycle() calls so far (mod 2^32)
  std::uint32_t sequence_offset_ = 0;  // sequence - cycle of the pairing (valid once has_state_)
  std::vector<std::uint8_t> buffer_;   // one state packet
  StatePacket incoming_, state_;
  bool has_state_ = false;
};

/// CLOCK_MONOTONIC `ns` nanoseconds after `t`.
timespec add_ns(timespec t, std::int64_t ns) noexcept;
/// CLOCK_MONOTONIC now.
timespec monotonic_now() noexcept;
/// This thread's CPU time now (CLOCK_THREAD_CPUTIME_ID): without the time other threads, or the
/// hypervisor (with the kernel's steal-time accounting), had the CPU.
timespec thread_cpu_now() noexcept;
/// Whether `a` is after `b`.
bool after(const timespec& a, const timespec& b) noexcept;
/// Nanoseconds from `from` to `to`.
std::int64_t ns_between(const timespec& from, const timespec& to) noexcept;
/// Sleeps until CLOCK_MONOTONIC reaches `deadline` (clock_nanosleep TIMER_ABSTIME, again on EINTR).
void sleep_until(const timespec& deadline) noexcept;

}  // namespace exoctl::device
