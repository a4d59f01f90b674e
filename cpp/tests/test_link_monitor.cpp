// The link's bookkeeping: each kind of fault counted in the cycle it happens, the tolerance of
// silent cycles exact (down after tolerance + 1, not after tolerance), sequence wrap-around.
#include <gtest/gtest.h>

#include "exoctl/device/link_monitor.hpp"
#include "no_malloc.hpp"

namespace {

using exoctl::device::LinkMonitor;
using namespace exoctl::device;

TEST(LinkMonitor, ClassifiesEachArrivalInItsCycle) {
  LinkMonitor link(3);
  exoctl::testing::NoMallocScope scope;
  EXPECT_EQ(link.on_state(10, false), LinkMonitor::Arrival::fresh);  // the first sets the count
  EXPECT_EQ(link.end_cycle(), 0u);
  EXPECT_EQ(link.on_state(11, false), LinkMonitor::Arrival::fresh);
  EXPECT_EQ(link.end_cycle(), 0u);
  EXPECT_EQ(link.on_state(14, false), LinkMonitor::Arrival::fresh);  // 12 and 13 lost
  EXPECT_EQ(link.end_cycle(), static_cast<std::uint32_t>(kLinkLost));
  EXPECT_EQ(link.counters().lost, 2u);
  EXPECT_EQ(link.on_state(14, false), LinkMonitor::Arrival::duplicated);
  EXPECT_EQ(link.end_cycle(), static_cast<std::uint32_t>(kLinkDuplicated | kLinkSilent));
  EXPECT_EQ(link.on_state(13, false), LinkMonitor::Arrival::reordered);
  EXPECT_EQ(link.on_state(15, true), LinkMonitor::Arrival::fresh);  // late but used
  EXPECT_EQ(link.end_cycle(), static_cast<std::uint32_t>(kLinkReordered | kLinkLate));
  link.on_corrupt();
  EXPECT_EQ(link.on_state(16, false), LinkMonitor::Arrival::fresh);
  EXPECT_EQ(link.end_cycle(), static_cast<std::uint32_t>(kLinkCorrupt));
  EXPECT_EQ(scope.allocations(), 0u);
  const LinkCounters& c = link.counters();
  EXPECT_EQ(c.received, 7u);
  EXPECT_EQ(c.lost, 2u);
  EXPECT_EQ(c.late, 1u);
  EXPECT_EQ(c.duplicated, 1u);
  EXPECT_EQ(c.reordered, 1u);
  EXPECT_EQ(c.corrupt, 1u);
}

TEST(LinkMonitor, DownAfterMoreThanTheToleranceOfSilentCycles) {
  LinkMonitor link(3);
  link.on_state(0, false);
  link.end_cycle();
  for (int k = 1; k <= 3; ++k) {
    EXPECT_EQ(link.end_cycle(), static_cast<std::uint32_t>(kLinkSilent)) << k;  // 3 tolerated
    EXPECT_FALSE(link.link_down());
  }
  EXPECT_EQ(link.end_cycle(), static_cast<std::uint32_t>(kLinkSilent | kLinkDown));  // the 4th
  EXPECT_TRUE(link.link_down());
  EXPECT_EQ(link.silent_cycles(), 4);
  link.on_state(5, false);  // back: 1..4 lost, the link up again
  EXPECT_EQ(link.end_cycle(), static_cast<std::uint32_t>(kLinkLost));
  EXPECT_FALSE(link.link_down());
  EXPECT_EQ(link.counters().lost, 4u);
  LinkMonitor strict(0);  // no silent cycle tolerated
  strict.on_state(0, false);
  strict.end_cycle();
  EXPECT_EQ(strict.end_cycle(), static_cast<std::uint32_t>(kLinkSilent | kLinkDown));
  EXPECT_THROW(LinkMonitor(-1), std::invalid_argument);
}

TEST(LinkMonitor, SequenceWrapsAround) {
  LinkMonitor link(1);
  EXPECT_EQ(link.on_state(0xFFFFFFFFu, false), LinkMonitor::Arrival::fresh);
  EXPECT_EQ(link.on_state(0u, false), LinkMonitor::Arrival::fresh);
  EXPECT_EQ(link.on_state(0xFFFFFFFFu, false), LinkMonitor::Arrival::reordered);
  EXPECT_EQ(link.on_state(2u, false), LinkMonitor::Arrival::fresh);
  EXPECT_EQ(link.counters().lost, 1u);
}

}  // namespace
