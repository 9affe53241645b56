// A minimal parallel-for over an index range on std::threads. Each index is processed exactly
// once and results go to per-index slots, so output is deterministic whatever the thread count.
#pragma once

#include <algorithm>
#include <atomic>
#include <cstdint>
#include <exception>
#include <mutex>
#include <thread>
#include <vector>

namespace sbmpd {

// Number of worker threads: SBMPD_THREADS if set (>= 1), else hardware concurrency.
int DefaultThreadCount();

// Calls body(i) for i in [begin, end), in chunks of `grain`, on up to `threads` threads.
// The first exception thrown by any body is rethrown on the caller's thread.
template <typename Body>
void ParallelFor(int64_t begin, int64_t end, Body&& body, int64_t grain = 1, int threads = 0) {
  if (end <= begin) return;
  if (threads <= 0) threads = DefaultThreadCount();
  grain = std::max<int64_t>(1, grain);
  const int64_t chunks = (end - begin + grain - 1) / grain;
  threads = static_cast<int>(std::min<int64_t>(threads, chunks));
  if (threads <= 1) {
    for (int64_t i = begin; i < end; ++i) body(i);
    return;
  }
  std::atomic<int64_t> next{0};
  std::exception_ptr error;
  std::mutex error_mutex;
  auto worker = [&]() {
    for (;;) {
      const int64_t c = next.fetch_add(1);
      if (c >= chunks) return;
      const int64_t lo = begin + c * grain, hi = std::min(end, lo + grain);
      try {
        for (int64_t i = lo; i < hi; ++i) body(i);
      } catch (...) {
        std::lock_guard<std::mutex> lock(error_mutex);
        if (!error) error = std::current_exception();
        next.store(chunks);
        return;
      }
    }
  };
  std::vector<std::thread> pool;
  for (int t = 1; t < threads; ++t) pool.emplace_back(worker);
  worker();
  for (auto& th : pool) th.join();
  if (error) std::rethrow_exception(error);
}

// ParallelFor where every index runs (none is cut short by another's exception) and the
// exception rethrown is that of the lowest index that threw: the error a serial loop would have
// met first, whatever the timing (a bad line of a file, a bad cut: the same message every run).
template <typename Body>
void ParallelForFirstErrorInOrder(int64_t begin, int64_t end, Body&& body, int64_t grain = 1, int threads = 0) {
  if (end <= begin) return;
  std::vector<std::exception_ptr> errors(static_cast<size_t>(end - begin));
  ParallelFor(begin, end, [&](int64_t i) {
    try {
      body(i);
    } catch (...) {
      errors[static_cast<size_t>(i - begin)] = std::current_exception();
    }
  }, grain, threads);
  for (const std::exception_ptr& e : errors)
    if (e) std::rethrow_exception(e);
}

}  // namespace sbmpd
