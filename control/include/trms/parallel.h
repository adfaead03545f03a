// A minimal deterministic parallel loop: fn(i) for i in [0, n) on `threads`
// threads (0: all cores), each index exactly once; results are placed by
// index by the caller, so the outcome does not depend on the thread count.
// std::thread rather than OpenMP/TBB: the loops are coarse (one closed-loop
// run per index) and this keeps the dependency list to the standard library.
#pragma once

#include <atomic>
#include <exception>
#include <functional>
#include <mutex>
#include <system_error>
#include <thread>
#include <vector>

namespace trms {

inline int ResolveThreads(int threads) {
  if (threads > 0) return threads;
  const unsigned hw = std::thread::hardware_concurrency();
  return hw > 0 ? static_cast<int>(hw) : 1;
}

// Runs fn(i) for every i; the first exception thrown by any fn is rethrown
// after all threads have stopped.
inline void ParallelFor(size_t n, int threads, const std::function<void(size_t)>& fn) {
  const int nt = std::min<int>(ResolveThreads(threads), static_cast<int>(std::max<size_t>(n, 1)));
  if (nt <= 1) {
    for (size_t i = 0; i < n; ++i) fn(i);
    return;
  }
  std::atomic<size_t> next{0};
  std::exception_ptr error;
  std::mutex error_mutex;
  auto worker = [&]() {
    for (;;) {
      const size_t i = next.fetch_add(1);
      if (i >= n) return;
      try {
        fn(i);
      } catch (...) {
        std::lock_guard<std::mutex> lock(error_mutex);
        if (!error) error = std::current_exception();
        next.store(n);
        return;
      }
    }
  };
  std::vector<std::thread> pool;
  for (int t = 0; t < nt; ++t) {
    // A thread the system cannot create (ulimit -u, memory) is not an error:
    // the threads that exist, or this one, do the work.
    try {
      pool.emplace_back(worker);
    } catch (const std::system_error&) {
      break;
    }
  }
  if (pool.empty()) worker();
  for (auto& th : pool) th.join();
  if (error) std::rethrow_exception(error);
}

}  // namespace trms
