#include "exoctl/device/link_monitor.hpp"

#include <stdexcept>
#include <string>

namespace exoctl::device {

LinkMonitor::LinkMonitor(int tolerance_cycles) : tolerance_cycles_(tolerance_cycles) {
  if (tolerance_cycles_ < 0) {
    throw std::invalid_argument("link tolerance must be >= 0 cycles, got " +
                                std::to_string(tolerance_cycles_));
  }
}

LinkMonitor::Arrival LinkMonitor::on_state(std::uint32_t sequence, bool late) noexcept {
  ++counters_.received;
  if (late) {
    ++counters_.late;
    events_ |= kLinkLate;
  }
  // Signed distance modulo 2^32: the sequence wraps after 2^32 packets.
  const auto ahead = static_cast<std::int32_t>(sequence - last_);
  if (seen_ && ahead == 0) {
    ++counters_.duplicated;
    events_ |= kLinkDuplicated;
    return Arrival::duplicated;
  }
  if (seen_ && ahead < 0) {
    ++counters_.reordered;
    events_ |= kLinkReordered;
    return Arrival::reordered;
  }
  if (seen_ && ahead > 1) {
    counters_.lost += static_cast<std::uint64_t>(ahead - 1);
    events_ |= kLinkLost;
  }
  seen_ = true;
  last_ = sequence;
  fresh_ = true;
  return Arrival::fresh;
}

void LinkMonitor::on_corrupt() noexcept {
  ++counters_.corrupt;
  events_ |= kLinkCorrupt;
}

std::uint32_t LinkMonitor::end_cycle(bool in_hand) noexcept {
  const bool heard = fresh_ || in_hand;
  silent_cycles_ = heard ? 0 : silent_cycles_ + 1;
  if (!heard) events_ |= kLinkSilent;
  if (link_down()) events_ |= kLinkDown;
  const std::uint32_t events = events_;
  events_ = 0;
  fresh_ = false;
  return events;
}

}  // namespace exoctl::device
