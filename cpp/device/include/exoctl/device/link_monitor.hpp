#pragma once
// Controller-side bookkeeping of the device link, one call per event in the cycle it happens:
//
//   on_state(sequence, late)  a state packet that passed the codec's checks:
//                               sequence = last + 1        fresh
//                               sequence > last + 1        fresh; the skipped ones count as lost
//                               sequence = last            duplicated (not used)
//                               sequence < last            reordered (not used; it was lost to
//                                                          the cycle it belonged to)
//                             `late`: it arrived after the cycle's deadline (counted; a fresh
//                             late state is still used)
//   on_corrupt()              a datagram the codec refused
//   end_cycle(in_hand)        closes the cycle; a cycle without a fresh state is silent, unless
//                             `in_hand`: the newest state, read in an earlier cycle, is due in
//                             this one or later (a controller that woke late read a burst, and
//                             the cycles that catch up have their states)
//
// The link is lost when more than `tolerance_cycles` consecutive cycles are silent (Franka's
// rule of consecutive lost packets). Sequence numbers compare modulo 2^32. noexcept and
// allocation-free.

#include <cstdint>

namespace exoctl::device {

struct LinkCounters {
  std::uint64_t received = 0, lost = 0, late = 0, duplicated = 0, reordered = 0, corrupt = 0;
};

/// Bits of LinkMonitor::cycle_events(), for the log.
enum LinkEvent : std::uint32_t {
  kLinkLost = 1u << 0,  ///< a gap before this cycle's state
  kLinkLate = 1u << 1,
  kLinkDuplicated = 1u << 2,
  kLinkReordered = 1u << 3,
  kLinkCorrupt = 1u << 4,
  kLinkSilent = 1u << 5,  ///< no fresh state this cycle
  kLinkDown = 1u << 6,    ///< more than the tolerance of silent cycles in a row
};

class LinkMonitor {
 public:
  enum class Arrival { fresh, duplicated, reordered };

  /// tolerance_cycles >= 0; throws std::invalid_argument otherwise.
  explicit LinkMonitor(int tolerance_cycles);

  Arrival on_state(std::uint32_t sequence, bool late) noexcept;
  void on_corrupt() noexcept;
  /// Closes the cycle; returns its events (LinkEvent bits) and starts the next one.
  std::uint32_t end_cycle(bool in_hand = false) noexcept;

  bool link_down() const noexcept { return silent_cycles_ > tolerance_cycles_; }
  int silent_cycles() const noexcept { return silent_cycles_; }
  const LinkCounters& counters() const noexcept { return counters_; }

 private:
  int tolerance_cycles_;
  bool seen_ = false;  // a first state arrived (its sequence starts the count)
  std::uint32_t last_ = 0;
  bool fresh_ = false;
  std::uint32_t events_ = 0;
  int silent_cycles_ = 0;
  LinkCounters counters_;
};

}  // namespace exoctl::device
