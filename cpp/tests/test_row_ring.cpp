// The logger ring: full and empty at the exact capacity, overflow counted without blocking, rows
// intact and in order under a slow consumer thread.
#include <gtest/gtest.h>

#include <chrono>
#include <thread>

#include "exoctl/device/row_ring.hpp"
#include "no_malloc.hpp"

namespace {

using exoctl::device::RowRing;
using exoctl::testing::NoMallocScope;

TEST(RowRing, HoldsExactlyItsCapacityAndCountsTheNextRow) {
  RowRing ring(3, 2);
  EXPECT_EQ(ring.front(), nullptr);
  {
    NoMallocScope scope;
    for (int k = 0; k < 3; ++k) {
      double* slot = ring.acquire();
      ASSERT_NE(slot, nullptr) << k;
      slot[0] = k, slot[1] = -k;
      ring.commit();
    }
    EXPECT_EQ(ring.acquire(), nullptr);  // the fourth row: full
    EXPECT_EQ(scope.allocations(), 0u);
  }
  EXPECT_EQ(ring.overflows(), 1u);
  for (int k = 0; k < 3; ++k) {
    const double* row = ring.front();
    ASSERT_NE(row, nullptr);
    EXPECT_EQ(row[0], k);
    EXPECT_EQ(row[1], -k);
    ring.release();
  }
  EXPECT_EQ(ring.front(), nullptr);
  EXPECT_NE(ring.acquire(), nullptr);  // room again after release
  EXPECT_EQ(ring.overflows(), 1u);
}

TEST(RowRing, RefusesAnEmptyShape) {
  EXPECT_THROW(RowRing(0, 2), std::invalid_argument);
  EXPECT_THROW(RowRing(2, 0), std::invalid_argument);
}

// The producer writes rows (k, 2k, -k) without ever waiting; the consumer sleeps between rows,
// so some rows overflow. Every row taken is whole, in order, and taken + dropped = written.
TEST(RowRing, SlowConsumerLosesCountedRowsNeverTornOnes) {
  constexpr int kRows = 20000;
  RowRing ring(64, 3);
  std::atomic<bool> done{false};
  std::uint64_t taken = 0;
  bool intact = true, ordered = true;
  std::thread consumer([&] {
    double previous = -1;
    for (;;) {
      const double* row = ring.front();
      if (row == nullptr) {
        if (done.load()) break;
        std::this_thread::yield();
        continue;
      }
      intact = intact && row[1] == 2 * row[0] && row[2] == -row[0];
      ordered = ordered && row[0] > previous;
      previous = row[0];
      ring.release();
      ++taken;
      if (taken % 8 == 0) std::this_thread::sleep_for(std::chrono::microseconds(50));
    }
  });
  for (int k = 0; k < kRows; ++k) {
    if (double* slot = ring.acquire()) {
      slot[0] = k, slot[1] = 2.0 * k, slot[2] = -k;
      ring.commit();
    }
  }
  done.store(true);
  consumer.join();
  while (ring.front() != nullptr) {  // rows committed after the consumer's last look
    ring.release();
    ++taken;
  }
  EXPECT_TRUE(intact);
  EXPECT_TRUE(ordered);
  EXPECT_GT(ring.overflows(), 0u);
  EXPECT_EQ(taken + ring.overflows(), static_cast<std::uint64_t>(kRows));
}

}  // namespace
