// ParallelFor's own cost: many small parallel loops (the per-frame and per-block loops of
// triangulation and the take library) and one large one. Run:
// build/sbmpd_bench --benchmark_filter=ParallelFor
#include <benchmark/benchmark.h>

#include <cmath>
#include <vector>

#include "core/io/parallel.h"

namespace sbmpd {
namespace {

// `state.range(0)` indices of ~1 us of work each, one parallel loop per iteration.
void BM_ParallelFor(benchmark::State& state) {
  const int64_t n = state.range(0);
  std::vector<double> out(static_cast<size_t>(n));
  for (auto _ : state) {
    ParallelFor(0, n, [&](int64_t i) {
      double x = static_cast<double>(i);
      for (int k = 0; k < 200; ++k) x = std::sqrt(x + k);
      out[static_cast<size_t>(i)] = x;
    });
    benchmark::DoNotOptimize(out.data());
  }
  state.SetItemsProcessed(static_cast<int64_t>(state.iterations()) * n);
}

BENCHMARK(BM_ParallelFor)->Arg(16)->Arg(256)->Arg(65536)->UseRealTime();

}  // namespace
}  // namespace sbmpd
