#include "no_malloc.hpp"

#include <Eigen/Core>

#include <atomic>

extern "C" {
void* __libc_malloc(std::size_t size);
void* __libc_calloc(std::size_t count, std::size_t size);
void* __libc_realloc(void* pointer, std::size_t size);
}

namespace {
std::atomic<std::size_t> g_allocations{0};
}

extern "C" void* malloc(std::size_t size) {
  g_allocations.fetch_add(1, std::memory_order_relaxed);
  return __libc_malloc(size);
}
extern "C" void* calloc(std::size_t count, std::size_t size) {
  g_allocations.fetch_add(1, std::memory_order_relaxed);
  return __libc_calloc(count, size);
}
extern "C" void* realloc(void* pointer, std::size_t size) {
  g_allocations.fetch_add(1, std::memory_order_relaxed);
  return __libc_realloc(pointer, size);
}

namespace exoctl::testing {

std::size_t allocation_count() { return g_allocations.load(); }

NoMallocScope::NoMallocScope() : start_(allocation_count()) {
  Eigen::internal::set_is_malloc_allowed(false);
}

NoMallocScope::~NoMallocScope() { Eigen::internal::set_is_malloc_allowed(true); }

std::size_t NoMallocScope::allocations() const { return allocation_count() - start_; }

}  // namespace exoctl::testing
