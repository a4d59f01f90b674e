#include "exoctl/device/runner.hpp"

#include <pthread.h>
#include <sched.h>
#include <sys/mman.h>

#include <cerrno>
#include <cstring>
#include <future>
#include <optional>
#include <stdexcept>
#include <system_error>
#include <thread>

#include "exoctl/params.hpp"

namespace exoctl::device {

RealTimeStatus enter_realtime(const RealTimeParams& p) noexcept {
  RealTimeStatus status;
  auto refused = [&status](const std::string& what, int error) {
    status.warning +=
        (status.warning.empty() ? "" : "; ") + what + " refused (" + std::strerror(error) + ")";
  };
  if (p.lock_memory) {
    if (::mlockall(MCL_CURRENT | MCL_FUTURE) == 0)
      status.memory_locked = true;
    else
      refused("mlockall", errno);
  }
  if (p.cpu >= 0) {
    cpu_set_t set;
    CPU_ZERO(&set);
    CPU_SET(p.cpu, &set);
    const int error = ::pthread_setaffinity_np(::pthread_self(), sizeof set, &set);
    if (error == 0)
      status.pinned = true;
    else
      refused("pinning to CPU " + std::to_string(p.cpu), error);
  }
  if (p.priority > 0) {
    sched_param sp{};
    sp.sched_priority = p.priority;
    const int error = ::pthread_setschedparam(::pthread_self(), SCHED_FIFO, &sp);
    if (error == 0)
      status.realtime = true;
    else
      refused("SCHED_FIFO priority " + std::to_string(p.priority), error);
  }
  return status;
}

namespace {

constexpr const char* kPollingNeedsCpu = "polling the idle CPU needs the loop's CPU (cpu >= 0)";

}  // namespace

IdlePoller::IdlePoller(int cpu) {
  params::require(cpu >= 0, kPollingNeedsCpu);
  std::promise<std::string> refused;
  std::future<std::string> started = refused.get_future();
  try {
    thread_ = std::thread([this, cpu, &refused] {
      cpu_set_t set;
      CPU_ZERO(&set);
      CPU_SET(cpu, &set);
      int error = ::pthread_setaffinity_np(::pthread_self(), sizeof set, &set);
      if (error != 0) {
        refused.set_value("polling the idle CPU " + std::to_string(cpu) + " refused (" +
                          std::strerror(error) + ")");
        return;
      }
      sched_param sp{};
      error = ::pthread_setschedparam(::pthread_self(), SCHED_IDLE, &sp);
      if (error != 0) {
        refused.set_value(std::string("SCHED_IDLE for the idle poller refused (") +
                          std::strerror(error) + ")");
        return;
      }
      refused.set_value("");
      while (!stop_.load(std::memory_order_relaxed)) __builtin_ia32_pause();
    });
  } catch (const std::system_error& e) {
    warning_ = std::string("the idle poller's thread refused (") + e.what() + ")";
    return;
  }
  warning_ = started.get();
}

void IdlePoller::stop() noexcept {
  stop_.store(true, std::memory_order_relaxed);
  if (thread_.joinable()) thread_.join();
}

namespace {

constexpr std::int64_t kNsPerS = 1000000000;

// Touches a stack's worth of pages so that the loop takes no page fault on them.
void prefault_stack() noexcept {
  volatile unsigned char stack[64 * 1024];
  for (std::size_t i = 0; i < sizeof stack; i += 4096) stack[i] = 0;
}

}  // namespace

DeviceRunner::DeviceRunner(const std::string& ip, std::uint16_t port, Description expected,
                           std::vector<int> actuated, std::vector<std::string> sensor_names,
                           RunnerParams params)
    : p_(std::move(params)),
      ip_(ip),
      port_(port),
      expected_(expected),
      shape_{expected.joints, expected.actuators, expected.sensors},
      sensor_names_(std::move(sensor_names)),
      socket_(0, ip == "127.0.0.1" ? "127.0.0.1" : "0.0.0.0"),
      monitor_(link_tolerance_cycles(p_)),
      receiver_(socket_, shape_, monitor_),
      step_(expected.joints, std::move(actuated)),
      measurement_(expected.joints, expected.sensors, expected.actuators),
      command_(make_command(shape_)),
      command_bytes_(command_bytes(shape_)) {
  params::require(p_.period > 0, "the period must be > 0 s");
  params::require(p_.link_tolerance >= 0, "the link tolerance must be >= 0 s");
  params::require(p_.handshake_timeout > 0, "the handshake timeout must be > 0 s");
  params::require(p_.stop_cycles >= 1, "stop_cycles must be >= 1");
  params::require(p_.realtime.priority >= 0 && p_.realtime.priority <= 99,
                  "the priority must be in [0, 99]");
  params::require(!p_.realtime.poll_idle || p_.realtime.cpu >= 0, kPollingNeedsCpu);
  params::require(static_cast<Eigen::Index>(sensor_names_.size()) == shape_.sensors,
                  "one name per force sensor is needed");
  socket_.connect(port_, ip_);
}

void DeviceRunner::handshake() {
  std::vector<std::uint8_t> packet(std::max(description_bytes(), refuse_bytes()) + 64);
  const std::size_t hello = encode_description(PacketType::hello, 0, expected_, packet.data());
  std::vector<std::uint8_t> hello_bytes(packet.begin(), packet.begin() + static_cast<long>(hello));
  const timespec give_up =
      add_ns(monotonic_now(), static_cast<std::int64_t>(p_.handshake_timeout * kNsPerS));
  const std::string where = ip_ + ":" + std::to_string(port_);
  while (after(give_up, monotonic_now())) {
    socket_.send(hello_bytes.data(), hello_bytes.size());  // again every 100 ms: UDP may lose it
    const timespec retry = add_ns(monotonic_now(), 100000000);
    while (socket_.wait_readable(after(retry, give_up) ? give_up : retry)) {
      std::size_t size = 0;
      if (socket_.receive(packet.data(), packet.size(), size) != UdpSocket::Receive::datagram)
        continue;
      PacketType type;
      if (peek_type(packet.data(), size, type) != DecodeError::none) continue;
      if (type == PacketType::refuse) {
        char reason[kReasonBytes];
        if (decode_refuse(packet.data(), size, reason) == DecodeError::none) {
          throw std::runtime_error("the device at " + where + " refused: " + std::string(reason));
        }
      }
      std::uint32_t sequence = 0;
      if (type == PacketType::welcome &&
          decode_description(packet.data(), size, PacketType::welcome, sequence, device_) ==
              DecodeError::none) {
        const std::string differs = mismatch(expected_, device_);
        if (!differs.empty()) throw std::runtime_error("device at " + where + ": " + differs);
        return;
      }
    }
  }
  throw std::runtime_error("no device answered at udp://" + where + " within " +
                           params::number(p_.handshake_timeout) + " s");
}

void DeviceRunner::set_supervisor(SafetySupervisor supervisor, pinocchio::Model robot,
                                  std::vector<std::string> sensor_frames) {
  step_.set_supervisor(std::move(supervisor), std::move(robot), std::move(sensor_frames));
}

LogLayout DeviceRunner::layout(const Controller& controller) const {
  LogLayout out;
  auto scalar = [](const double& source) { return [&source](double* v) { *v = source; }; };
  out.add("time", 1, "s", "", scalar(cycle_time_));
  step_.declare_channels(out, controller);
  for (Eigen::Index i = 0; i < shape_.sensors; ++i) {
    // The wrench the controller used this cycle (as the device sent it).
    out.add("sensors/" + sensor_names_[static_cast<std::size_t>(i)] + "/wrench_measured", 6,
            "N, N m", "sensor", [this, i](double* v) {
              Eigen::Map<Eigen::Vector3d> force(v), torque(v + 3);
              force = measurement_.force.col(i);
              torque = measurement_.torque.col(i);
            });
  }
  out.add("loop/wakeup_latency_us", 1, "us", "", scalar(wakeup_latency_us_));
  out.add("loop/wait_us", 1, "us", "", scalar(wait_us_));
  out.add("loop/compute_us", 1, "us, state in hand to command encoded", "", scalar(compute_us_));
  out.add(
      "loop/compute_cpu_us", 1,
      "us, the loop thread's CPU time in compute_us (less what the kernel gave "
      "other threads and the hypervisor took; interrupts count as the thread's, unless the kernel "
      "has IRQ_TIME_ACCOUNTING)",
      "", scalar(compute_cpu_us_));
  out.add("loop/send_us", 1, "us, the send system call", "", scalar(send_us_));
  out.add("loop/deadline_miss", 1, "1: the command left after the cycle's end", "",
          scalar(deadline_miss_));
  out.add("link/events", 1, "bit mask of LinkEvent", "", scalar(link_events_));
  out.add("link/state_sequence", 1, "sequence number of the state used", "",
          scalar(state_sequence_));
  out.add("link/device_status", 1, "status word of the last state", "", scalar(device_status_));
  out.add("link/device_round_trip_us", 1,
          "us, the device's round trip of the period before the state used (its "
          "state sent to the command received); NaN: none in its window, or a silent cycle",
          "", scalar(device_round_trip_us_));
  out.add("link/hold", 1, "1: the command asked for the device's hold", "", scalar(hold_));
  return out;
}

std::vector<LogLayout::Channel> DeviceRunner::channels(const Controller& controller) const {
  return layout(controller).channels();
}

RunnerResult DeviceRunner::run(Controller& controller, std::size_t cycles,
                               const std::atomic<bool>& stop) {
  const LogLayout layout = this->layout(controller);
  const auto width = static_cast<std::size_t>(layout.width());
  log_ = Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>::Zero(
      static_cast<Eigen::Index>(cycles), layout.width());
  RowRing ring(p_.ring_rows,
               width + 1);  // column 0: the cycle, so a dropped row leaves its place zero
  RunnerResult result;
  std::atomic<bool> done{false};
  std::thread logger([&] {
    for (;;) {
      const double* row = ring.front();
      if (row == nullptr) {
        if (done.load(std::memory_order_acquire) && ring.front() == nullptr) break;
        std::this_thread::sleep_for(std::chrono::milliseconds(1));
        continue;
      }
      const auto cycle = static_cast<Eigen::Index>(row[0]);
      std::copy(row + 1, row + 1 + width, log_.row(cycle).data());
      ring.release();
    }
  });
  std::optional<IdlePoller> poller;  // polling before the loop first sleeps
  if (p_.realtime.poll_idle) poller.emplace(p_.realtime.cpu);
  std::string failure;
  std::thread realtime([&] {
    result.realtime = enter_realtime(p_.realtime);
    if (poller && !poller->warning().empty()) {
      result.realtime.warning += (result.realtime.warning.empty() ? "" : "; ") + poller->warning();
    }
    prefault_stack();
    try {
      // Last before the loop: the device's clock and watchdog start at its welcome.
      handshake();
      loop(controller, layout, cycles, stop, ring, result);
    } catch (const std::exception& e) {
      failure = e.what();
    }
    done.store(true, std::memory_order_release);
  });
  realtime.join();
  poller.reset();
  logger.join();
  if (!failure.empty()) throw std::runtime_error(failure);
  result.ring_overflows = ring.overflows();
  log_.conservativeResize(static_cast<Eigen::Index>(result.cycles), Eigen::NoChange);
  return result;
}

void DeviceRunner::loop(Controller& controller, const LogLayout& layout, std::size_t cycles,
                        const std::atomic<bool>& stop, RowRing& ring,
                        RunnerResult& result) noexcept {
  const auto period_ns = static_cast<std::int64_t>(p_.period * kNsPerS + 0.5);
  // Cycles a quarter period before each state is due (cycle 0 at once, with the state in hand):
  // the states that waited since the welcome are dropped first (they are old, and they would not
  // tell the device's phase).
  std::vector<std::uint8_t>& scratch = command_bytes_;
  for (std::size_t size = 0;
       socket_.receive(scratch.data(), scratch.size(), size) != UdpSocket::Receive::none;) {
  }
  if (!socket_.wait_readable(
          add_ns(monotonic_now(), static_cast<std::int64_t>(p_.handshake_timeout * kNsPerS)))) {
    result.link_lost = true;
    result.link_lost_time = 0;
    return;
  }
  const timespec arrived = monotonic_now(), origin = add_ns(arrived, -period_ns / 4);
  // The phase lock: cycle k is scheduled at start + k period. A state is never received before
  // the device sends it, so each one received gives an upper bound of start (its reception less
  // its due cycle's time); start is the least of them, so a first state noticed late (a slow
  // wake-up) does not make every later cycle late. It rises by kDriftFollowed of a period per
  // cycle, so that it follows a device clock up to that much slower than ours.
  constexpr std::int64_t kDriftFollowed = 10000;  // 1e-4, twice a quartz clock's tolerance [E]
  timespec start = origin;
  timespec
      late_deadline{};  // the deadline a late cycle waited out: the next late cycle's chains on it
  bool chained = false;
  int hold_left = -1;  // cycles of hold before the loop ends, -1: no stop requested
  bool reset = false;
  for (std::size_t k = 0; k < cycles && hold_left != 0; ++k) {
    const timespec scheduled =
        k == 0 ? arrived : add_ns(start, static_cast<std::int64_t>(k) * period_ns);
    sleep_until(scheduled);
    const timespec woke = monotonic_now();
    // Its state until a quarter period after it is due; a cycle that wakes after that (catching up
    // after a stall) waits up to a period past the deadline the cycle before waited out, if it was
    // late too, else past its own waking, and at least half a period. After a stall of the whole
    // machine the device catches up as the cycles do, and the silent cycles of a device that is
    // silent still take a period each, so that the link's tolerance stays a time (cycles that ran
    // through at once would find nothing, and count a short silence as a long one). Chained
    // deadlines keep each wait's late return from adding to the next cycle's, which would make
    // every period longer than the supervisor's overrun limit while the device is silent.
    const timespec due_end = add_ns(scheduled, period_ns / 2);
    const bool late = after(woke, due_end);
    timespec deadline = due_end;
    if (late) {
      deadline = add_ns(chained ? late_deadline : woke, period_ns);
      if (after(add_ns(woke, period_ns / 2), deadline)) deadline = add_ns(woke, period_ns / 2);
    }
    const std::uint32_t events = receiver_.read_cycle(deadline);
    const timespec got = monotonic_now(), cpu_got = thread_cpu_now();
    late_deadline = deadline;
    chained = late && !after(deadline, got);
    start = add_ns(start, period_ns / kDriftFollowed);
    device_round_trip_us_ = NAN;
    if (!(events & kLinkSilent)) {
      const timespec bound = add_ns(
          got, -static_cast<std::int64_t>(receiver_.due_cycle()) * period_ns - period_ns / 4);
      if (after(start, bound)) start = bound;
      const StatePacket& state = receiver_.state();
      measurement_.time = static_cast<double>(state.device_time_ns) * 1e-9;
      measurement_.q = state.q;
      measurement_.dq = state.dq;
      measurement_.force = state.wrench.topRows<3>();
      measurement_.torque = state.wrench.bottomRows<3>();
      measurement_.tau_applied = state.tau_applied;
      device_status_ = state.status;
      device_round_trip_us_ = state.round_trip * 1e6;
      state_sequence_ = state.sequence;
      ++sensor_counter_;
    }
    cycle_time_ = static_cast<double>(ns_between(origin, woke)) * 1e-9;
    if (!receiver_.has_state()) {  // nothing valid yet: no command until there is a state
      result.cycles = k + 1;
      continue;
    }
    if (!reset) {
      controller.reset(measurement_);  // before the first compute, with the first state
      reset = true;
    }
    if (monitor_.link_down() && !result.link_lost) {
      result.link_lost = true;
      result.link_lost_time = cycle_time_;
    }
    if (hold_left < 0 && stop.load(std::memory_order_relaxed)) {
      hold_left = p_.stop_cycles;
      result.stopped = true;
    }
    const Eigen::VectorXd& tau =
        step_.update(controller, measurement_, cycle_time_, sensor_counter_);
    const bool hold = result.link_lost || hold_left >= 0;
    command_.sequence = static_cast<std::uint32_t>(k);
    command_.state_sequence = receiver_.state().sequence;
    command_.mode = hold ? CommandMode::hold : CommandMode::torque;
    command_.tau = tau;
    const std::size_t bytes = encode_command(command_, shape_, command_bytes_.data());
    const timespec encoded = monotonic_now(), cpu_encoded = thread_cpu_now();
    if (socket_.send(command_bytes_.data(), bytes)) ++result.sent;
    const timespec sent = monotonic_now();
    if (hold_left > 0) --hold_left;
    wakeup_latency_us_ = static_cast<double>(ns_between(scheduled, woke)) * 1e-3;
    wait_us_ = static_cast<double>(ns_between(woke, got)) * 1e-3;
    compute_us_ = static_cast<double>(ns_between(got, encoded)) * 1e-3;
    compute_cpu_us_ = static_cast<double>(ns_between(cpu_got, cpu_encoded)) * 1e-3;
    send_us_ = static_cast<double>(ns_between(encoded, sent)) * 1e-3;
    deadline_miss_ = after(sent, add_ns(scheduled, period_ns)) ? 1.0 : 0.0;
    link_events_ = events;
    hold_ = hold ? 1.0 : 0.0;
    if (double* row = ring.acquire()) {
      row[0] = static_cast<double>(k);
      layout.write(row + 1);
      ring.commit();
    }
    result.cycles = k + 1;
  }
}

}  // namespace exoctl::device
