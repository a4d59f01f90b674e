#include "no_malloc.hpp"

#include <Eigen/Core>
#include <atomic>

#if defined(__SANITIZE_ADDRESS__)  // gcc
#define EXOCTL_ASAN 1
#elif defined(__has_feature)
#if __has_feature(address_sanitizer)  // clang
#define EXOCTL_ASAN 1
#endif
#endif

namespace {
std::atomic<std::size_t> g_allocations{0};
}

#ifdef EXOCTL_ASAN
// AddressSanitizer brings its own malloc, calloc and realloc (weak symbols that a definition here
// would replace: memory from glibc's allocator then reaches ASan's free, and the replacement runs
// while ASan's dlsym-ing its interceptors, before its thread state exists). Its allocator calls
// a hook on every allocation (malloc, calloc, realloc, new) instead; the hook is installed before
// main, as the replacement is.
#include <sanitizer/allocator_interface.h>

namespace {
void count_allocation(const volatile void*, std::size_t) {
  g_allocations.fetch_add(1, std::memory_order_relaxed);
}
void ignore_free(const volatile void*) {}  // the install refuses a null hook
const int g_hooks_installed =
    __sanitizer_install_malloc_and_free_hooks(count_allocation, ignore_free);
}  // namespace
#else
extern "C" {
void* __libc_malloc(std::size_t size);
void* __libc_calloc(std::size_t count, std::size_t size);
void* __libc_realloc(void* pointer, std::size_t size);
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
#endif

namespace exoctl::testing {

std::size_t allocation_count() { return g_allocations.load(); }

NoMallocScope::NoMallocScope() : start_(allocation_count()) {
  Eigen::internal::set_is_malloc_allowed(false);
}

NoMallocScope::~NoMallocScope() { Eigen::internal::set_is_malloc_allowed(true); }

std::size_t NoMallocScope::allocations() const { return allocation_count() - start_; }

}  // namespace exoctl::testing
