// A minimal parallel loop for the renderer: indices are handed out one at a time from an atomic
// counter to a few std::threads. Work items must write disjoint outputs and draw their random numbers
// from their own SampleStream, so that the result does not depend on the number of threads or the
// order in which items run.
#pragma once

#include <functional>

namespace presight::sim {

// The thread count to use for `requested` (0 = one per hardware thread, at least 1).
int ResolveThreadCount(int requested);

// Calls body(i) for every i in [0, count), on ResolveThreadCount(threads) threads (the calling thread
// included). Returns when all calls have returned.
void ParallelFor(int count, int threads, const std::function<void(int)>& body);

}  // namespace presight::sim
