// Parallel loops over an index range on TBB's work-stealing pool (Debian's libtbb-dev): the
// worker threads are started once per process, not per loop (core/io/parallel_bench.cc). Each
// index is processed exactly once and results go to per-index slots, so output is deterministic
// whatever the thread count or the schedule.
#pragma once

#include <algorithm>
#include <cstdint>
#include <exception>
#include <vector>

#include <oneapi/tbb/blocked_range.h>
#include <oneapi/tbb/parallel_for.h>
#include <oneapi/tbb/partitioner.h>
#include <oneapi/tbb/task_arena.h>

namespace sbmpd {

// Number of worker threads: SBMPD_THREADS if set (>= 1), else hardware concurrency.
int DefaultThreadCount();

// Calls body(i) for i in [begin, end), in chunks of `grain`, on up to `threads` threads (the
// caller's among them). The first exception thrown by any body is rethrown on the caller's thread
// (the chunks not yet started are skipped). A body may itself call ParallelFor.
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
  auto loop = [&] {
    oneapi::tbb::parallel_for(
        oneapi::tbb::blocked_range<int64_t>(0, chunks, 1),
        [&](const oneapi::tbb::blocked_range<int64_t>& r) {
          for (int64_t c = r.begin(); c < r.end(); ++c) {
            const int64_t lo = begin + c * grain, hi = std::min(end, lo + grain);
            for (int64_t i = lo; i < hi; ++i) body(i);
          }
        },
        oneapi::tbb::simple_partitioner());
  };
  if (threads == oneapi::tbb::this_task_arena::max_concurrency()) {
    loop();
  } else {
    oneapi::tbb::task_arena arena(threads);
    arena.execute(loop);
  }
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
