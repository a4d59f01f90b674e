// The runner against the device endpoint over the loopback: the handshake (a match runs, a
// mismatch is refused with its line), every command the device applies is the controller's
// answer to the state it sent, a silence brings the runner's hold within the link tolerance and
// the device's watchdog within its time, and neither side's cycle allocates.
#include <gtest/gtest.h>
#include <pthread.h>
#include <sched.h>

#include <algorithm>
#include <atomic>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <map>
#include <memory>
#include <optional>
#include <sstream>
#include <stdexcept>
#include <string>
#include <thread>
#include <vector>

#include "exoctl/device/endpoint.hpp"
#include "exoctl/device/runner.hpp"
#include "exoctl/device/udp.hpp"
#include "no_malloc.hpp"

namespace {

using namespace exoctl;
using namespace exoctl::device;

constexpr double kPeriod = 1e-3;
// Both loops run SCHED_FIFO where the process may (the test needs no privileges: elsewhere they
// run as ordinary threads), so that the machine's other work does not delay them.
constexpr int kPriority = 80;
const std::vector<int> kActuated{0, 1, 2,
                                 3};  // 5 joints, 4 actuators, 1 sensor: the L-Exos's shape

Description l_exos() { return describe("l-exos", 5, 4, 1, 1000000); }

// tau_a = 10 q_a + F_z: a torque that names the state it answers.
// With stall_at >= 0, its cycle answering state stall_at takes stall_s longer (once), and each
// later cycle then_each_s longer.
class EchoController : public Controller {
 public:
  int resets = 0;
  long stall_at = -1;
  double stall_s = 0, then_each_s = 0;
  double period() const noexcept override { return kPeriod; }
  void reset(const Measurement&) override { ++resets; }
  void compute(const Measurement& m, Eigen::Ref<Eigen::VectorXd> tau) noexcept override {
    for (Eigen::Index a = 0; a < tau.size(); ++a) tau[a] = 10.0 * m.q[a] + m.force(2, 0);
    if (stall_at >= 0 && std::lround(1000 * m.q[0]) == stall_at) {
      sleep_until(add_ns(monotonic_now(), std::llround(stall_s * 1e9)));
      stall_at = -1;
      stalled_ = true;
    } else if (stalled_ && then_each_s > 0) {
      sleep_until(add_ns(monotonic_now(), std::llround(then_each_s * 1e9)));
    }
  }
  void declare_channels(LogLayout&, const std::string&) const override {}

 private:
  bool stalled_ = false;
};

struct DeviceScript {
  int count_from = -1, count_to = -1;  // the periods the malloc counter covers
  double first_state_late =
      0;                 // s the first state goes out after its time (the others keep theirs)
  int stall_after = -1;  // the period after which the device stalls for stall_s
  double stall_s = 0;
};

// The device: a plant whose q_j = 0.001 k (k: the period) and F_z = 1, stepping the endpoint once
// per period; records the torque it applied in each period, the commands it had taken by its end,
// and how late that end was (s past the period's scheduled start, from a clock read just before
// the endpoint's own: at least as late as anything in the period).
class Device {
 public:
  Device(EndpointParams params, std::size_t periods)
      : endpoint_(socket_, std::move(params)),
        applied_(periods),
        commands_(periods),
        late_(periods) {}
  std::uint16_t port() const { return socket_.port(); }
  DeviceEndpoint& endpoint() { return endpoint_; }
  const std::vector<Eigen::VectorXd>& applied() const { return applied_; }
  const std::vector<std::uint64_t>& commands() const { return commands_; }
  const std::vector<double>& late() const { return late_; }
  void start(DeviceScript script = {}) {
    thread_ = std::thread([this, script] {
      const int count_from = script.count_from, count_to = script.count_to;
      sched_param realtime{};
      realtime.sched_priority = kPriority;
      ::pthread_setschedparam(::pthread_self(), SCHED_FIFO,
                              &realtime);  // as the runner, where permitted
      if (!endpoint_.accept(stop_)) return;
      Measurement m(5, 1, 4);
      m.force(2, 0) = 1.0;
      const timespec start = monotonic_now();
      endpoint_.reset(m);
      if (script.first_state_late > 0) {
        sleep_until(
            add_ns(monotonic_now(), std::llround((kPeriod + script.first_state_late) * 1e9)));
      }
      Eigen::VectorXd tau = Eigen::VectorXd::Zero(4);
      for (std::size_t k = 0; k < applied_.size(); ++k)
        applied_[k] = Eigen::VectorXd::Zero(4);  // preallocated
      std::optional<exoctl::testing::NoMallocScope> scope;
      for (std::size_t k = 0; k < applied_.size(); ++k) {
        if (static_cast<int>(k) == count_from) scope.emplace();
        if (static_cast<int>(k) == count_to) {
          allocations_ = scope->allocations();
          scope.reset();
        }
        m.q.setConstant(0.001 * static_cast<double>(k));
        endpoint_.compute(m, tau);
        applied_[k] = tau;
        commands_[k] = endpoint_.counters().commands;
        late_[k] = static_cast<double>(ns_between(start, monotonic_now())) * 1e-9 -
                   static_cast<double>(k + 1) * kPeriod;
        if (static_cast<int>(k) == script.stall_after)
          sleep_until(add_ns(monotonic_now(), std::llround(script.stall_s * 1e9)));
      }
    });
  }
  void join() {
    stop_.store(true);
    if (thread_.joinable()) thread_.join();
  }
  ~Device() { join(); }
  std::size_t allocations() const { return allocations_; }
  double pacing_late_max() const { return endpoint_.counters().pacing_late_max; }

 private:
  UdpSocket socket_;
  DeviceEndpoint endpoint_;
  std::vector<Eigen::VectorXd> applied_;
  std::vector<std::uint64_t> commands_;
  std::vector<double> late_;
  std::atomic<bool> stop_{false};
  std::thread thread_;
  std::size_t allocations_ = 99;
};

EndpointParams device_params() {
  EndpointParams p;
  p.description = l_exos();
  p.actuated = kActuated;
  p.hold_damping = Eigen::VectorXd::Constant(4, 2.0);
  return p;
}

// The device silent (sending no state) for `duration` s from device time `at`.
EndpointParams silent_device_params(double at, double duration) {
  EndpointParams p = device_params();
  p.link.drop_at = at;
  p.link.drop_duration = duration;
  return p;
}

// Keeps every CPU the test may run on out of idle while it lives (IdlePoller), so that a sleep
// returns within tens of microseconds, not the hundreds an idle vCPU's wake-up takes here.
class PollEveryCpu {
 public:
  PollEveryCpu() {
    cpu_set_t allowed;
    CPU_ZERO(&allowed);
    if (::sched_getaffinity(0, sizeof(allowed), &allowed) != 0) return;
    for (int cpu = 0; cpu < CPU_SETSIZE; ++cpu) {
      if (CPU_ISSET(cpu, &allowed)) pollers_.push_back(std::make_unique<IdlePoller>(cpu));
    }
  }

 private:
  std::vector<std::unique_ptr<IdlePoller>> pollers_;
};

RunnerParams runner_params() {
  RunnerParams p;
  p.period = kPeriod;
  p.realtime.priority = kPriority;  // where the process may not: a warning, and an ordinary thread
  p.realtime.lock_memory = false;
  return p;
}

// The controller's side: a runner connected to the device at `port` (the handshake in the
// constructor) driving EchoController.
struct ControllerSide {
  explicit ControllerSide(std::uint16_t port, RunnerParams params = runner_params(),
                          Description expected = l_exos())
      : runner(udp_links(port, params, expected), expected, kActuated, {"handle_sensor"}, params) {}
  static std::vector<std::unique_ptr<Link>> udp_links(std::uint16_t port, const RunnerParams& p,
                                                      const Description& expected) {
    UdpLinkParams link;
    link.port = port;
    link.tolerance_cycles = link_tolerance_cycles(p);
    std::vector<std::unique_ptr<Link>> links;
    links.push_back(std::make_unique<UdpLink>(
        link, Shape{expected.joints, expected.actuators, expected.sensors}));
    return links;
  }
  RunnerResult run(std::size_t cycles) {
    std::atomic<bool> stop{false};
    return runner.run(controller, cycles, stop);
  }
  // The log's column of each channel.
  std::map<std::string, int> columns() const {
    std::map<std::string, int> column;
    for (const auto& channel : runner.channels(controller)) column[channel.name] = channel.offset;
    return column;
  }
  DeviceRunner runner;
  EchoController controller;
};

// The longest the machine held either loop back, s: the runner's largest wake-up latency over
// `rows` of its log, and the device's largest pacing lateness. A stall of the machine (this VM's
// floor reaches 20 ms under load) is not the loop's doing; a test whose accounting a stall of
// that size breaks says so and skips, rather than fail on the machine.
double largest_stall(const DeviceRunner& runner, const Controller& controller, const Device& device,
                     Eigen::Index from_row = 0, Eigen::Index to_row = -1) {
  int column = -1;
  for (const auto& channel : runner.channels(controller)) {
    if (channel.name == "loop/wakeup_latency_us") column = channel.offset;
  }
  const Eigen::Index end = to_row < 0 ? runner.log().rows() : std::min(to_row, runner.log().rows());
  double runner_us = 0;
  for (Eigen::Index row = std::max<Eigen::Index>(from_row, 0); row < end; ++row) {
    runner_us = std::max(runner_us, runner.log()(row, column));
  }
  return std::max(runner_us * 1e-6, device.pacing_late_max());
}

// Each command lands in its period's window, but for a few at the machine's floor (a late
// wake-up): the device then keeps the last command it has. So period k applies the answer to
// state k, or to one older by less than the watchdog's 20 periods, never anything else.
// Before the runner's first command (the runner starts after the welcome) the device applies 0.
// Returns the periods that applied their own state's answer, and sets `first` to the first period
// with a command.
int periods_in_time(const Device& device, std::size_t& first) {
  const std::size_t periods = device.applied().size();
  first = 0;
  while (first < periods && device.applied()[first].isZero()) ++first;
  EXPECT_LT(first, 50u);
  int in_time = 0;
  for (std::size_t k = first; k < periods; ++k) {
    const Eigen::VectorXd& tau = device.applied()[k];
    int age = -1;
    for (int j = 0; j < 20 && j <= static_cast<int>(k); ++j) {
      const double answer =
          10.0 * 0.001 * static_cast<double>(k - static_cast<std::size_t>(j)) + 1.0;
      if ((tau.array() - answer).abs().maxCoeff() < 1e-12) {
        age = j;
        break;
      }
    }
    EXPECT_GE(age, 0) << "period " << k << " applied " << tau.transpose();
    in_time += age == 0;
  }
  return in_time;
}

TEST(DeviceLoop, EveryAppliedTorqueAnswersTheStateOfItsPeriodAndNeitherCycleAllocates) {
  const PollEveryCpu polling;
  const std::size_t periods = 400;
  Device device(device_params(), periods);
  device.start({100, 300});
  ControllerSide side(device.port());
  const RunnerResult result = side.run(periods);
  device.join();
  EXPECT_EQ(result.cycles, periods);
  EXPECT_EQ(side.controller.resets, 1);
  EXPECT_EQ(device.allocations(), 0u);  // the whole process over 200 periods of both loops
  if (const double stall = largest_stall(side.runner, side.controller, device); stall > 5e-3) {
    GTEST_SKIP() << "the machine stalled a loop for " << stall * 1e3 << " ms";
  }
  std::size_t first = 0;
  const int in_time = periods_in_time(device, first);
  EXPECT_GE(in_time, static_cast<int>(periods - first) / 2);  // a broken phase makes every one late
  const LinkCounters& link = side.runner.link();
  EXPECT_EQ(link.lost + link.corrupt + link.duplicated, 0u);
  // The runner takes the states from its first cycle on (none lost on the loopback; its first
  // cycle may read a few and use the newest), each once, and the device stops after its periods:
  // the last few may come after the runner's last cycle.
  const auto first_state =
      static_cast<std::size_t>(side.runner.log()(0, side.columns()["link/state_sequence"]));
  EXPECT_LT(first_state, 50u);
  EXPECT_LE(link.received, periods);
  EXPECT_GE(link.received + 5, periods - first_state);
  EXPECT_FALSE(result.link_lost);
  EXPECT_EQ(device.endpoint().counters().watchdog_cycles, 0u);
}

// In lockstep the device waits for each command and the runner for each tick: every period,
// from the first, applies the answer to its own state, whatever the machine's timing, and no
// state is lost, late or read twice.
TEST(DeviceLoop, InLockstepEveryPeriodAppliesTheAnswerToItsOwnStateAndNeitherSideAllocates) {
  const std::size_t periods = 400;
  EndpointParams params = device_params();
  params.description.flags = kLockstep;
  Device device(params, periods);
  device.start({100, 300});
  RunnerParams runner = runner_params();
  runner.lockstep = true;
  ControllerSide side(device.port(), runner);
  const RunnerResult result = side.run(periods);
  device.join();
  EXPECT_EQ(result.cycles, periods);
  EXPECT_EQ(device.allocations(), 0u);  // the whole process over 200 periods of both loops
  for (std::size_t k = 0; k < periods; ++k) {
    // tau_a = 10 q_a + F_z with q = 0.001 k and F_z = 1, as the controller computed it.
    const double expected = 10.0 * (0.001 * static_cast<double>(k)) + 1.0;
    EXPECT_EQ(device.applied()[k], Eigen::VectorXd::Constant(4, expected)) << "period " << k;
    EXPECT_EQ(
        side.runner.log()(static_cast<Eigen::Index>(k), side.columns()["link/state_sequence"]),
        static_cast<double>(k));
  }
  const LinkCounters& link = side.runner.link();
  EXPECT_EQ(link.received, periods);
  EXPECT_EQ(link.lost + link.late + link.corrupt + link.duplicated + link.reordered, 0u);
  const EndpointCounters& served = device.endpoint().counters();
  EXPECT_EQ(served.commands, periods);
  EXPECT_EQ(served.late_commands + served.watchdog_cycles + served.pacing_misses, 0u);
}

// The device's first state 0.7 periods late, the next on time: locked to the first, every cycle
// would wake after its state and answer after the device's window (half a period); the lock on
// the earliest reception brings the phase back within a few cycles.
TEST(DeviceLoop, AFirstStateComingLateDoesNotMakeEveryLaterCycleLate) {
  const PollEveryCpu polling;
  const std::size_t periods = 200;
  Device device(device_params(), periods);
  device.start({-1, -1, 0.7 * kPeriod});
  ControllerSide side(device.port());
  const RunnerResult result = side.run(periods);
  device.join();
  if (const double stall = largest_stall(side.runner, side.controller, device); stall > 5e-3) {
    GTEST_SKIP() << "the machine stalled a loop for " << stall * 1e3 << " ms";
  }
  std::size_t first = 0;
  const int in_time = periods_in_time(device, first);
  EXPECT_GE(in_time, static_cast<int>(periods - first) / 2);
  EXPECT_FALSE(result.link_lost);
}

// The whole machine stalls for about 15 ms (more than the link tolerance of 10 cycles): the
// runner's cycle answering state 100 sleeps 14.5 ms, the device 15 ms from the end of that
// period's window, so the runner resumes a millisecond before the device. Its late cycles then
// wait for each state up to a period (from waking, or past the deadline the cycle before waited
// out) and catch up as the device does: not a lost link. (Cycles run through at once would find
// nothing, and be 15 silent cycles.)
TEST(DeviceLoop, AStallOfTheWholeMachineIsNotALostLink) {
  const PollEveryCpu polling;
  const std::size_t periods = 200;
  Device device(device_params(), periods);
  device.start({-1, -1, 0, 100, 0.015});
  ControllerSide side(device.port());
  side.controller.stall_at = 100;
  side.controller.stall_s = 0.015 - 0.5 * kPeriod;
  const RunnerResult result = side.run(periods);
  device.join();
  if (const double stall = largest_stall(side.runner, side.controller, device);
      stall > 0.015 + 5e-3) {
    GTEST_SKIP() << "the machine stalled a loop for " << stall * 1e3
                 << " ms, the test's own 15 ms included";
  }
  EXPECT_FALSE(result.link_lost);
  EXPECT_EQ(side.runner.link().lost, 0u);
}

// The runner late (its controller stalls 3 periods at state 100, and each later cycle computes
// 0.6 of a period longer: a machine whose waits return late) while the device is silent for 12
// periods from about state 101. A late cycle (woken past a quarter period after its state was
// due) waits at least half a period from its waking, and here, where its compute is longer than
// the rest of a period, no longer: a silent one then takes about 1.1 periods, under the
// supervisor's overrun limit of 1.5 (a deadline a period past waking made each take 1.6, three in
// a row a safe stop), and not less than one (cycles run through at once would count a short
// silence as a long one). Each wait, as logged, is that deadline plus how late the wait returned,
// up to 0.9 ms here with idle vCPUs (docs/device-protocol.md), so every CPU is polled, and the
// least wait is asserted: one returning within a quarter period tells half a period from a period.
// The late silent cycles only: the machine also makes a state late now and then, and those
// silent cycles woke in time.
TEST(DeviceLoop, ALateRunnerFacingASilentDeviceKeepsItsPeriod) {
  const PollEveryCpu polling;
  const std::size_t periods = 200;
  Device device(silent_device_params(0.1015, 0.012), periods);
  device.start();
  ControllerSide side(device.port());
  side.controller.stall_at = 100;
  side.controller.stall_s = 3 * kPeriod;
  side.controller.then_each_s = 0.6 * kPeriod;
  const RunnerResult result = side.run(periods);
  device.join();
  if (device.pacing_late_max() > 1e-3) {
    GTEST_SKIP() << "the machine stalled the device for " << device.pacing_late_max() * 1e3
                 << " ms";
  }
  EXPECT_FALSE(result.link_lost);
  std::map<std::string, int> column = side.columns();
  const auto& log = side.runner.log();
  std::vector<double> waits;
  for (Eigen::Index row = 0; row < log.rows(); ++row) {
    const bool silent = static_cast<std::uint32_t>(log(row, column["link/events"])) & kLinkSilent;
    const bool late = log(row, column["loop/wakeup_latency_us"]) * 1e-6 > 0.5 * kPeriod;
    if (silent && late) waits.push_back(log(row, column["loop/wait_us"]) * 1e-6);
  }
  ASSERT_GE(waits.size(), 3u);
  const double least = *std::min_element(waits.begin(), waits.end());
  EXPECT_GE(least, 0.5 * kPeriod);
  EXPECT_LT(least, 0.75 * kPeriod);
}

TEST(DeviceLoop, TheLinkToleranceIsTheWholeCyclesOfItsTime) {
  RunnerParams p;
  p.period = 3e-4;
  EXPECT_EQ(link_tolerance_cycles(p), 33);  // the default 10 ms
  p.link_tolerance = 33 * 3e-4;             // just 33 periods (9.9 ms): 33, not 32 by rounding
  EXPECT_EQ(link_tolerance_cycles(p), 33);
  p.link_tolerance = 33 * 3e-4 - 1e-6;  // just under
  EXPECT_EQ(link_tolerance_cycles(p), 32);
  p.period = 1e-3;
  p.link_tolerance = 0.01;
  EXPECT_EQ(link_tolerance_cycles(p), 10);
}

TEST(DeviceLoop, AMismatchedControllerIsRefusedWithTheFirstDifferingField) {
  Device device(device_params(), 10);
  device.start();
  Description wrong = l_exos();
  wrong.period_ns = 300000;
  try {
    ControllerSide(device.port(), runner_params(), wrong).run(10);
    FAIL() << "no refusal";
  } catch (const std::runtime_error& e) {
    EXPECT_EQ(std::string(e.what()),
              "the device at 127.0.0.1:" + std::to_string(device.port()) +
                  " refused: the device's control period is 1000000 ns, the scenario's 300000 ns");
  }
}

TEST(DeviceLoop, NoDeviceIsOneLineAfterTheHandshakeTimeout) {
  UdpSocket nobody;  // a bound port where nothing answers
  RunnerParams p = runner_params();
  p.handshake_timeout = 0.2;
  try {
    ControllerSide(nobody.port(), p).run(10);
    FAIL() << "no timeout";
  } catch (const std::runtime_error& e) {
    EXPECT_EQ(std::string(e.what()), "no device answered at udp://127.0.0.1:" +
                                         std::to_string(nobody.port()) + " within 0.2 s");
  }
}

// A silence of 60 ms from device time 0.1 s: the runner's link is lost after its tolerance of
// silent cycles (10 at 1 ms) and it asks for the hold from then on; the device's watchdog holds
// 20 ms after the last command it heard.
TEST(DeviceLoop, ASilenceLosesTheLinkWithinItsToleranceAndTheDeviceWatchdogHolds) {
  const PollEveryCpu polling;
  const std::size_t periods = 300;
  Device device(silent_device_params(0.1, 0.06), periods);
  device.start();
  ControllerSide side(device.port());
  const RunnerResult result = side.run(periods);
  device.join();
  // A device that fell behind its schedule runs its silent periods faster than their time: by
  // more than a few ms, the silence would not be the one scripted.
  if (device.pacing_late_max() > 5e-3) {
    GTEST_SKIP() << "the machine stalled the device for " << device.pacing_late_max() * 1e3
                 << " ms";
  }
  ASSERT_TRUE(result.link_lost);
  // The silence starts with state 99 (device time 0.1 s): the runner's cycles from the one that
  // used state 98 are silent, and the 11th of them (more than the tolerance of 10) loses the link
  // and asks for the hold.
  std::map<std::string, int> column = side.columns();
  const auto& log = side.runner.log();
  auto events = [&](Eigen::Index row) {
    return static_cast<std::uint32_t>(log(row, column["link/events"]));
  };
  Eigen::Index lost = 0;
  while (lost < log.rows() && !(events(lost) & kLinkDown)) ++lost;
  ASSERT_LT(lost, log.rows());
  EXPECT_NEAR(result.link_lost_time, log(lost, column["time"]), 1e-12);
  ASSERT_GT(lost, 11);
  // The cycle accounting below is exact: a stall of the runner of more than half a period around
  // the silence's start shifts it.
  if (largest_stall(side.runner, side.controller, device, lost - 12, lost + 1) > 0.5 * kPeriod) {
    GTEST_SKIP() << "the machine stalled a loop for "
                 << largest_stall(side.runner, side.controller, device) * 1e3 << " ms";
  }
  EXPECT_EQ(log(lost - 11, column["link/state_sequence"]), 98.0);
  EXPECT_FALSE(events(lost - 11) & kLinkSilent);
  for (Eigen::Index row = lost - 10; row <= lost; ++row)
    EXPECT_TRUE(events(row) & kLinkSilent) << row;
  EXPECT_TRUE(events(lost) & kLinkDown);
  EXPECT_FALSE(events(lost - 1) & kLinkDown);
  EXPECT_EQ(log(lost, column["link/hold"]), 1.0);
  EXPECT_EQ(log(lost - 1, column["link/hold"]), 0.0);
  // The watchdog holds from the first period that checks, at its end, more than 20 ms after the
  // last command. That command came in period `last` (device time t: the answer to state 98, or
  // to 97 when that one missed its window), between its start and its end. So the watchdog's
  // device time is past t + 0.02 less how late its own period ended, and at most a period past
  // t + 0.02 plus how late period `last` ended. Checked once a period, the bounds are a period
  // wide: a watchdog of 21 ms failed them in 10 runs of 10, one of 19 ms in 1 of 10.
  const EndpointCounters& c = device.endpoint().counters();
  ASSERT_GT(c.watchdog_since, 0.0);
  const std::vector<std::uint64_t>& commands = device.commands();
  std::size_t last = 98;
  while (last > 0 && commands[last] == commands[last - 1]) --last;
  const double t = static_cast<double>(last + 1) * kPeriod;
  EXPECT_GE(t, 0.098);
  const auto watchdog_period =
      static_cast<std::size_t>(std::lround(c.watchdog_since / kPeriod)) - 1;
  EXPECT_GT(c.watchdog_since, t + 0.02 - device.late()[watchdog_period]);
  EXPECT_LE(c.watchdog_since, t + 0.02 + kPeriod + device.late()[last]);
  // After the silence the commands return, in mode hold: the device damps, -2 dq (dq = 0 here).
  const auto& applied = device.applied();
  EXPECT_EQ(applied.back(), Eigen::VectorXd::Zero(4)) << applied.back().transpose();
  EXPECT_EQ(log.rows(), static_cast<Eigen::Index>(periods));
}

// The threads of this process at SCHED_IDLE, with the CPUs each may run on (/proc's view).
std::vector<std::string> idle_threads() {
  std::vector<std::string> found;
  for (const auto& task : std::filesystem::directory_iterator("/proc/self/task")) {
    std::ifstream stat(task.path() / "stat");
    std::string line((std::istreambuf_iterator<char>(stat)), std::istreambuf_iterator<char>());
    const std::size_t comm_end = line.rfind(')');
    if (comm_end == std::string::npos) continue;  // a thread that ended while it was listed
    std::istringstream fields(line.substr(comm_end + 2));  // after "pid (comm) "
    std::string field;
    for (int i = 3; i <= 41 && fields >> field; ++i) {
    }
    if (field != std::to_string(SCHED_IDLE)) continue;  // field 41: the policy
    std::ifstream status(task.path() / "status");
    for (std::string entry; std::getline(status, entry);) {
      if (entry.rfind("Cpus_allowed_list:", 0) == 0)
        found.push_back(entry.substr(entry.find_first_not_of(" \t", 18)));
    }
  }
  return found;
}

TEST(IdlePoller, SpinsAtSchedIdlePinnedToItsCpuUntilStopped) {
  ASSERT_TRUE(idle_threads().empty());
  IdlePoller poller(0);
  EXPECT_EQ(poller.warning(), "");
  EXPECT_EQ(idle_threads(), std::vector<std::string>{"0"});
  poller.stop();
  EXPECT_TRUE(idle_threads().empty());
  poller.stop();  // again: nothing left to stop
}

TEST(IdlePoller, ACpuItMayNotRunOnIsOneLineAndNoThreadStays) {
  IdlePoller poller(1000);  // within a cpu_set_t, on no machine this runs on
  EXPECT_EQ(poller.warning(), "polling the idle CPU 1000 refused (Invalid argument)");
  EXPECT_TRUE(idle_threads().empty());
  EXPECT_THROW(IdlePoller(-1), std::invalid_argument);
}

TEST(DeviceLoop, PollingTheIdleCpuNeedsTheLoopsCpu) {
  UdpSocket nobody;
  RunnerParams p = runner_params();
  p.realtime.poll_idle = true;
  try {
    ControllerSide side(nobody.port(), p);
    FAIL() << "no refusal";
  } catch (const std::invalid_argument& e) {
    EXPECT_EQ(std::string(e.what()), "polling the idle CPU needs the loop's CPU (cpu >= 0)");
  }
  p.realtime.cpu = 0;  // with it, the loop runs as without, with no warning of the poller's
  Device device(device_params(), 50);
  device.start();
  ControllerSide side(device.port(), p);
  const RunnerResult result = side.run(50);
  device.join();
  EXPECT_EQ(result.cycles, 50u);
  EXPECT_EQ(result.realtime.warning.find("idle"), std::string::npos) << result.realtime.warning;
  EXPECT_TRUE(idle_threads().empty());  // stopped with the loop
}

}  // namespace
