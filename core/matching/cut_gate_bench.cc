// The cut gate's frame distance (core/matching/cut_gate.h): GateFrameDistance against
// AlignedDistance, the reference it replaces for frames with all 25 joints, in the same run;
// and one whole gate evaluation (2m = 4 taps) per cut.
// Run: build/sbmpd_bench --benchmark_filter=Gate
#include <benchmark/benchmark.h>

#include <vector>

#include "core/matching/cut_gate.h"
#include "core/similarity/alignment.h"
#include "core/synthetic/synthetic.h"

namespace sbmpd {
namespace {

void BM_Gate_AlignedDistance(benchmark::State& state) {
  const auto a = MakeWalkingSkeleton(256, 10, 0.0), b = MakeWalkingSkeleton(256, 0, 1.0);
  const JointWeights& w = UniformJointWeights();
  size_t k = 0;
  for (auto _ : state) {
    benchmark::DoNotOptimize(AlignedDistance(a[k & 255], b[(k * 7) & 255], true, kMinCommonJoints, w));
    ++k;
  }
  state.counters["pairs/s"] = benchmark::Counter(double(state.iterations()), benchmark::Counter::kIsRate);
}

void BM_Gate_GateFrameDistance(benchmark::State& state) {
  const auto a = MakeWalkingSkeleton(256, 10, 0.0), b = MakeWalkingSkeleton(256, 0, 1.0);
  DistanceOptions o;
  o.weights = UniformJointWeights();  // as BM_Gate_AlignedDistance
  size_t k = 0;
  for (auto _ : state) {
    benchmark::DoNotOptimize(GateFrameDistance(a[k & 255], b[(k * 7) & 255], o));
    ++k;
  }
  state.counters["pairs/s"] = benchmark::Counter(double(state.iterations()), benchmark::Counter::kIsRate);
}

void BM_Gate_CutDistance(benchmark::State& state) {
  const auto a = MakeWalkingSkeleton(256, 10, 0.0);
  CutSearchOptions o;
  o.max_mean_joint_distance_m = 0.05;
  o.distance.weights = BuiltInJointWeights("body-surface");
  const CutGate gate = CutGate::ForComparison(a, nullptr, {}, o);
  ClipCut c;
  size_t k = 0;
  for (auto _ : state) {
    c.from_frame = static_cast<int64_t>(k & 255);
    c.to_frame = static_cast<int64_t>((k * 7) & 255);
    benchmark::DoNotOptimize(gate.Distance(c));
    ++k;
  }
  state.counters["cuts/s"] = benchmark::Counter(double(state.iterations()), benchmark::Counter::kIsRate);
}

BENCHMARK(BM_Gate_AlignedDistance);
BENCHMARK(BM_Gate_GateFrameDistance);
BENCHMARK(BM_Gate_CutDistance);

}  // namespace
}  // namespace sbmpd
