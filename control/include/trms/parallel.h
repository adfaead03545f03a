// The one deterministic parallel loop of trms (validation's closed-loop runs,
// tuning's candidate evaluations through EvaluateParallel in cmaes.h).
//
// ParallelFor(n, threads, fn) calls fn(i) for i in [0, n), each index at most
// once, on ResolveThreads(threads) threads (never more than n; the calling
// thread is one of them). Indices are handed out in increasing order; results
// are placed by index by the caller, so the outcome does not depend on the
// thread count or the scheduling.
//
// Errors: once some fn(i) has thrown, no further index is started (the ones
// already running finish). After every worker has joined, the exception of the
// lowest index that threw is rethrown. Because indices are handed out in
// order, every index below a throwing one has been run, so which exception
// comes out is deterministic too (the same as the serial loop's), whatever
// the thread count.
//
// std::thread rather than OpenMP/TBB: the loops are coarse (one closed-loop
// run per index) and this keeps the dependency list to the standard library.
#pragma once

#include <cstddef>
#include <functional>

namespace trms {

// The number of threads to use for a requested count: `threads` itself when
// > 0, else ("0: all cores") the hardware's thread count (at least 1). The one
// place where "0 = all cores" is decided.
int ResolveThreads(int threads);

void ParallelFor(size_t n, int threads, const std::function<void(size_t)>& fn);

}  // namespace trms
