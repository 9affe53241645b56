// Aligned frame distance speed: the library's DistanceMatrix (float SoA kernel, multithreaded)
// with uniform and with body-surface joint weights, the same kernel driven tile by tile as the
// streaming path drives it, and the streaming comparison end to end, beside the naive
// single-threaded reference (AlignedDistance per pair, double, atan2) in the same run.
// Run: build/sbmpd_bench --benchmark_filter=Distance
#include <benchmark/benchmark.h>

#include <algorithm>
#include <vector>

#include "core/config/study_config.h"
#include "core/io/parallel.h"
#include "core/pipeline/streaming.h"
#include "core/similarity/distance_matrix.h"
#include "core/synthetic/synthetic.h"

namespace sbmpd {
namespace {

void BM_DistanceMatrix_Naive1T(benchmark::State& state) {
  const auto a = MakeWalkingSkeleton(static_cast<int>(state.range(0)), 10, 0.0);
  const auto b = MakeWalkingSkeleton(static_cast<int>(state.range(0)), 0, 1.0);
  for (auto _ : state) benchmark::DoNotOptimize(DistanceMatrixReference(a, b));
  state.counters["pairs/s"] = benchmark::Counter(double(a.size()) * b.size() * state.iterations(), benchmark::Counter::kIsRate);
}

void BM_DistanceMatrix_Library(benchmark::State& state) {
  const auto a = MakeWalkingSkeleton(static_cast<int>(state.range(0)), 10, 0.0);
  const auto b = MakeWalkingSkeleton(static_cast<int>(state.range(0)), 0, 1.0);
  for (auto _ : state) benchmark::DoNotOptimize(DistanceMatrix(a, b));
  state.counters["pairs/s"] = benchmark::Counter(double(a.size()) * b.size() * state.iterations(), benchmark::Counter::kIsRate);
}

// A self-comparison (the Python binding's `similarity`): the upper triangle computed, the lower
// mirrored from it.
void BM_DistanceMatrix_LibrarySelf(benchmark::State& state) {
  const auto a = MakeWalkingSkeleton(static_cast<int>(state.range(0)), 10, 0.0);
  for (auto _ : state) benchmark::DoNotOptimize(DistanceMatrix(a, a));
  state.counters["pairs/s"] = benchmark::Counter(double(a.size()) * a.size() * state.iterations(), benchmark::Counter::kIsRate);
}

void BM_DistanceMatrix_LibraryWeighted(benchmark::State& state) {
  const auto a = MakeWalkingSkeleton(static_cast<int>(state.range(0)), 10, 0.0);
  const auto b = MakeWalkingSkeleton(static_cast<int>(state.range(0)), 0, 1.0);
  DistanceOptions options;
  options.weights = BuiltInJointWeights("body-surface");
  for (auto _ : state) benchmark::DoNotOptimize(DistanceMatrix(a, b, options));
  state.counters["pairs/s"] = benchmark::Counter(double(a.size()) * b.size() * state.iterations(), benchmark::Counter::kIsRate);
}

// The kernel alone as the streaming path drives it: n x n distances in 512 x 512 tiles, each thread
// writing into its own tile buffer (no n x n matrix, so no page faults), all threads.
void BM_DistanceKernel_Tiles(benchmark::State& state) {
  const int n = static_cast<int>(state.range(0));
  const auto a = MakeWalkingSkeleton(n, 10, 0.0);
  const auto b = MakeWalkingSkeleton(n, 0, 1.0);
  const DistanceKernel kernel(a, b);
  constexpr int64_t kTile = 512;
  const int64_t tiles = (n + kTile - 1) / kTile;
  for (auto _ : state) {
    ParallelFor(0, tiles * tiles, [&](int64_t t) {
      thread_local std::vector<double> buffer(kTile * kTile);
      const int64_t r0 = t / tiles * kTile, c0 = t % tiles * kTile;
      const int64_t r1 = std::min<int64_t>(n, r0 + kTile), c1 = std::min<int64_t>(n, c0 + kTile);
      for (int64_t i = r0; i < r1; ++i) kernel.Row(i, c0, c1, buffer.data() + (i - r0) * kTile);
      benchmark::DoNotOptimize(buffer.data());
    });
  }
  state.counters["pairs/s"] = benchmark::Counter(double(n) * n * state.iterations(), benchmark::Counter::kIsRate);
}

// End to end in memory: poses in -> cuts out (StreamCompare, self, the default study config); the
// rate counts the n (n + 1) / 2 distinct pairs a self-comparison needs.
void BM_StreamCompare_Self(benchmark::State& state) {
  const int n = static_cast<int>(state.range(0));
  const auto a = MakeWalkingSkeleton(n, 10, 0.0);
  const StudyConfig config = DefaultStudyConfig();
  size_t cuts = 0;
  for (auto _ : state) cuts = StreamCompare(a, nullptr, {}, config).found.cuts.size();
  state.counters["pairs/s"] =
      benchmark::Counter(double(n) * (n + 1) / 2 * state.iterations(), benchmark::Counter::kIsRate);
  state.counters["cuts"] = static_cast<double>(cuts);
}

BENCHMARK(BM_DistanceKernel_Tiles)->Arg(3000)->Arg(6000)->Unit(benchmark::kMillisecond)->UseRealTime();
BENCHMARK(BM_StreamCompare_Self)->Arg(3000)->Arg(6000)->Unit(benchmark::kMillisecond)->UseRealTime();
BENCHMARK(BM_DistanceMatrix_Naive1T)->Arg(1000)->Unit(benchmark::kMillisecond)->UseRealTime();
BENCHMARK(BM_DistanceMatrix_Library)->Arg(1000)->Arg(3000)->Unit(benchmark::kMillisecond)->UseRealTime();
BENCHMARK(BM_DistanceMatrix_LibrarySelf)->Arg(3000)->Arg(8000)->Unit(benchmark::kMillisecond)->UseRealTime();
BENCHMARK(BM_DistanceMatrix_LibraryWeighted)->Arg(1000)->Arg(3000)->Unit(benchmark::kMillisecond)->UseRealTime();

}  // namespace
}  // namespace sbmpd
