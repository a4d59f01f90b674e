// The runner's loop against a fake link on a fake clock (libfranka's pattern: ControlLoop over a
// fake RobotControl): the deadline bookkeeping, the catch-up after a stall, a silence, a second
// link's part of the Measurement. Nothing here reads the machine's clock, so every value is exact.
#include <gtest/gtest.h>

#include <atomic>
#include <map>
#include <memory>
#include <string>
#include <vector>

#include "exoctl/device/runner.hpp"

namespace {

using namespace exoctl;
using namespace exoctl::device;

constexpr std::int64_t kPeriodNs = 1000000;  // 1 ms
constexpr double kPeriodUs = 1000.0;

// Time that moves only when the loop sleeps or a test says so.
class FakeTime : public TimeSource {
 public:
  timespec now() noexcept override { return now_; }
  void sleep_until(const timespec& deadline) noexcept override {
    if (after(deadline, now_)) now_ = deadline;
  }
  void advance(std::int64_t ns) noexcept { now_ = add_ns(now_, ns); }
  timespec at(std::int64_t ns) const noexcept { return add_ns(origin_, ns); }

 private:
  timespec origin_{1000, 0};
  timespec now_{1000, 0};
};

// A device whose state k (q = 0.001 k, F_z = `force_base` + k) is there from `arrival_ns[k]`
// after the fake time's origin, or never (< 0: lost). Fills what it carries: with `joints` the
// joint part (q, dq, time), else only the force.
class FakeLink : public Link {
 public:
  FakeLink(FakeTime& time, std::vector<std::int64_t> arrival_ns, bool joints, double force_base)
      : time_(time),
        arrival_(std::move(arrival_ns)),
        joints_(joints),
        force_base_(force_base),
        monitor_(10) {}
  Description handshake(const Description& expected, double) override { return expected; }
  bool first_state(TimeSource&, double, timespec& arrived) noexcept override {
    time_.sleep_until(time_.at(arrival_.front()));
    arrived = time_.now();
    return true;
  }
  std::uint32_t read_cycle(const CycleTimes& cycle, Measurement& m) noexcept override {
    bool fresh = false;
    for (;;) {
      // Every state there by now; stop once the newest is this cycle's or a later one's.
      while (next_ < arrival_.size() &&
             (arrival_[next_] < 0 || !after(time_.at(arrival_[next_]), time_.now()))) {
        if (arrival_[next_] >= 0) {
          monitor_.on_state(static_cast<std::uint32_t>(next_), false);
          newest_ = static_cast<std::int64_t>(next_);
          fresh = true;
        }
        ++next_;
      }
      if (newest_ >= static_cast<std::int64_t>(cycle.k)) break;
      // Wait for the next one that comes, up to the deadline.
      std::size_t coming = next_;
      while (coming < arrival_.size() && arrival_[coming] < 0) ++coming;
      if (coming == arrival_.size() || after(time_.at(arrival_[coming]), cycle.deadline)) {
        time_.sleep_until(cycle.deadline);
        break;
      }
      time_.sleep_until(time_.at(arrival_[coming]));
    }
    in_hand_ = newest_ >= static_cast<std::int64_t>(cycle.k);
    const std::uint32_t events = monitor_.end_cycle(in_hand_ && !fresh);
    if (newest_ >= 0 && (fresh || in_hand_)) {
      const double k = static_cast<double>(newest_);
      if (joints_) {
        m.time = k * 1e-3;
        m.q.setConstant(0.001 * k);
        m.dq.setZero();
      }
      m.force(2, 0) = force_base_ + k;
    }
    return events;
  }
  bool has_state() const noexcept override { return newest_ >= 0; }
  std::uint32_t due_cycle() const noexcept override { return static_cast<std::uint32_t>(newest_); }
  bool link_down() const noexcept override { return monitor_.link_down(); }
  bool send(const CommandPacket& command) noexcept override {
    sent_.push_back(command.mode == CommandMode::hold ? -1.0 : command.tau[0]);
    return true;
  }
  const LinkCounters& counters() const noexcept override { return monitor_.counters(); }
  LinkStatus status() const noexcept override {
    return {static_cast<std::uint32_t>(newest_), 0, 0.0};
  }
  std::vector<double> sent_;  // tau[0] of each command, -1 for a hold

 private:
  FakeTime& time_;
  std::vector<std::int64_t> arrival_;
  bool joints_;
  double force_base_;
  LinkMonitor monitor_;
  std::size_t next_ = 0;
  std::int64_t newest_ = -1;
  bool in_hand_ = false;
};

// tau_a = 10 q_a + F_z; in its cycle answering state `stall_at` the fake time runs on `stall_ns`.
class Echo : public Controller {
 public:
  explicit Echo(FakeTime& time) : time_(time) {}
  long stall_at = -1;
  std::int64_t stall_ns = 0;
  double period_s = 1e-3;  // the Loop's runner's
  double period() const noexcept override { return period_s; }
  void reset(const Measurement&) override {}
  void compute(const Measurement& m, Eigen::Ref<Eigen::VectorXd> tau) noexcept override {
    for (Eigen::Index a = 0; a < tau.size(); ++a) tau[a] = 10.0 * m.q[a] + m.force(2, 0);
    if (std::lround(1000 * m.q[0]) == stall_at) time_.advance(stall_ns);
  }
  void declare_channels(LogLayout&, const std::string&) const override {}

 private:
  FakeTime& time_;
};

std::vector<std::int64_t> on_time(std::size_t states) {
  std::vector<std::int64_t> arrival(states);
  for (std::size_t k = 0; k < states; ++k) arrival[k] = static_cast<std::int64_t>(k) * kPeriodNs;
  return arrival;
}

struct FakeLoop {
  explicit FakeLoop(std::vector<std::int64_t> arrival,
                    std::vector<std::int64_t> sensor_arrival = {}) {
    auto drives = std::make_unique<FakeLink>(time, std::move(arrival), true, 1.0);
    link = drives.get();
    std::vector<std::unique_ptr<Link>> links;
    links.push_back(std::move(drives));
    if (!sensor_arrival.empty()) {
      auto sensor = std::make_unique<FakeLink>(time, std::move(sensor_arrival), false, 100.0);
      links.push_back(std::move(sensor));
    }
    RunnerParams p;
    p.period = 1e-3;
    p.realtime.priority = 0;
    p.realtime.lock_memory = false;
    runner = std::make_unique<DeviceRunner>(std::move(links), describe("l-exos", 5, 4, 1, 1000000),
                                            std::vector<int>{0, 1, 2, 3},
                                            std::vector<std::string>{"handle_sensor"}, p);
  }
  RunnerResult run(std::size_t cycles) {
    PacedClock clock(time, kPeriodNs);
    std::atomic<bool> stop{false};
    return runner->run(controller, cycles, stop, clock);
  }
  double at(std::size_t k, const std::string& channel) const {
    for (const auto& c : runner->channels(controller)) {
      if (c.name == channel) return runner->log()(static_cast<Eigen::Index>(k), c.offset);
    }
    ADD_FAILURE() << "no channel " << channel;
    return 0;
  }
  FakeTime time;
  Echo controller{time};
  FakeLink* link = nullptr;
  std::unique_ptr<DeviceRunner> runner;
};

TEST(RunnerLoop, OnTimeStatesAreAwaitedAQuarterPeriodAndEveryCycleAnswersItsOwn) {
  FakeLoop loop(on_time(50));
  const RunnerResult result = loop.run(50);
  ASSERT_EQ(result.cycles, 50u);
  EXPECT_EQ(result.sent, 50u);
  EXPECT_FALSE(result.link_lost);
  for (std::size_t k = 1; k < 50; ++k) {
    // Scheduled a quarter period before its state is due, woken on time, its state a quarter in.
    EXPECT_EQ(loop.at(k, "loop/wakeup_latency_us"), 0.0) << k;
    EXPECT_EQ(loop.at(k, "loop/wait_us"), kPeriodUs / 4) << k;
    EXPECT_EQ(loop.at(k, "loop/deadline_miss"), 0.0) << k;
    EXPECT_EQ(loop.at(k, "link/state_sequence"), static_cast<double>(k)) << k;
    EXPECT_DOUBLE_EQ(loop.at(k, "time"), 1e-3 * static_cast<double>(k)) << k;  // since the origin
    EXPECT_DOUBLE_EQ(loop.link->sent_[k], 10.0 * 0.001 * static_cast<double>(k) + 1.0 + k) << k;
  }
}

// The loop meets the controller before the handshake: a controller built for another period
// than the runner's is refused in one line, and nothing is sent.
TEST(RunnerLoop, AControllerOfAnotherPeriodIsRefusedBeforeTheHandshake) {
  FakeLoop loop(on_time(5));
  loop.controller.period_s = 2e-3;
  try {
    loop.run(5);
    ADD_FAILURE() << "a 2 ms controller ran in a 1 ms loop";
  } catch (const std::invalid_argument& e) {
    EXPECT_STREQ(e.what(),
                 "the controller was built for a period of 0.002 s, the loop runs every "
                 "0.001 s");
  }
  EXPECT_TRUE(loop.link->sent_.empty());
  loop.controller.period_s = 1e-3;
  EXPECT_EQ(loop.run(5).cycles, 5u);
}

TEST(RunnerLoop, AfterAStallTheCyclesCatchUpOnTheStatesInHandWithoutWaiting) {
  // Cycle 10's compute takes 5 periods: state 10 came at 10 P, so the command leaves at 15 P.
  FakeLoop loop(on_time(40));
  loop.controller.stall_at = 10;
  loop.controller.stall_ns = 5 * kPeriodNs;
  ASSERT_EQ(loop.run(40).cycles, 40u);
  // Cycle k is scheduled at k P - P/4: cycles 11-15 wake at 15 P, late by 4.25 ... 0.25 periods,
  // none silent: cycle 11 reads states 11-15 (there since k P <= 15 P) and uses the newest, which
  // cycles 12-15 have in hand; cycle 16 is on time again.
  const double late[] = {4.25, 3.25, 2.25, 1.25, 0.25, 0.0};
  for (std::size_t i = 0; i < 6; ++i) {
    const std::size_t k = 11 + i;
    EXPECT_DOUBLE_EQ(loop.at(k, "loop/wakeup_latency_us"), late[i] * kPeriodUs) << k;
    EXPECT_EQ(loop.at(k, "link/state_sequence"), k <= 15 ? 15.0 : static_cast<double>(k)) << k;
    EXPECT_EQ(static_cast<std::uint32_t>(loop.at(k, "link/events")) & kLinkSilent, 0u) << k;
  }
  for (std::size_t k = 11; k <= 15; ++k) EXPECT_EQ(loop.at(k, "loop/wait_us"), 0.0) << k;
  // The command left after its cycle's end (scheduled + P) in cycles 10-14, not from 15 on.
  for (std::size_t k = 0; k < 40; ++k) {
    EXPECT_EQ(loop.at(k, "loop/deadline_miss"), k >= 10 && k <= 14 ? 1.0 : 0.0) << k;
  }
  EXPECT_EQ(loop.link->counters().received, 40u);
}

TEST(RunnerLoop, ASilenceLosesTheLinkOnItsEleventhCycleAndEachSilentCycleTakesAPeriod) {
  std::vector<std::int64_t> arrival = on_time(60);
  for (std::size_t k = 20; k < 40; ++k) arrival[k] = -1;  // the device silent for 20 periods
  FakeLoop loop(arrival);
  const RunnerResult result = loop.run(60);
  ASSERT_EQ(result.cycles, 60u);
  EXPECT_TRUE(result.link_lost);
  // Tolerance 10: cycles 20-29 are silent within it, cycle 30 is the 11th. Its time stamp is
  // since the schedule's origin: 30 P, and 1e-4 P for each of the 10 silent cycles before it, in
  // which the phase lock followed a device clock that might be slower (nothing bounded it).
  EXPECT_NEAR(result.link_lost_time, 0.030 + 10 * 1e-7, 1e-12);
  for (std::size_t k = 20; k < 40; ++k) {
    EXPECT_NE(static_cast<std::uint32_t>(loop.at(k, "link/events")) & kLinkSilent, 0u) << k;
    EXPECT_EQ(loop.at(k, "loop/wait_us"), kPeriodUs / 2) << k;  // to its deadline, no longer
    EXPECT_EQ(loop.at(k, "loop/wakeup_latency_us"), 0.0) << k;
  }
  for (std::size_t k = 0; k < 60; ++k) {
    EXPECT_EQ(loop.at(k, "link/hold"), k >= 30 ? 1.0 : 0.0) << k;  // the hold from the loss on
    EXPECT_EQ(loop.link->sent_[k] == -1.0, k >= 30) << k;
  }
  EXPECT_EQ(loop.link->counters().lost, 20u);  // the gap, counted when state 40 came
}

TEST(RunnerLoop, ASecondLinkFillsItsPartOfTheMeasurement) {
  // The drives on one link (q), the force sensor on another (F_z = 100 + k), each on time.
  FakeLoop loop(on_time(20), on_time(20));
  ASSERT_EQ(loop.run(20).cycles, 20u);
  for (std::size_t k = 1; k < 20; ++k) {
    EXPECT_DOUBLE_EQ(loop.link->sent_[k], 10.0 * 0.001 * static_cast<double>(k) + 100.0 + k) << k;
  }
}

}  // namespace
