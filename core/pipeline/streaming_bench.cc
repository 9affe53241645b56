// The streaming comparison's speed end to end (docs/streaming.md), beside the kernel alone in
// core/similarity/distance_bench.cc. Run: build/sbmpd_bench --benchmark_filter=StreamCompare
#include <benchmark/benchmark.h>

#include "core/config/study_config.h"
#include "core/pipeline/streaming.h"
#include "core/synthetic/synthetic.h"

namespace sbmpd {
namespace {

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

BENCHMARK(BM_StreamCompare_Self)->Arg(3000)->Arg(6000)->Unit(benchmark::kMillisecond)->UseRealTime();

}  // namespace
}  // namespace sbmpd
