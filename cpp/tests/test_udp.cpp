// The UDP transport on the loopback against a scripted fake device (a thread answering each
// command with its cycle's datagrams): each link fault kind is reported by LinkMonitor in the
// cycle it happens, the newest fresh state is the one kept, and the controller's cycle
// (send, read_cycle) allocates nothing.
#include <gtest/gtest.h>

#include <atomic>
#include <chrono>
#include <system_error>
#include <thread>
#include <vector>

#include "exoctl/device/link_monitor.hpp"
#include "exoctl/device/protocol.hpp"
#include "exoctl/device/udp.hpp"
#include "no_malloc.hpp"

namespace {

using namespace exoctl::device;

const Shape kLExosShape{5, 4, 1};  // the L-Exos

// One datagram the fake device sends.
struct Datagram {
  enum Kind { state, flipped_bit, oversize, wrong_type } kind = state;
  std::uint32_t sequence = 0;
};

struct Cycle {
  std::vector<Datagram> datagrams;
  int delay_ms = 0;  // before sending; the controller then waits inside read_cycle
  std::vector<Datagram> after_delay = {};  // sent delay_ms after `datagrams` (which go at once)
};

// Answers the command of cycle k (its sequence number) with script[k]'s datagrams, then counts
// the cycle answered. Everything is preallocated: the controller's no-malloc scope covers the
// whole process.
class FakeDevice {
 public:
  explicit FakeDevice(std::vector<Cycle> script)
      : script_(std::move(script)),
        state_(make_state(kLExosShape)),
        command_(make_command(kLExosShape)),
        out_(state_bytes(kLExosShape) + 8),
        in_(command_bytes(kLExosShape)) {}

  UdpSocket& socket() { return socket_; }
  int answered() const { return answered_.load(); }
  // Returns once the thread runs: its start allocates (under ASan, pthread_getattr_np in ASan's
  // thread set-up), which must not land in the controller's first no-malloc scope.
  void start() {
    thread_ = std::thread([this] {
      running_.store(true);
      run();
    });
    while (!running_.load()) std::this_thread::yield();
  }
  void stop() {
    stop_.store(true);
    if (thread_.joinable()) thread_.join();
  }
  ~FakeDevice() { stop(); }

 private:
  void run() {
    while (!stop_.load()) {
      if (!socket_.wait_readable(add_ns(monotonic_now(), 20'000'000))) continue;
      std::size_t size = 0;
      if (socket_.receive(in_.data(), in_.size(), size) != UdpSocket::Receive::datagram ||
          decode_command(in_.data(), size, kLExosShape, command_) != DecodeError::none) {
        continue;
      }
      const Cycle& cycle = script_[command_.sequence];
      const bool split = !cycle.after_delay.empty();
      if (split)
        for (const Datagram& d : cycle.datagrams) send(d);
      if (cycle.delay_ms > 0)
        std::this_thread::sleep_for(std::chrono::milliseconds(cycle.delay_ms));
      for (const Datagram& d : split ? cycle.after_delay : cycle.datagrams) send(d);
      answered_.store(static_cast<int>(command_.sequence) + 1);
    }
  }

  void send(const Datagram& d) {
    state_.sequence = d.sequence;
    state_.q[0] = 1e-3 * d.sequence;  // tells the kept state apart
    std::size_t size = encode_state(state_, kLExosShape, out_.data());
    if (d.kind == Datagram::flipped_bit) out_[40] ^= 0x08;
    if (d.kind == Datagram::oversize) size += 8;
    if (d.kind == Datagram::wrong_type) size = encode_command(command_, kLExosShape, out_.data());
    socket_.send(out_.data(), size);
  }

  UdpSocket socket_;
  std::vector<Cycle> script_;
  StatePacket state_;
  CommandPacket command_;
  std::vector<std::uint8_t> out_, in_;
  std::atomic<int> answered_{0};
  std::atomic<bool> running_{false}, stop_{false};
  std::thread thread_;
};

// The controller's side of a test: its socket connected to a fake device and back, the receiver,
// and one command a cycle (its sequence number is the cycle, which picks the device's answer).
struct ControllerLink {
  FakeDevice device;
  UdpSocket controller;
  LinkMonitor monitor;
  StateReceiver receiver{controller, kLExosShape, monitor};
  CommandPacket command = make_command(kLExosShape);
  std::vector<std::uint8_t> out = std::vector<std::uint8_t>(command_bytes(kLExosShape));

  ControllerLink(std::vector<Cycle> script, int silent_cycles_tolerated)
      : device(std::move(script)), monitor(silent_cycles_tolerated) {
    controller.connect(device.socket().port());
    device.socket().connect(controller.port());
  }
  bool send_command(std::uint32_t cycle) {
    command.sequence = cycle;
    return controller.send(out.data(), encode_command(command, kLExosShape, out.data()));
  }
  // Lockstep: returns once the device has answered `cycle` (or after 5 s).
  void wait_answered(std::uint32_t cycle) {
    const auto give_up = std::chrono::steady_clock::now() + std::chrono::seconds(5);
    while (device.answered() <= static_cast<int>(cycle) &&
           std::chrono::steady_clock::now() < give_up) {
      std::this_thread::sleep_for(std::chrono::microseconds(200));
    }
  }
};

TEST(Udp, BindsAFreePortAndRefusesATakenOne) {
  UdpSocket a, b;
  EXPECT_NE(a.port(), 0);
  EXPECT_NE(a.port(), b.port());
  EXPECT_THROW(UdpSocket taken(a.port()), std::system_error);
}

TEST(Udp, EachLinkFaultIsReportedInTheCycleItHappens) {
  using D = Datagram;
  // On time, the device's state of cycle k has sequence 100 + k.
  const std::vector<Cycle> script = {
      {{{D::state, 100}}},                   // 0 the first
      {{{D::state, 101}}, 20},               // 1 waited for within the cycle
      {{}},                                  // 2 102 lost on the way: silent
      {{{D::state, 103}}},                   // 3 the gap: lost
      {{{D::state, 104}, {D::state, 104}}},  // 4 duplicated
      {{{D::state, 105}, {D::state, 103}}},  // 5 103 again, behind: reordered
      {{{D::flipped_bit, 106},
        {D::oversize, 106},
        {D::wrong_type, 0},
        {D::state, 106}}},                   // 6 corrupt
      {{}},                                  // 7 107 delayed: silent
      {{{D::state, 107}, {D::state, 108}}},  // 8 107 after its cycle: late
      {{}},
      {{}},                 // 9, 10 silent, tolerated
      {{}},                 // 11 the third: down
      {{{D::state, 112}}},  // 12 back: 109..111 lost
  };
  const std::vector<std::uint32_t> expected = {0,
                                               0,
                                               kLinkSilent,
                                               kLinkLost,
                                               kLinkDuplicated,
                                               kLinkReordered,
                                               kLinkCorrupt,
                                               kLinkSilent,
                                               kLinkLate,
                                               kLinkSilent,
                                               kLinkSilent,
                                               kLinkSilent | kLinkDown,
                                               kLinkLost};
  ASSERT_EQ(expected.size(), script.size());

  ControllerLink link(script, 2);
  LinkMonitor& monitor = link.monitor;
  StateReceiver& receiver = link.receiver;
  link.device.start();

  std::vector<std::uint32_t> events(script.size());
  std::size_t allocations = 0;
  for (std::uint32_t k = 0; k < script.size(); ++k) {
    const bool waits = script[k].delay_ms > 0;
    exoctl::testing::NoMallocScope scope;
    ASSERT_TRUE(link.send_command(k));
    // The cycle's datagrams are queued before it is read, except in the waiting cycle.
    if (!waits) link.wait_answered(k);
    const timespec deadline = add_ns(monotonic_now(), waits ? 2'000'000'000 : 2'000'000);
    events[k] = receiver.read_cycle(deadline);
    if (events[k] & kLinkSilent) {
      EXPECT_FALSE(after(deadline, monotonic_now())) << k;  // waited the deadline out
    }
    allocations += scope.allocations();
  }
  link.device.stop();
  for (std::size_t k = 0; k < script.size(); ++k)
    EXPECT_EQ(events[k], expected[k]) << "cycle " << k;
  EXPECT_EQ(allocations, 0u);

  const LinkCounters& c = monitor.counters();
  EXPECT_EQ(c.received, 11u);  // every decoded state, fresh or not
  EXPECT_EQ(c.lost, 4u);       // 102, 109, 110, 111
  EXPECT_EQ(c.late, 1u);
  EXPECT_EQ(c.duplicated, 1u);
  EXPECT_EQ(c.reordered, 1u);
  EXPECT_EQ(c.corrupt, 3u);
  ASSERT_TRUE(receiver.has_state());
  EXPECT_EQ(receiver.state().sequence, 112u);
  EXPECT_DOUBLE_EQ(receiver.state().q[0], 0.112);
  EXPECT_FALSE(monitor.link_down());
}

// After a late state the next cycle must not stop at its predecessor: 101 comes late, in cycle 2,
// while 102 is still on its way; cycle 2 waits for 102 and uses it, and cycle 3 is on time again.
// (A cycle that stopped at the late one would read every later state a cycle behind.)
TEST(Udp, ALateStateDoesNotEndTheWaitForTheCyclesOwn) {
  using D = Datagram;
  ControllerLink link(
      {{{{D::state, 100}}}, {{}}, {{{D::state, 101}}, 20, {{D::state, 102}}}, {{{D::state, 103}}}},
      5);
  link.device.start();
  std::vector<std::uint32_t> events, used;
  for (std::uint32_t k = 0; k < 4; ++k) {
    ASSERT_TRUE(link.send_command(k));
    if (k != 2) link.wait_answered(k);
    const bool silent_cycle = k == 1;
    events.push_back(link.receiver.read_cycle(
        add_ns(monotonic_now(), silent_cycle ? 2'000'000 : 2'000'000'000)));
    used.push_back(link.receiver.state().sequence);
  }
  link.device.stop();
  EXPECT_EQ(events, (std::vector<std::uint32_t>{0, kLinkSilent, kLinkLate, 0}));
  EXPECT_EQ(used, (std::vector<std::uint32_t>{100, 100, 102, 103}));
}

TEST(Udp, ASilentCycleKeepsTheLastState) {
  ControllerLink link({{{{Datagram::state, 7}}}, {{}}}, 0);  // no silent cycle tolerated
  EXPECT_FALSE(link.receiver.has_state());
  link.device.start();
  std::vector<std::uint32_t> events;
  for (std::uint32_t k = 0; k < 2; ++k) {
    link.send_command(k);
    link.wait_answered(k);
    events.push_back(link.receiver.read_cycle(add_ns(monotonic_now(), 2'000'000)));
  }
  link.device.stop();
  EXPECT_EQ(events, (std::vector<std::uint32_t>{0, kLinkSilent | kLinkDown}));
  EXPECT_EQ(link.receiver.state().sequence, 7u);
  EXPECT_DOUBLE_EQ(link.receiver.state().q[0], 0.007);
}

// A controller's cycle that wakes 3 periods late finds 4 states waiting (1-4) and runs 3 more
// cycles at once to catch up: those have their states in hand already, so they are not silent
// (no silent cycle is tolerated here) and do not wait (their deadline is 2 s away: waiting, the
// cycles would never catch up), and the cycle after them, with nothing, is silent.
TEST(Udp, CyclesCatchingUpAfterALateWakeUpHaveTheirStatesInHand) {
  using D = Datagram;
  ControllerLink link({{{{D::state, 0}}},
                       {{{D::state, 1}, {D::state, 2}, {D::state, 3}, {D::state, 4}}},
                       {{}},
                       {{}},
                       {{}},
                       {{}}},
                      0);
  link.device.start();
  std::vector<std::uint32_t> events, used;
  for (std::uint32_t k = 0; k < 6; ++k) {
    ASSERT_TRUE(link.send_command(k));
    link.wait_answered(k);
    const bool in_hand = k >= 2 && k <= 4;
    const timespec before = monotonic_now();
    events.push_back(link.receiver.read_cycle(in_hand ? add_ns(before, 2'000'000'000) : before));
    if (in_hand) EXPECT_LT(ns_between(before, monotonic_now()), 1'000'000'000) << k;
    used.push_back(link.receiver.state().sequence);
  }
  link.device.stop();
  EXPECT_EQ(events, (std::vector<std::uint32_t>{0, 0, 0, 0, 0, kLinkSilent | kLinkDown}));
  EXPECT_EQ(used, (std::vector<std::uint32_t>{0, 4, 4, 4, 4, 4}));
}

}  // namespace
