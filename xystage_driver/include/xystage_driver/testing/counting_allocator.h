// For the no-allocation tests of the real-time path: a replacement of the global operator new that counts the
// allocations made on the calling thread while xystage_driver::testing::g_count_allocations is set. It
// DEFINES the replacement functions: include it in exactly one source file of a test binary. Not installed.
#pragma once

#include <atomic>
#include <cstdint>
#include <cstdlib>
#include <new>

namespace xystage_driver::testing {
/// Set on the thread whose allocations are counted (the loop steps on the test's thread).
inline thread_local bool g_count_allocations = false;
inline std::atomic<std::uint64_t> g_allocations{0};
}  // namespace xystage_driver::testing

void* operator new(std::size_t size) {
  if (xystage_driver::testing::g_count_allocations) xystage_driver::testing::g_allocations.fetch_add(1);
  if (void* p = std::malloc(size == 0 ? 1 : size)) return p;
  throw std::bad_alloc();
}
void operator delete(void* p) noexcept {
  std::free(p);
}
void operator delete(void* p, std::size_t) noexcept {
  std::free(p);
}
