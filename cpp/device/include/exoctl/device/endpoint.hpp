#pragma once
// The device side of the protocol as a Controller: a loop that produces measurements and applies
// torques (the MuJoCo simulation) becomes a device a runner can drive over UDP.
//
//   accept()   waits for a controller's hello; a description that differs from the device's is
//              refused with the one-line reason (mismatch()) and the device waits on; a matching
//              one is welcomed, and the device's clock starts (device time 0 at the welcome).
//   compute()  one period, paced to the wall clock: at welcome + (k + 1) periods it sends state
//              k (the measurement), then waits for the command answering it until
//              command_window of the period has passed; the newest valid command is applied
//              (one arriving later is late, counted, and applied from the next period on). A
//              period that starts after its send time is a pacing miss (the plant ran slower
//              than the wall clock), counted with its lateness.
//   watchdog   with no valid command for `watchdog` seconds, or a command in mode hold, the
//              device applies its own damped hold, tau = -hold_damping dq per actuator, and sets
//              status bit 0 (watchdog) until valid torque commands return.
//   lockstep   with kLockstep in its description the device keeps no wall clock: each period
//              sends state k (or nothing, as the faults say), then the tick k, and waits for the
//              command of the controller's cycle k however long it takes (up to `give_up` s: then
//              the controller is gone, and the rest runs in hold); its time, its watchdog and its
//              faults' times are the plant's periods. The delay fault has no meaning there.
//   link faults (LinkFaults) act on the states it sends, from one seeded generator: loss,
//              duplication, reordering (the packet is sent after the next one), one flipped bit
//              (corrupt), a delay before sending, and a silence in both directions for a span of
//              the device's time.
// compute() is noexcept and allocation-free; accept() may allocate and throw.

#include <Eigen/Core>
#include <atomic>
#include <cmath>
#include <cstdint>
#include <random>
#include <string>
#include <vector>

#include "exoctl/device/protocol.hpp"
#include "exoctl/device/udp.hpp"
#include "exoctl/step.hpp"

namespace exoctl::device {

struct LinkFaults {
  double loss = 0, duplicate = 0, reorder = 0, corrupt = 0;  ///< probability per state packet
  double delay = 0;          ///< s before each state is sent, < command_window x period
  double drop_at = -1;       ///< device time of a silence, s; < 0: none
  double drop_duration = 0;  ///< s
  std::uint64_t seed = 0;
};

struct EndpointParams {
  Description description;       ///< the device's robot, shape and period
  std::vector<int> actuated;     ///< the joint of each actuator (measurement order)
  double watchdog = 0.02;        ///< s without a valid command before the damped hold, > 0
  Eigen::VectorXd hold_damping;  ///< per actuator, N m s/rad, >= 0
  double command_window = 0.5;  ///< fraction of the period the device waits for the command, (0, 1)
  double give_up =
      kLockstepGiveUp;  ///< s a lockstep device waits for a command before the controller is gone
  LinkFaults link;
};

/// What the device saw over a session.
struct EndpointCounters {
  std::uint64_t states_sent = 0;  ///< datagrams, duplicates included
  std::uint64_t states_dropped = 0, states_duplicated = 0, states_held_back = 0,
                states_corrupted = 0;  ///< injected
  std::uint64_t commands = 0, late_commands = 0, corrupt_commands = 0;
  std::uint64_t pacing_misses = 0;
  double pacing_late_max = 0;         ///< s
  std::uint64_t watchdog_cycles = 0;  ///< periods in the watchdog's hold
  double watchdog_since = -1;         ///< device time the first watchdog hold began, s; -1: never
};

class DeviceEndpoint : public Controller {
 public:
  /// Throws std::invalid_argument on inconsistent parameters.
  DeviceEndpoint(UdpSocket& socket, EndpointParams params);

  /// Waits for a controller (see above) until `stop`; true when a session starts.
  bool accept(const std::atomic<bool>& stop);
  /// After accept(): its controller's address.
  const std::string& peer() const noexcept { return peer_; }

  /// The described period: the plant's loop must run at it.
  double period() const noexcept override { return static_cast<double>(period_ns_) * 1e-9; }
  void reset(const Measurement& measurement) override;
  void compute(const Measurement& measurement, Eigen::Ref<Eigen::VectorXd> tau) noexcept override;
  /// Channels device/status, device/round_trip_us (NaN: no answer in the window),
  /// device/pacing_late_us, device/injected (bit 0 lost, 1 duplicated, 2 held back, 3 corrupt,
  /// 4 silent); the prefix is not used: these are the device's, not a controller's.
  void declare_channels(LogLayout& layout, const std::string& prefix) const override;

  /// Stops pacing (the rest of the session runs as fast as the plant can, in hold).
  void stop() noexcept { stopping_ = true; }
  /// stop() once `flag` is set (polled each period; a signal handler may set it).
  void watch(const std::atomic<bool>& flag) noexcept { watched_ = &flag; }
  const EndpointCounters& counters() const noexcept { return counters_; }

 private:
  void send_state(const std::uint8_t* bytes, std::size_t size) noexcept;
  // Takes waiting commands; true when one answers `sequence`.
  bool take_commands(std::uint32_t sequence) noexcept;
  // Lockstep: waits for the controller's command of cycle k; false when it is gone.
  bool await_command(std::uint32_t k, bool apply) noexcept;
  // One waiting datagram: 1 a valid command (in incoming_, applied when `apply`), 0 another, -1
  // none.
  int take_one(bool apply) noexcept;
  // Nanoseconds since the last valid command: wall time, or the plant's periods in lockstep.
  std::int64_t since_command_ns(std::uint32_t k) const noexcept;

  UdpSocket& socket_;
  EndpointParams p_;
  Shape shape_;
  std::string peer_;
  std::int64_t period_ns_ = 0;
  timespec start_{};
  std::uint32_t cycle_ = 0;
  std::mt19937_64 rng_;
  std::uniform_real_distribution<double> uniform_{0.0, 1.0};
  StatePacket state_;
  CommandPacket incoming_;
  std::vector<std::uint8_t> state_bytes_, held_bytes_, command_bytes_;
  bool holding_back_ = false;  // held_bytes_ waits to be sent after the next state
  Eigen::VectorXd tau_;        // the command in effect
  bool hold_mode_ = false;     // it asks for the hold
  timespec last_command_{};
  std::uint32_t last_command_cycle_ = 0;  // lockstep: the period of the last valid command
  bool lockstep_ = false;
  bool stopping_ = false;
  const std::atomic<bool>* watched_ = nullptr;
  EndpointCounters counters_;
  // For the log.
  double status_ = 0, round_trip_us_ = NAN, pacing_late_us_ = 0, injected_ = 0;
};

}  // namespace exoctl::device
