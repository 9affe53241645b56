// TGT rate: vertex-pair distances per second (frame pairs x vertices / s) of the fast
// multithreaded float kernel, its single-threaded and portable versions, and the naive
// double-precision single-threaded reference, on the same synthetic avatar-sized input.
//   build/sbmpd_bench --benchmark_filter=Tgt
#include <benchmark/benchmark.h>

#include <cmath>
#include <random>

#include "core/groundtruth/tgt.h"
#include "core/io/parallel.h"

namespace sbmpd {
namespace {

// frames x vertices of a body-like point cloud that moves from frame to frame.
VertexSequence Cloud(int64_t frames, int64_t vertices) {
  std::mt19937 rng(1);
  std::uniform_real_distribution<float> u(-0.25f, 0.25f), h(0.f, 1.75f);
  VertexSequence v;
  v.frames = frames;
  v.vertices = vertices;
  v.xyz.resize(frames * vertices * 3);
  std::vector<float> base(vertices * 3);
  for (auto& b : base) b = u(rng);
  for (int64_t i = 0; i < vertices; ++i) base[3 * i + 2] = h(rng);
  for (int64_t f = 0; f < frames; ++f) {
    const float a = 0.05f * f, c = std::cos(a), s = std::sin(a);
    for (int64_t i = 0; i < vertices; ++i) {
      float* p = v.frame(f) + 3 * i;
      const float swing = 0.1f * std::sin(0.2f * f + i);
      p[0] = c * base[3 * i] - s * base[3 * i + 1] + 0.02f * f + swing;
      p[1] = s * base[3 * i] + c * base[3 * i + 1];
      p[2] = base[3 * i + 2];
    }
  }
  return v;
}

void Report(benchmark::State& state, const VertexSequence& v, bool full_square) {
  const double pairs = full_square ? double(v.frames) * v.frames : double(v.frames) * (v.frames - 1) / 2;
  state.counters["vertex_pair_distances_per_s"] =
      benchmark::Counter(pairs * v.vertices * state.iterations(), benchmark::Counter::kIsRate);
  state.counters["vertices"] = static_cast<double>(v.vertices);
  state.counters["frames"] = static_cast<double>(v.frames);
}

// Fast path, all cores (the avatar of the Blender export has ~3800 vertices).
void BM_TgtFast(benchmark::State& state) {
  const VertexSequence v = Cloud(state.range(0), state.range(1));
  for (auto _ : state) benchmark::DoNotOptimize(VertexDistanceMatrix(v, 0).data());
  Report(state, v, false);
  state.counters["threads"] = DefaultThreadCount();
}
BENCHMARK(BM_TgtFast)->Args({120, 3814})->Args({240, 3814})->Unit(benchmark::kMillisecond)->UseRealTime();

void BM_TgtFastOneThread(benchmark::State& state) {
  const VertexSequence v = Cloud(state.range(0), state.range(1));
  for (auto _ : state) benchmark::DoNotOptimize(VertexDistanceMatrix(v, 1).data());
  Report(state, v, false);
}
BENCHMARK(BM_TgtFastOneThread)->Args({120, 3814})->Unit(benchmark::kMillisecond)->UseRealTime();

void BM_TgtPortableOneThread(benchmark::State& state) {
  const VertexSequence v = Cloud(state.range(0), state.range(1));
  for (auto _ : state) benchmark::DoNotOptimize(VertexDistanceMatrix(v, 1, nullptr, TgtKernel::kPortable).data());
  Report(state, v, false);
}
BENCHMARK(BM_TgtPortableOneThread)->Args({120, 3814})->Unit(benchmark::kMillisecond)->UseRealTime();

// The naive reference: double, atan2/cos/sin per pair, full square, one thread.
void BM_TgtNaiveReference(benchmark::State& state) {
  const VertexSequence v = Cloud(state.range(0), state.range(1));
  for (auto _ : state) benchmark::DoNotOptimize(VertexDistanceMatrixReference(v).data());
  Report(state, v, true);
}
BENCHMARK(BM_TgtNaiveReference)->Args({120, 3814})->Unit(benchmark::kMillisecond)->UseRealTime();

}  // namespace
}  // namespace sbmpd
