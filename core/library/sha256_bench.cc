// SHA-256 speed: the take library hashes every take's skeleton CSV (a one-hour take's is ~100 MB)
// when it is added and when `list` / `cuts` verify it. Run: build/sbmpd_bench --benchmark_filter=Sha256
#include <benchmark/benchmark.h>

#include <string>

#include "core/library/sha256.h"

namespace sbmpd {
namespace {

void BM_Sha256(benchmark::State& state) {
  std::string bytes(static_cast<size_t>(state.range(0)), '\0');
  for (size_t k = 0; k < bytes.size(); ++k) bytes[k] = static_cast<char>((k * 2654435761u) >> 24);
  for (auto _ : state) benchmark::DoNotOptimize(Sha256Hex(bytes));
  state.SetBytesProcessed(static_cast<int64_t>(state.iterations()) * state.range(0));
}

BENCHMARK(BM_Sha256)->Arg(4 << 10)->Arg(16 << 20)->Unit(benchmark::kMillisecond);

}  // namespace
}  // namespace sbmpd
