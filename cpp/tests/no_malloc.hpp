#pragma once
// Counts every heap allocation of the process, including those inside pinocchio's shared
// libraries, which Eigen's EIGEN_RUNTIME_NO_MALLOC check can not see: malloc, calloc and
// realloc are interposed in this test binary and forward to glibc (under AddressSanitizer, which
// owns malloc, its allocator's hook counts instead).
#include <cstddef>

namespace exoctl::testing {

/// Heap allocations made since the process started.
std::size_t allocation_count();

/// Forbids allocation for its lifetime: Eigen asserts on one, and allocation_count() moves.
class NoMallocScope {
 public:
  NoMallocScope();
  ~NoMallocScope();
  /// Allocations made inside the scope so far.
  std::size_t allocations() const;

 private:
  std::size_t start_;
};

}  // namespace exoctl::testing
