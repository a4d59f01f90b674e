#include "exoctl/device/row_ring.hpp"

#include <stdexcept>
#include <string>

namespace exoctl::device {

RowRing::RowRing(std::size_t capacity, std::size_t width) : capacity_(capacity), width_(width) {
  if (capacity_ < 1)
    throw std::invalid_argument("ring capacity must be >= 1, got " + std::to_string(capacity_));
  if (width_ < 1)
    throw std::invalid_argument("ring width must be >= 1, got " + std::to_string(width_));
  rows_.assign((capacity_ + 1) * width_, 0.0);
}

double* RowRing::acquire() noexcept {
  const std::size_t head = head_.load(std::memory_order_relaxed);
  const std::size_t next = head == capacity_ ? 0 : head + 1;
  if (next == tail_.load(std::memory_order_acquire)) {
    overflows_.fetch_add(1, std::memory_order_relaxed);
    return nullptr;
  }
  return rows_.data() + head * width_;
}

void RowRing::commit() noexcept {
  const std::size_t head = head_.load(std::memory_order_relaxed);
  head_.store(head == capacity_ ? 0 : head + 1, std::memory_order_release);
}

const double* RowRing::front() const noexcept {
  const std::size_t tail = tail_.load(std::memory_order_relaxed);
  if (tail == head_.load(std::memory_order_acquire)) return nullptr;
  return rows_.data() + tail * width_;
}

void RowRing::release() noexcept {
  const std::size_t tail = tail_.load(std::memory_order_relaxed);
  tail_.store(tail == capacity_ ? 0 : tail + 1, std::memory_order_release);
}

}  // namespace exoctl::device
