// Aligned frame distance speed: the library's DistanceMatrix (float SoA kernel, multithreaded)
// with uniform and with body-surface joint weights, and the same kernel driven tile by tile as
// the streaming path drives it, beside the naive single-threaded reference (AlignedDistance per
// pair, double, atan2) in the same run. The streaming comparison end to end is
// core/pipeline/streaming_bench.cc.
// Run: build/sbmpd_bench --benchmark_filter=Distance
#include <benchmark/benchmark.h>

#include <algorithm>
#include <vector>

#include "core/io/parallel.h"
#include "core/similarity/distance_matrix.h"
#include "core/synthetic/synthetic.h"

namespace sbmpd {
namespace {

// The unweighted poster distance (the options' default is the config's body-surface set).
DistanceOptions Uniform() {
  DistanceOptions o;
  o.weights = UniformJointWeights();
  return o;
}

void BM_DistanceMatrix_Naive1T(benchmark::State& state) {
  const auto a = MakeWalkingSkeleton(static_cast<int>(state.range(0)), 10, 0.0);
  const auto b = MakeWalkingSkeleton(static_cast<int>(state.range(0)), 0, 1.0);
  for (auto _ : state) benchmark::DoNotOptimize(DistanceMatrixReference(a, b, Uniform()));
  state.counters["pairs/s"] = benchmark::Counter(double(a.size()) * b.size() * state.iterations(), benchmark::Counter::kIsRate);
}

void BM_DistanceMatrix_Library(benchmark::State& state) {
  const auto a = MakeWalkingSkeleton(static_cast<int>(state.range(0)), 10, 0.0);
  const auto b = MakeWalkingSkeleton(static_cast<int>(state.range(0)), 0, 1.0);
  for (auto _ : state) benchmark::DoNotOptimize(DistanceMatrix(a, b, Uniform()));
  state.counters["pairs/s"] = benchmark::Counter(double(a.size()) * b.size() * state.iterations(), benchmark::Counter::kIsRate);
}

// A self-comparison (the Python binding's `similarity`): the upper triangle computed, the lower
// mirrored from it.
void BM_DistanceMatrix_LibrarySelf(benchmark::State& state) {
  const auto a = MakeWalkingSkeleton(static_cast<int>(state.range(0)), 10, 0.0);
  for (auto _ : state) benchmark::DoNotOptimize(DistanceMatrix(a, a, Uniform()));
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
  const DistanceOptions uniform = Uniform();
  const DistanceKernel kernel(a, b, uniform);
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

BENCHMARK(BM_DistanceKernel_Tiles)->Arg(3000)->Arg(6000)->Unit(benchmark::kMillisecond)->UseRealTime();
BENCHMARK(BM_DistanceMatrix_Naive1T)->Arg(1000)->Unit(benchmark::kMillisecond)->UseRealTime();
BENCHMARK(BM_DistanceMatrix_Library)->Arg(1000)->Arg(3000)->Unit(benchmark::kMillisecond)->UseRealTime();
BENCHMARK(BM_DistanceMatrix_LibrarySelf)->Arg(3000)->Arg(8000)->Unit(benchmark::kMillisecond)->UseRealTime();
BENCHMARK(BM_DistanceMatrix_LibraryWeighted)->Arg(1000)->Arg(3000)->Unit(benchmark::kMillisecond)->UseRealTime();

}  // namespace
}  // namespace sbmpd
