#include "exoctl/device/runner.hpp"

#include <pthread.h>
#include <sched.h>
#include <sys/mman.h>

#include <algorithm>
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

DeviceRunner::DeviceRunner(std::vector<std::unique_ptr<Link>> links, Description expected,
                           std::vector<int> actuated, std::vector<std::string> sensor_names,
                           RunnerParams params)
    : p_(std::move(params)),
      links_(std::move(links)),
      expected_(expected),
      shape_{expected.joints, expected.actuators, expected.sensors},
      sensor_names_(std::move(sensor_names)),
      step_(expected.joints, std::move(actuated), p_.period),
      measurement_(expected.joints, expected.sensors, expected.actuators),
      command_(make_command(shape_)) {
  params::require(!links_.empty(), "the runner needs a link to the device");
  params::require(p_.period > 0, "the period must be > 0 s");
  params::require(p_.link_tolerance >= 0, "the link tolerance must be >= 0 s");
  params::require(p_.handshake_timeout > 0, "the handshake timeout must be > 0 s");
  params::require(p_.stop_cycles >= 1, "stop_cycles must be >= 1");
  params::require(p_.realtime.priority >= 0 && p_.realtime.priority <= 99,
                  "the priority must be in [0, 99]");
  params::require(!p_.realtime.poll_idle || p_.realtime.cpu >= 0, kPollingNeedsCpu);
  params::require(static_cast<Eigen::Index>(sensor_names_.size()) == shape_.sensors,
                  "one name per force sensor is needed");
  if (p_.lockstep) expected_.flags |= kLockstep;
}

void DeviceRunner::handshake() {
  for (const auto& link : links_) {
    const Description described = link->handshake(expected_, p_.handshake_timeout);
    if (link == links_.front()) device_ = described;
  }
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
  out.add("tau_applied_measured", static_cast<int>(shape_.actuators),
          "N m, what the drives reported applying over the last period", "actuated joint",
          [this](double* v) {
            Eigen::Map<Eigen::VectorXd>(v, shape_.actuators) = measurement_.tau_applied;
          });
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

template <typename Body>
RunnerResult DeviceRunner::logged_run(const LogLayout& layout, std::size_t cycles,
                                      RunnerResult& result, Body body) {
  const auto width = static_cast<std::size_t>(layout.width());
  log_ = Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>::Zero(
      static_cast<Eigen::Index>(cycles), layout.width());
  RowRing ring(p_.ring_rows,
               width + 1);  // column 0: the cycle, so a dropped row leaves its place zero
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
  std::string failure;
  try {
    body(ring);
  } catch (const std::exception& e) {
    failure = e.what();
  }
  done.store(true, std::memory_order_release);
  logger.join();
  if (!failure.empty()) throw std::runtime_error(failure);
  result.ring_overflows = ring.overflows();
  log_.conservativeResize(static_cast<Eigen::Index>(result.cycles), Eigen::NoChange);
  return result;
}

RunnerResult DeviceRunner::run(Controller& controller, std::size_t cycles,
                               const std::atomic<bool>& stop) {
  step_.check(controller);
  const LogLayout layout = this->layout(controller);
  RunnerResult result;
  return logged_run(layout, cycles, result, [&](RowRing& ring) {
    std::optional<IdlePoller> poller;  // polling before the loop first sleeps
    if (p_.realtime.poll_idle) poller.emplace(p_.realtime.cpu);
    std::string failure;
    std::thread realtime([&] {
      result.realtime = enter_realtime(p_.realtime);
      if (poller && !poller->warning().empty()) {
        result.realtime.warning +=
            (result.realtime.warning.empty() ? "" : "; ") + poller->warning();
      }
      prefault_stack();
      MonotonicTime time;
      PacedClock paced(time, static_cast<std::int64_t>(p_.period * kNsPerS + 0.5));
      LockstepClock lockstep(time, p_.period);
      SyncClock sync(time, static_cast<std::int64_t>(p_.period * kNsPerS + 0.5),
                     links_.front()->state_window());
      Clock& wall = links_.front()->time_master() ? static_cast<Clock&>(sync) : paced;
      try {
        // Last before the loop: the device's clock and watchdog start at its welcome.
        handshake();
        loop(controller, layout, cycles, stop, p_.lockstep ? static_cast<Clock&>(lockstep) : wall,
             ring, result);
      } catch (const std::exception& e) {
        failure = e.what();
      }
    });
    realtime.join();
    if (!failure.empty()) throw std::runtime_error(failure);
  });
}

RunnerResult DeviceRunner::run(Controller& controller, std::size_t cycles,
                               const std::atomic<bool>& stop, Clock& clock) {
  step_.check(controller);
  const LogLayout layout = this->layout(controller);
  RunnerResult result;
  return logged_run(layout, cycles, result, [&](RowRing& ring) {
    handshake();
    loop(controller, layout, cycles, stop, clock, ring, result);
  });
}

void DeviceRunner::loop(Controller& controller, const LogLayout& layout, std::size_t cycles,
                        const std::atomic<bool>& stop, Clock& clock, RowRing& ring,
                        RunnerResult& result) noexcept {
  const auto period_ns = static_cast<std::int64_t>(p_.period * kNsPerS + 0.5);
  TimeSource& time = clock.time();
  Link& pacer = *links_.front();
  timespec arrived{};
  if (!pacer.first_state(time, p_.handshake_timeout, arrived)) {
    result.link_lost = true;
    result.link_lost_time = 0;
    return;
  }
  clock.start(arrived);
  int hold_left = -1;  // cycles of hold before the loop ends, -1: no stop requested
  bool reset = false;
  for (std::size_t k = 0; k < cycles && hold_left != 0; ++k) {
    const CycleTimes cycle = clock.begin(k);
    std::uint32_t events = pacer.read_cycle(cycle, measurement_);
    // The pacing link's state times the cycle; a silent other link only makes its sample old.
    const bool fresh = !(events & kLinkSilent);
    // The other links' parts: what each has in hand by now (the first link set the pace).
    CycleTimes now = cycle;
    now.deadline = time.now();
    bool others_fresh = true;
    for (std::size_t i = 1; i < links_.size(); ++i) {
      const std::uint32_t other = links_[i]->read_cycle(now, measurement_);
      others_fresh = others_fresh && !(other & kLinkSilent);
      events |= other;
    }
    const timespec got = time.now(), cpu_got = thread_cpu_now();
    clock.state_in(cycle, got, fresh, pacer.has_state() ? pacer.due_cycle() : 0);
    device_round_trip_us_ = NAN;
    // A link that is down (lost, or a bus that latched a drive's fault) is not trusted: its
    // samples are not counted new, so the supervisor's stale-sample check stops the run.
    const bool any_down = (events & kLinkDown) != 0;
    if (fresh) {
      const LinkStatus status = pacer.status();
      device_status_ = status.status;
      device_round_trip_us_ = status.round_trip * 1e6;
      state_sequence_ = status.sequence;
      if (others_fresh && !any_down) ++sensor_counter_;
    }
    cycle_time_ = clock.cycle_time(cycle, measurement_.time);
    bool all_in = true;
    for (const auto& link : links_) all_in = all_in && link->has_state();
    const bool link_down = std::any_of(links_.begin(), links_.end(),
                                       [](const auto& link) { return link->link_down(); });
    if (link_down && !result.link_lost) {
      result.link_lost = true;
      result.link_lost_time = cycle_time_;
    }
    if (!all_in) {
      // Nothing valid yet: no torque until there is a state. In lockstep the device waits for a
      // command each period: the hold.
      if (clock.lockstep()) {
        command_.sequence = static_cast<std::uint32_t>(k);
        command_.mode = CommandMode::hold;
        command_.tau.setZero();
        if (pacer.send(command_)) ++result.sent;
      }
      result.cycles = k + 1;
      continue;
    }
    if (!reset) {
      controller.reset(measurement_);  // before the first compute, with the first state
      reset = true;
    }
    if (hold_left < 0 && stop.load(std::memory_order_relaxed)) {
      hold_left = p_.stop_cycles;
      result.stopped = true;
    }
    const Eigen::VectorXd& tau =
        step_.update(controller, measurement_, cycle_time_, sensor_counter_);
    const bool hold = result.link_lost || hold_left >= 0;
    command_.sequence = static_cast<std::uint32_t>(k);
    command_.state_sequence = pacer.status().sequence;
    command_.mode = hold ? CommandMode::hold : CommandMode::torque;
    command_.tau = tau;
    const timespec encoded = time.now(), cpu_encoded = thread_cpu_now();
    if (pacer.send(command_)) ++result.sent;
    const timespec sent = time.now();
    if (hold_left > 0) --hold_left;
    wakeup_latency_us_ = static_cast<double>(ns_between(cycle.scheduled, cycle.woke)) * 1e-3;
    wait_us_ = static_cast<double>(ns_between(cycle.woke, got)) * 1e-3;
    compute_us_ = static_cast<double>(ns_between(got, encoded)) * 1e-3;
    compute_cpu_us_ = static_cast<double>(ns_between(cpu_got, cpu_encoded)) * 1e-3;
    send_us_ = static_cast<double>(ns_between(encoded, sent)) * 1e-3;
    deadline_miss_ =
        !clock.lockstep() && after(sent, add_ns(cycle.scheduled, period_ns)) ? 1.0 : 0.0;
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
