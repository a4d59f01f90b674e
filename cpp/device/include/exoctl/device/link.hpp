#pragma once
// A device link, as the runner's loop sees it (libfranka's ControlLoop over RobotControl): the
// loop knows no transport. One link implementation per transport: the exoctl UDP protocol
// (UdpLink, udp.hpp); a test's fake. A run may take its Measurement from several links (drives on
// one, force sensors on another): the first link paces the loop and takes the command; each link
// writes the parts of the Measurement it carries.
//
//   handshake   what the device describes, after checking it against what the controller
//               expects; std::runtime_error (one line) on a refusal, a mismatch or no answer
//   first_state drops what waited since the handshake (it is old and would not tell the phase),
//               then waits for the first state; false when none came
//   read_cycle  this cycle's reading: until a fresh state due in this cycle or a later one is in
//               hand, or the deadline (unbounded: until the device's tick, lockstep); a fresh
//               state is written into the Measurement. Returns the cycle's LinkEvent bits.
//   send        the cycle's command
// Every call after the handshake is noexcept and allocation-free.

#include <cstdint>

#include "exoctl/device/clock.hpp"
#include "exoctl/device/link_monitor.hpp"
#include "exoctl/device/protocol.hpp"
#include "exoctl/step.hpp"

namespace exoctl::device {

/// What the newest state said of the device, for the log.
struct LinkStatus {
  std::uint32_t sequence = 0;  ///< the state's sequence number
  std::uint32_t status = 0;    ///< its status word (StatusBit)
  double round_trip = 0;       ///< s, the device's round trip of the period before it; NaN none
};

class Link {
 public:
  virtual ~Link() = default;
  virtual Description handshake(const Description& expected, double timeout_s) = 0;
  /// On `time`: the first state in hand, and when; false after `timeout_s` without one.
  virtual bool first_state(TimeSource& time, double timeout_s, timespec& arrived) noexcept = 0;
  virtual std::uint32_t read_cycle(const CycleTimes& cycle, Measurement& measurement) noexcept = 0;
  /// Whether a fresh state ever came.
  virtual bool has_state() const noexcept = 0;
  /// The cycle the newest state is due in (valid once has_state()).
  virtual std::uint32_t due_cycle() const noexcept = 0;
  /// More than the tolerance of silent cycles in a row, or a device gone (lockstep).
  virtual bool link_down() const noexcept = 0;
  virtual bool send(const CommandPacket& command) noexcept = 0;
  virtual const LinkCounters& counters() const noexcept = 0;
  virtual LinkStatus status() const noexcept = 0;
  /// Whether the link is the bus's time master (CanopenLink: its SYNC makes the devices sample):
  /// the first link's answer picks the wall-clock run's clock, SyncClock instead of PacedClock.
  virtual bool time_master() const noexcept { return false; }
  /// The fraction of the period a time master's cycle waits for its states (SyncClock).
  virtual double state_window() const noexcept { return 0.5; }
};

}  // namespace exoctl::device
