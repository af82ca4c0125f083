// Counting the C++ heap allocations of a code path, for tests that a real-time or per-frame path does
// not allocate.
//
// Linking the presight::testing_allocation object library into a test binary replaces the global C++
// allocation functions (every operator new and delete) with counting ones; allocations made in C
// (malloc, a driver's own) are not counted. Only one such test binary per path: the replacement is
// process-wide.
#pragma once

#include <cstdint>
#include <utility>

namespace presight::testing {

// Starts counting allocations on every thread, from zero.
void StartCountingAllocations();
// Stops counting and returns the allocations since StartCountingAllocations.
int64_t StopCountingAllocations();

// The allocations made while `body` runs.
template <typename F>
int64_t AllocationsDuring(F&& body) {
  StartCountingAllocations();
  std::forward<F>(body)();
  return StopCountingAllocations();
}

}  // namespace presight::testing
