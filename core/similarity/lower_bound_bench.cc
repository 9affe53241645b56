// The alignment-free lower bound (core/similarity/lower_bound.h) on a repeated walk (1,200 frames,
// the worst case for pruning: every cycle matches every other), against the exact aligned
// distance in the same run: pairs/s of each, the mean LB / S, and the share of pairs each rules
// out at the cut gate's 5 cm mean joint distance (S > 25 x 0.05 m; no temporal filter).
// Run: build/sbmpd_bench --benchmark_filter=LowerBound
#include <benchmark/benchmark.h>

#include <cmath>
#include <vector>

#include "core/similarity/alignment.h"
#include "core/similarity/lower_bound.h"
#include "core/synthetic/synthetic.h"

namespace sbmpd {
namespace {

constexpr int kFrames = 1200;
constexpr double kGate = kNumJoints * 0.05;

void BM_LowerBound_Pairs(benchmark::State& state) {
  const auto a = MakeWalkingSkeleton(kFrames, 0, 0.0);
  const JointWeights& w = UniformJointWeights();
  const auto f = FrameBoundFeatures(a, w);
  double pruned = 0;
  for (auto _ : state) {
    pruned = 0;
    for (int i = 0; i < kFrames; ++i)
      for (int j = 0; j < kFrames; ++j) pruned += DistanceLowerBound(f[i], f[j], w) > kGate;
  }
  state.counters["pairs/s"] = benchmark::Counter(double(kFrames) * kFrames * state.iterations(), benchmark::Counter::kIsRate);
  state.counters["pruned_share"] = pruned / (double(kFrames) * kFrames);
  double ratio = 0;
  int64_t n = 0;
  for (int i = 0; i < kFrames; i += 7)
    for (int j = 0; j < kFrames; j += 5) {
      const double s = AlignedDistance(a[i], a[j], true, kMinCommonJoints, w);
      if (s > 0) ratio += DistanceLowerBound(f[i], f[j], w) / s, ++n;
    }
  state.counters["mean_lb_over_s"] = ratio / n;
}

void BM_LowerBound_ExactPairs(benchmark::State& state) {
  const auto a = MakeWalkingSkeleton(kFrames, 0, 0.0);
  const JointWeights& w = UniformJointWeights();
  double pruned = 0;
  for (auto _ : state) {
    pruned = 0;
    for (int i = 0; i < kFrames; ++i)
      for (int j = 0; j < kFrames; ++j) pruned += AlignedDistance(a[i], a[j], true, kMinCommonJoints, w) > kGate;
  }
  state.counters["pairs/s"] = benchmark::Counter(double(kFrames) * kFrames * state.iterations(), benchmark::Counter::kIsRate);
  state.counters["pruned_share"] = pruned / (double(kFrames) * kFrames);
}

BENCHMARK(BM_LowerBound_Pairs)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_LowerBound_ExactPairs)->Unit(benchmark::kMillisecond);

}  // namespace
}  // namespace sbmpd
