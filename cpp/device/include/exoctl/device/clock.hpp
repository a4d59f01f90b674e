#pragma once
// The device loop's time, apart from its transport (runner.hpp's loop sees only a Clock):
//
//   TimeSource     one time line: now() and sleep_until(). MonotonicTime is CLOCK_MONOTONIC
//                  (clock_nanosleep TIMER_ABSTIME); a test's fake moves when it is told to.
//   Clock          when each cycle begins and until when it waits for its state:
//                    start(arrived)  the first state was in hand at `arrived`: cycle 0 begins
//                    begin(k)        cycle k begins (sleeping until it is due): its times
//                    state_in(...)   the cycle's wait ended at `got`, with a fresh state due in
//                                    cycle `due` or none: the phase lock
//   PacedClock     the wall clock's rule, over any TimeSource (the fake one in the loop's tests):
//                  each cycle is scheduled a quarter period before its state is due and waits for
//                  it until a quarter period after it was due (a cycle that wakes after that,
//                  catching up after a stall, up to a period past the deadline the cycle before
//                  waited out, if it was late too, else past its own waking, and at least half a
//                  period: the cycles catch up as the device does, and a silence still counts a
//                  period a cycle). When a state is due is locked to the earliest reception seen
//                  (a state cannot come before it is sent), so one state noticed late does not make
//                  every later cycle late; the lock follows a device clock up to 1e-4 slower.
//   SyncClock      the link is the bus's time master (CANopen: it sends the SYNC on which every
//                  drive samples): cycle k begins at the first state's arrival + k periods and
//                  waits for its states until `window` of the period after it woke; there is no
//                  device clock to lock to (a PacedClock's phase lock would pull the schedule
//                  toward the states' arrival, a fraction of a period after its own SYNC).
//   LockstepClock  the device's states set the pace: a cycle begins at once, waits for the
//                  device's tick with no deadline, and its time is its state's (a silent cycle's:
//                  the last state's and a period for each cycle since).
// Every call is noexcept and allocation-free.

#include <cstddef>
#include <cstdint>
#include <ctime>

namespace exoctl::device {

/// CLOCK_MONOTONIC-like `ns` nanoseconds after `t`.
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

class TimeSource {
 public:
  virtual ~TimeSource() = default;
  virtual timespec now() noexcept = 0;
  virtual void sleep_until(const timespec& deadline) noexcept = 0;
};

class MonotonicTime final : public TimeSource {
 public:
  timespec now() noexcept override { return monotonic_now(); }
  void sleep_until(const timespec& deadline) noexcept override { device::sleep_until(deadline); }
};

/// One cycle's times on the clock's time line.
struct CycleTimes {
  std::size_t k = 0;  ///< the cycle
  timespec scheduled{}, woke{};
  timespec deadline{};  ///< the wait for the state ends here (unbounded: lockstep)
  bool bounded = true;  ///< false: wait for the device's tick, however long (lockstep)
  bool late = false;    ///< woke after its state's window (catching up)
};

class Clock {
 public:
  virtual ~Clock() = default;
  /// The time line the loop measures its phases on.
  virtual TimeSource& time() noexcept = 0;
  /// The first state was in hand at `arrived`; cycle 0 begins then.
  virtual void start(const timespec& arrived) noexcept = 0;
  /// Cycle k begins: sleeps until it is due, then returns its times.
  virtual CycleTimes begin(std::size_t k) noexcept = 0;
  /// Cycle `cycle`'s wait ended at `got`; `fresh`: with a state due in cycle `due`.
  virtual void state_in(const CycleTimes& cycle, const timespec& got, bool fresh,
                        std::uint32_t due) noexcept = 0;
  /// The cycle's time stamp, s: since cycle 0 began (paced), or its state's `state_time`.
  virtual double cycle_time(const CycleTimes& cycle, double state_time) const noexcept = 0;
  virtual bool lockstep() const noexcept = 0;
};

class PacedClock final : public Clock {
 public:
  /// Cycles of `period_ns` on `time`.
  PacedClock(TimeSource& time, std::int64_t period_ns) noexcept;
  TimeSource& time() noexcept override { return time_; }
  void start(const timespec& arrived) noexcept override;
  CycleTimes begin(std::size_t k) noexcept override;
  void state_in(const CycleTimes& cycle, const timespec& got, bool fresh,
                std::uint32_t due) noexcept override;
  double cycle_time(const CycleTimes& cycle, double state_time) const noexcept override;
  bool lockstep() const noexcept override { return false; }

  /// The drift of the device's clock the phase lock follows, a fraction of a period per cycle.
  static constexpr std::int64_t kDriftFollowed = 10000;  // 1e-4, twice a quartz's tolerance [E]

 private:
  TimeSource& time_;
  std::int64_t period_ns_;
  timespec arrived_{}, origin_{}, start_{};
  timespec
      late_deadline_{};  // the deadline a late cycle waited out: the next late one chains on it
  bool chained_ = false;
};

/// Cycles of `period_ns` on `time` for a link that is the bus's time master (see above).
class SyncClock final : public Clock {
 public:
  SyncClock(TimeSource& time, std::int64_t period_ns, double window) noexcept
      : time_(time),
        period_ns_(period_ns),
        window_ns_(static_cast<std::int64_t>(window * period_ns)) {}
  TimeSource& time() noexcept override { return time_; }
  void start(const timespec& arrived) noexcept override { start_ = arrived; }
  CycleTimes begin(std::size_t k) noexcept override;
  void state_in(const CycleTimes&, const timespec&, bool, std::uint32_t) noexcept override {}
  double cycle_time(const CycleTimes& cycle, double) const noexcept override {
    return static_cast<double>(ns_between(start_, cycle.scheduled)) * 1e-9;
  }
  bool lockstep() const noexcept override { return false; }

 private:
  TimeSource& time_;
  std::int64_t period_ns_, window_ns_;
  timespec start_{};
};

class LockstepClock final : public Clock {
 public:
  /// Cycles of `period_s` (a silent cycle's time), measured on `time`.
  LockstepClock(TimeSource& time, double period_s) noexcept : time_(time), period_s_(period_s) {}
  TimeSource& time() noexcept override { return time_; }
  void start(const timespec&) noexcept override {}
  CycleTimes begin(std::size_t k) noexcept override;
  void state_in(const CycleTimes& cycle, const timespec&, bool fresh,
                std::uint32_t) noexcept override {
    if (fresh) fresh_cycle_ = cycle.k;
  }
  double cycle_time(const CycleTimes& cycle, double state_time) const noexcept override {
    return cycle.k == fresh_cycle_
               ? state_time
               : state_time + static_cast<double>(cycle.k - fresh_cycle_) * period_s_;
  }
  bool lockstep() const noexcept override { return true; }

 private:
  TimeSource& time_;
  double period_s_;
  std::size_t fresh_cycle_ = 0;  // the last cycle with a fresh state
};

}  // namespace exoctl::device
