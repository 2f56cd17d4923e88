// SPDX-License-Identifier: MIT
#pragma once
// Allocation guard for tests (after Drake's LimitMalloc): counts heap allocations made by the
// current thread while a guard is alive, so a test can assert that a real-time step never
// allocates.
//
//   hapticon::test::AllocationGuard guard;   // arms counting on this thread
//   estimator->step(in, out);
//   EXPECT_EQ(guard.count(), 0);
//
// The replacement operator new/delete must be defined in exactly one translation unit per test
// executable: tests/core/alloc_guard_impl.cpp does it for hapticon_core_tests by defining
// HAPTICON_ALLOC_GUARD_IMPLEMENTATION before including this header. Other executables that
// want the guard add such a file to their own folder.
//
// Threads: counting is per thread (a thread_local flag); the counter itself is atomic.

#include <atomic>
#include <cstddef>
#include <cstdlib>
#include <new>

namespace hapticon::test {

inline std::atomic<long>& allocationCounter() {
  static std::atomic<long> counter{0};
  return counter;
}
inline thread_local int alloc_guard_depth = 0;

inline void noteAllocation() {
  if (alloc_guard_depth > 0) allocationCounter().fetch_add(1, std::memory_order_relaxed);
}

class AllocationGuard {
 public:
  AllocationGuard() : start_(allocationCounter().load()) { ++alloc_guard_depth; }
  ~AllocationGuard() { --alloc_guard_depth; }
  AllocationGuard(const AllocationGuard&) = delete;
  AllocationGuard& operator=(const AllocationGuard&) = delete;
  // Allocations made on this thread since the guard was created.
  long count() const { return allocationCounter().load() - start_; }

 private:
  long start_;
};

}  // namespace hapticon::test

#ifdef HAPTICON_ALLOC_GUARD_IMPLEMENTATION
void* operator new(std::size_t size) {
  hapticon::test::noteAllocation();
  if (void* p = std::malloc(size ? size : 1)) return p;
  throw std::bad_alloc();
}
void* operator new[](std::size_t size) {
  hapticon::test::noteAllocation();
  if (void* p = std::malloc(size ? size : 1)) return p;
  throw std::bad_alloc();
}
void* operator new(std::size_t size, const std::nothrow_t&) noexcept {
  hapticon::test::noteAllocation();
  return std::malloc(size ? size : 1);
}
void* operator new[](std::size_t size, const std::nothrow_t&) noexcept {
  hapticon::test::noteAllocation();
  return std::malloc(size ? size : 1);
}
void operator delete(void* p) noexcept {
  std::free(p);
}
void operator delete[](void* p) noexcept {
  std::free(p);
}
void operator delete(void* p, std::size_t) noexcept {
  std::free(p);
}
void operator delete[](void* p, std::size_t) noexcept {
  std::free(p);
}
#endif
