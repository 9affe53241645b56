// Aligned frame distance speed: the library's DistanceMatrix (float SoA kernel, multithreaded)
// with uniform and with body-surface joint weights, beside the naive single-threaded reference
// (AlignedDistance per pair, double, atan2) in the same run.
// Run: build/sbmpd_bench --benchmark_filter=Distance
#include <benchmark/benchmark.h>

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

void BM_DistanceMatrix_LibraryWeighted(benchmark::State& state) {
  const auto a = MakeWalkingSkeleton(static_cast<int>(state.range(0)), 10, 0.0);
  const auto b = MakeWalkingSkeleton(static_cast<int>(state.range(0)), 0, 1.0);
  DistanceOptions options;
  options.weights = BuiltInJointWeights("body-surface");
  for (auto _ : state) benchmark::DoNotOptimize(DistanceMatrix(a, b, options));
  state.counters["pairs/s"] = benchmark::Counter(double(a.size()) * b.size() * state.iterations(), benchmark::Counter::kIsRate);
}

BENCHMARK(BM_DistanceMatrix_Naive1T)->Arg(1000)->Unit(benchmark::kMillisecond)->UseRealTime();
BENCHMARK(BM_DistanceMatrix_Library)->Arg(1000)->Arg(3000)->Unit(benchmark::kMillisecond)->UseRealTime();
BENCHMARK(BM_DistanceMatrix_LibraryWeighted)->Arg(1000)->Arg(3000)->Unit(benchmark::kMillisecond)->UseRealTime();

}  // namespace
}  // namespace sbmpd
