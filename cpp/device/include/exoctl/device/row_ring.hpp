#pragma once
// Lock-free single-producer / single-consumer ring of fixed-width log rows: the real-time thread
// writes each cycle's row into the next free slot, a logger thread takes them in order.
//
// The producer never waits: when the ring is full the row is dropped and counted
// (overflows()). Slots are preallocated at construction; acquire/commit and front/release are
// noexcept, allocation-free and lock-free (one atomic index per side, release/acquire ordering:
// a committed row is fully visible to the consumer before its index moves).

#include <atomic>
#include <cstddef>
#include <cstdint>
#include <vector>

namespace exoctl::device {

class RowRing {
 public:
  /// `capacity` rows (>= 1) of `width` doubles (>= 1); throws std::invalid_argument otherwise.
  RowRing(std::size_t capacity, std::size_t width);
  RowRing(const RowRing&) = delete;
  RowRing& operator=(const RowRing&) = delete;

  // Producer side (one thread).
  /// The slot for the next row, or nullptr when the ring is full (the row is then counted as an
  /// overflow and must not be written).
  double* acquire() noexcept;
  /// Publishes the row written into the slot of the last successful acquire().
  void commit() noexcept;

  // Consumer side (one thread).
  /// The oldest published row, or nullptr when none is waiting.
  const double* front() const noexcept;
  /// Frees the row of front().
  void release() noexcept;

  std::size_t width() const noexcept { return width_; }
  std::size_t capacity() const noexcept { return capacity_; }
  /// Rows dropped because the ring was full.
  std::uint64_t overflows() const noexcept { return overflows_.load(std::memory_order_relaxed); }

 private:
  std::size_t capacity_, width_;
  std::vector<double> rows_;  // (capacity + 1) x width: one slot stays free to tell full from empty
  alignas(64) std::atomic<std::size_t> head_{0};  // next slot to write (producer)
  alignas(64) std::atomic<std::size_t> tail_{0};  // next slot to read (consumer)
  alignas(64) std::atomic<std::uint64_t> overflows_{0};
};

}  // namespace exoctl::device
