#include "exoctl/device/clock.hpp"

#include <cerrno>

namespace exoctl::device {

timespec add_ns(timespec t, std::int64_t ns) noexcept {
  t.tv_sec += static_cast<time_t>(ns / 1000000000L);
  t.tv_nsec += static_cast<long>(ns % 1000000000L);
  if (t.tv_nsec >= 1000000000L) ++t.tv_sec, t.tv_nsec -= 1000000000L;
  if (t.tv_nsec < 0) --t.tv_sec, t.tv_nsec += 1000000000L;
  return t;
}

timespec monotonic_now() noexcept {
  timespec t;
  ::clock_gettime(CLOCK_MONOTONIC, &t);
  return t;
}

timespec thread_cpu_now() noexcept {
  timespec t;
  ::clock_gettime(CLOCK_THREAD_CPUTIME_ID, &t);
  return t;
}

bool after(const timespec& a, const timespec& b) noexcept {
  return a.tv_sec != b.tv_sec ? a.tv_sec > b.tv_sec : a.tv_nsec > b.tv_nsec;
}

std::int64_t ns_between(const timespec& from, const timespec& to) noexcept {
  return (static_cast<std::int64_t>(to.tv_sec) - from.tv_sec) * 1000000000 +
         (to.tv_nsec - from.tv_nsec);
}

void sleep_until(const timespec& deadline) noexcept {
  while (::clock_nanosleep(CLOCK_MONOTONIC, TIMER_ABSTIME, &deadline, nullptr) == EINTR) {
  }
}

PacedClock::PacedClock(TimeSource& time, std::int64_t period_ns) noexcept
    : time_(time), period_ns_(period_ns) {}

void PacedClock::start(const timespec& arrived) noexcept {
  // Cycle 0 at once, with the state in hand; the schedule a quarter period before each state is
  // due.
  arrived_ = arrived;
  origin_ = add_ns(arrived, -period_ns_ / 4);
  start_ = origin_;
  chained_ = false;
}

CycleTimes PacedClock::begin(std::size_t k) noexcept {
  CycleTimes c;
  c.k = k;
  c.scheduled = k == 0 ? arrived_ : add_ns(start_, static_cast<std::int64_t>(k) * period_ns_);
  time_.sleep_until(c.scheduled);
  c.woke = time_.now();
  // Chained deadlines keep each late wait's late return from adding to the next cycle's, which
  // would make every period of a silent device longer than the supervisor's overrun limit.
  const timespec due_end = add_ns(c.scheduled, period_ns_ / 2);
  c.late = after(c.woke, due_end);
  c.deadline = due_end;
  if (c.late) {
    c.deadline = add_ns(chained_ ? late_deadline_ : c.woke, period_ns_);
    if (after(add_ns(c.woke, period_ns_ / 2), c.deadline))
      c.deadline = add_ns(c.woke, period_ns_ / 2);
  }
  return c;
}

void PacedClock::state_in(const CycleTimes& cycle, const timespec& got, bool fresh,
                          std::uint32_t due) noexcept {
  late_deadline_ = cycle.deadline;
  chained_ = cycle.late && !after(cycle.deadline, got);
  start_ = add_ns(start_, period_ns_ / kDriftFollowed);
  if (!fresh) return;
  // A state is never received before the device sends it: its reception less its due cycle's
  // time bounds the schedule's start from above, and the start is the least bound seen.
  const timespec bound = add_ns(got, -static_cast<std::int64_t>(due) * period_ns_ - period_ns_ / 4);
  if (after(start_, bound)) start_ = bound;
}

double PacedClock::cycle_time(const CycleTimes& cycle, double) const noexcept {
  return static_cast<double>(ns_between(origin_, cycle.woke)) * 1e-9;
}

CycleTimes SyncClock::begin(std::size_t k) noexcept {
  CycleTimes c;
  c.k = k;
  c.scheduled = add_ns(start_, static_cast<std::int64_t>(k) * period_ns_);
  time_.sleep_until(c.scheduled);
  c.woke = time_.now();
  // The SYNC leaves when the cycle wakes: the TPDOs' window is measured from then.
  c.deadline = add_ns(c.woke, window_ns_);
  c.late = after(c.woke, add_ns(c.scheduled, window_ns_));
  return c;
}

CycleTimes LockstepClock::begin(std::size_t k) noexcept {
  CycleTimes c;
  c.k = k;
  c.scheduled = c.woke = c.deadline = time_.now();
  c.bounded = false;
  return c;
}

}  // namespace exoctl::device
