#pragma once
// The real-time runner: one controller cycle per period against a device, over Links (link.hpp:
// the exoctl UDP protocol, a test's fake) and a Clock (clock.hpp: the wall clock, or lockstep).
//
//   run          the handshake of every link (docs/device-protocol.md), last before the first
//                cycle (the device's clock and watchdog start at its welcome): a refusal, a
//                mismatch or no answer is one line (std::runtime_error) and nothing runs. Then one
//                real-time thread (SCHED_FIFO at a configurable priority, pinned to a configurable
//                CPU, memory locked; when the process may not have one of these, one warning line
//                and the loop runs without it, recorded in RealTimeStatus) runs the cycles:
//                  the clock begins the cycle -> each link reads its part of the Measurement (a
//                  silent cycle holds the last) -> SupervisedStep (controller -> supervisor) ->
//                  the command, on the first link
//                Each cycle's row goes through a lock-free ring (RowRing) to a logger thread;
//                a full ring drops the row and counts it, it never blocks the loop.
// Timing per cycle, in the log: wake-up latency (woken minus scheduled), the wait for the state,
// compute (state in hand to command encoded: exoctl's own work: controller, supervisor, codec),
// the send (the kernel's), and a deadline miss (the command left after the cycle's scheduled end).
// In lockstep (RunnerParams::lockstep, the device's --lockstep) a cycle waits for the device's
// tick, its time is its state's, and it never misses a deadline: the log is the in-process run's.
// The link: silent cycles in a row for more than link_tolerance (the cycles of that many seconds,
// floor) is a lost link (Franka's rule of consecutive lost packets, in time). From then on
// every command asks for the device's own damped hold (mode hold), and the supervisor, whose
// stale-sample tolerance is the link's, is in its safe stop. A stop request (Ctrl-C) sends hold
// commands for stop_cycles cycles, then the loop ends.
// In the cycle: no heap, no lock, no exception, no file system (the malloc counter's test).

#include <Eigen/Core>
#include <atomic>
#include <cmath>
#include <cstdint>
#include <memory>
#include <string>
#include <thread>
#include <vector>

#include "exoctl/device/clock.hpp"
#include "exoctl/device/link.hpp"
#include "exoctl/device/protocol.hpp"
#include "exoctl/device/row_ring.hpp"
#include "exoctl/log_layout.hpp"
#include "exoctl/step.hpp"

namespace exoctl::device {

struct RealTimeParams {
  int priority = 80;        ///< SCHED_FIFO priority 1..99; 0: an ordinary thread
  int cpu = -1;             ///< the CPU the loop is pinned to; -1: not pinned
  bool lock_memory = true;  ///< mlockall(MCL_CURRENT | MCL_FUTURE)
  bool poll_idle =
      false;  ///< keep `cpu` out of idle while the loop runs (IdlePoller); needs cpu >= 0
};

/// What the loop got of what it asked for.
struct RealTimeStatus {
  bool realtime = false, pinned = false, memory_locked = false;
  std::string warning;  ///< one line per refusal, empty when all was granted
};

/// Asks for what `p` names: mlockall for the process, pinning and SCHED_FIFO for the calling
/// thread. What is refused is a warning, and the thread runs without it. The runner's loop thread
/// and the device sim's loop (exoctl device sim) both enter real time through this.
RealTimeStatus enter_realtime(const RealTimeParams& p) noexcept;

/// Keeps one CPU out of idle while it lives: a thread pinned to it at SCHED_IDLE that spins on
/// the pause instruction, so it runs only when nothing else wants the CPU and gives way to the
/// loop at once. The user-space form, for one CPU, of the kernel's idle=poll. On this VM a CPU
/// that idles halts its vCPU, and a loop that slept came back late and with cold caches:
/// cyclictest's p99.9 was 330-1,058 us idling and 35-138 us polled, a 3.3 us computation's p99.9
/// after each sleep 34-48 us and 14-33 us (benchmarks/machine_floor.py). It costs the CPU's
/// power, and on a hyperthreaded core part of its sibling's speed.
class IdlePoller {
 public:
  explicit IdlePoller(int cpu);  ///< std::invalid_argument for cpu < 0
  ~IdlePoller() { stop(); }
  IdlePoller(const IdlePoller&) = delete;
  IdlePoller& operator=(const IdlePoller&) = delete;
  /// What was refused (pinning, SCHED_IDLE, the thread), as one line; empty: it polls.
  const std::string& warning() const noexcept { return warning_; }
  void stop() noexcept;  ///< ends the polling (the destructor's; idempotent)

 private:
  std::atomic<bool> stop_{false};
  std::thread thread_;
  std::string warning_;
};

struct RunnerParams {
  double period = 0;  ///< s, > 0: the device's and the controller's
  RealTimeParams realtime;
  double link_tolerance = 0.01;    ///< s of silent cycles tolerated before the link is lost, >= 0
  double handshake_timeout = 2.0;  ///< s to wait for the welcome, and for the first state
  int stop_cycles = 10;            ///< hold cycles sent after a stop request before the loop ends
  std::size_t ring_rows = 16384;   ///< rows the ring holds for the logger thread
  bool lockstep = false;  ///< the device's ticks pace the loop, with no wall clock (LockstepClock)
};

/// The silent cycles p.link_tolerance tolerates at p.period (the whole cycles of it).
inline int link_tolerance_cycles(const RunnerParams& p) noexcept {
  return static_cast<int>(p.link_tolerance / p.period + 1e-6);
}

struct RunnerResult {
  std::size_t cycles = 0;      ///< cycles run (the log's rows, with the dropped ones zero)
  bool stopped = false;        ///< ended by a stop request
  bool link_lost = false;      ///< the link was lost in the run
  double link_lost_time = -1;  ///< s since the first cycle, -1: never
  std::uint64_t ring_overflows = 0;
  std::uint64_t sent = 0;  ///< commands sent
  RealTimeStatus realtime;
};

class DeviceRunner {
 public:
  /// A runner over `links` (the first paces the loop and takes the command) for the device
  /// described by `expected` (checked by each link's handshake in run(); lockstep is added from
  /// params); the sensors' names are only for the log. Throws std::invalid_argument on a bad
  /// parameter.
  DeviceRunner(std::vector<std::unique_ptr<Link>> links, Description expected,
               std::vector<int> actuated, std::vector<std::string> sensor_names,
               RunnerParams params);
  DeviceRunner(const DeviceRunner&) = delete;
  DeviceRunner& operator=(const DeviceRunner&) = delete;

  /// Puts the supervisor between the controller and the device (SupervisedStep::set_supervisor).
  void set_supervisor(SafetySupervisor supervisor, pinocchio::Model robot,
                      std::vector<std::string> sensor_frames);

  /// The handshake, then `cycles` cycles of `controller` (or fewer: a stop request); `stop` is
  /// polled once a cycle (a signal handler may set it). Throws std::runtime_error (one line) on a
  /// refusal, a mismatch or no answer. On the wall clock (PacedClock over CLOCK_MONOTONIC), or in
  /// lockstep as params.lockstep says.
  RunnerResult run(Controller& controller, std::size_t cycles, const std::atomic<bool>& stop);
  /// The same on `clock` (a test's fake time), on the calling thread, without real-time requests.
  RunnerResult run(Controller& controller, std::size_t cycles, const std::atomic<bool>& stop,
                   Clock& clock);

  /// The log's channels: the step's, the measured wrenches, loop/* and link/*.
  std::vector<LogLayout::Channel> channels(const Controller& controller) const;
  /// cycles x width, row-major, one row per cycle of the last run.
  const Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>& log() const {
    return log_;
  }
  /// The first link's counters.
  const LinkCounters& link() const noexcept { return links_.front()->counters(); }
  /// Link i (0: the pacing one), in the order given.
  const Link& link_at(std::size_t i) const { return *links_.at(i); }
  std::size_t link_count() const noexcept { return links_.size(); }
  const Description& device() const noexcept { return device_; }
  /// The supervisor's state (its fault ring), nullptr without a supervisor.
  const SafetyState* safety_state() const noexcept { return step_.safety_state(); }

 private:
  LogLayout layout(const Controller& controller) const;
  void handshake();
  // The run with its logger thread; `body` runs the handshake and the loop.
  template <typename Body>
  RunnerResult logged_run(const LogLayout& layout, std::size_t cycles, RunnerResult& result,
                          Body body);
  // The loop, on the real-time thread.
  void loop(Controller& controller, const LogLayout& layout, std::size_t cycles,
            const std::atomic<bool>& stop, Clock& clock, RowRing& ring,
            RunnerResult& result) noexcept;

  RunnerParams p_;
  std::vector<std::unique_ptr<Link>> links_;
  Description expected_, device_;
  Shape shape_;
  std::vector<std::string> sensor_names_;
  SupervisedStep step_;
  Measurement measurement_;
  CommandPacket command_;
  std::uint64_t sensor_counter_ = 0;
  // The cycle's values for the log.
  double cycle_time_ = 0, wakeup_latency_us_ = 0, wait_us_ = 0, compute_us_ = 0,
         compute_cpu_us_ = 0, send_us_ = 0, deadline_miss_ = 0;
  double link_events_ = 0, state_sequence_ = 0, device_status_ = 0, device_round_trip_us_ = NAN,
         hold_ = 0;
  Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor> log_;
};

}  // namespace exoctl::device
