#include "core/groundtruth/tgt.h"

#include <algorithm>
#include <cmath>
#include <numeric>
#include <stdexcept>

#if defined(__x86_64__) || defined(__i386__)
#include <immintrin.h>
#define SBMPD_TGT_X86 1
#endif

#include "core/io/parallel.h"
#include "core/similarity/temporal_filter.h"

namespace sbmpd {
namespace {

constexpr int64_t kLanes = 16;  // SoA arrays padded with zeros to a multiple of this

// All frames in SoA layout: for frame f, x, y, z each hold `stride` floats (V values, zero
// padded), x and y centred on the frame's x-y vertex mean. Padding adds zero to every sum.
struct PackedFrames {
  int64_t frames = 0, vertices = 0, stride = 0;
  std::vector<float> data;  // frame f at data[f * 3 * stride]: x[stride], y[stride], z[stride]
  const float* x(int64_t f) const { return data.data() + f * 3 * stride; }
  const float* y(int64_t f) const { return x(f) + stride; }
  const float* z(int64_t f) const { return x(f) + 2 * stride; }
};

PackedFrames Pack(const VertexSequence& v, int threads) {
  PackedFrames p;
  p.frames = v.frames;
  p.vertices = v.vertices;
  p.stride = (v.vertices + kLanes - 1) / kLanes * kLanes;
  p.data.assign(static_cast<size_t>(p.frames * 3 * p.stride), 0.f);
  ParallelFor(0, v.frames, [&](int64_t f) {
    const float* src = v.frame(f);
    double cx = 0, cy = 0;
    for (int64_t i = 0; i < v.vertices; ++i) {
      cx += src[3 * i];
      cy += src[3 * i + 1];
    }
    cx /= static_cast<double>(v.vertices);
    cy /= static_cast<double>(v.vertices);
    float* x = p.data.data() + f * 3 * p.stride;
    float* y = x + p.stride;
    float* z = y + p.stride;
    for (int64_t i = 0; i < v.vertices; ++i) {
      x[i] = static_cast<float>(src[3 * i] - cx);
      y[i] = static_cast<float>(src[3 * i + 1] - cy);
      z[i] = src[3 * i + 2];
    }
  }, 4, threads);
  return p;
}

// Rotation of the closed-form yaw alignment from its two sums (cos, sin without trig);
// identity when the sums vanish (a degenerate, e.g. all-vertices-on-the-axis, frame).
inline void RotationFromSums(double sxx, double sxy, float* c, float* s) {
  const double r = std::sqrt(sxx * sxx + sxy * sxy);
  *c = r > 0 ? static_cast<float>(sxx / r) : 1.f;
  *s = r > 0 ? static_cast<float>(sxy / r) : 0.f;
}

// Portable kernel: 16 independent lanes, which compilers keep in vector registers.
double PairDistancePortable(const PackedFrames& p, int64_t r, int64_t s) {
  const float *ax = p.x(r), *ay = p.y(r), *az = p.z(r), *bx = p.x(s), *by = p.y(s), *bz = p.z(s);
  float sxx[kLanes] = {}, sxy[kLanes] = {};
  for (int64_t i = 0; i < p.stride; i += kLanes) {
    for (int k = 0; k < kLanes; ++k) {
      sxx[k] += ax[i + k] * bx[i + k] + ay[i + k] * by[i + k];
      sxy[k] += ay[i + k] * bx[i + k] - ax[i + k] * by[i + k];
    }
  }
  float c, sn;
  RotationFromSums(std::accumulate(sxx, sxx + kLanes, 0.0), std::accumulate(sxy, sxy + kLanes, 0.0), &c, &sn);
  float sum[kLanes] = {};
  for (int64_t i = 0; i < p.stride; i += kLanes) {
    for (int k = 0; k < kLanes; ++k) {
      const float dx = ax[i + k] - (c * bx[i + k] - sn * by[i + k]);
      const float dy = ay[i + k] - (sn * bx[i + k] + c * by[i + k]);
      const float dz = az[i + k] - bz[i + k];
      sum[k] += std::sqrt(dx * dx + dy * dy + dz * dz);
    }
  }
  return std::accumulate(sum, sum + kLanes, 0.0) / static_cast<double>(p.vertices);
}

#ifdef SBMPD_TGT_X86
__attribute__((target("avx2,fma"))) inline double HorizontalSum(__m256 v) {
  alignas(32) float t[8];
  _mm256_store_ps(t, v);
  double s = 0;
  for (float f : t) s += f;
  return s;
}

// AVX2 + FMA kernel: 2 x 8 lanes per pass.
__attribute__((target("avx2,fma"))) double PairDistanceAvx2(const PackedFrames& p, int64_t r, int64_t s) {
  const float *ax = p.x(r), *ay = p.y(r), *az = p.z(r), *bx = p.x(s), *by = p.y(s), *bz = p.z(s);
  __m256 sxx0 = _mm256_setzero_ps(), sxx1 = _mm256_setzero_ps();
  __m256 sxy0 = _mm256_setzero_ps(), sxy1 = _mm256_setzero_ps();
  for (int64_t i = 0; i < p.stride; i += 16) {
    const __m256 ax0 = _mm256_loadu_ps(ax + i), ax1 = _mm256_loadu_ps(ax + i + 8);
    const __m256 ay0 = _mm256_loadu_ps(ay + i), ay1 = _mm256_loadu_ps(ay + i + 8);
    const __m256 bx0 = _mm256_loadu_ps(bx + i), bx1 = _mm256_loadu_ps(bx + i + 8);
    const __m256 by0 = _mm256_loadu_ps(by + i), by1 = _mm256_loadu_ps(by + i + 8);
    sxx0 = _mm256_fmadd_ps(ax0, bx0, _mm256_fmadd_ps(ay0, by0, sxx0));
    sxx1 = _mm256_fmadd_ps(ax1, bx1, _mm256_fmadd_ps(ay1, by1, sxx1));
    sxy0 = _mm256_fmadd_ps(ay0, bx0, _mm256_fnmadd_ps(ax0, by0, sxy0));
    sxy1 = _mm256_fmadd_ps(ay1, bx1, _mm256_fnmadd_ps(ax1, by1, sxy1));
  }
  float c, sn;
  RotationFromSums(HorizontalSum(_mm256_add_ps(sxx0, sxx1)), HorizontalSum(_mm256_add_ps(sxy0, sxy1)), &c, &sn);
  const __m256 vc = _mm256_set1_ps(c), vs = _mm256_set1_ps(sn);
  __m256 sum0 = _mm256_setzero_ps(), sum1 = _mm256_setzero_ps();
  for (int64_t i = 0; i < p.stride; i += 16) {
    for (int h = 0; h < 2; ++h) {
      const int64_t k = i + 8 * h;
      const __m256 bxv = _mm256_loadu_ps(bx + k), byv = _mm256_loadu_ps(by + k);
      // a - Rz b:  dx = ax - (c bx - s by),  dy = ay - (s bx + c by)
      const __m256 dx = _mm256_sub_ps(_mm256_loadu_ps(ax + k), _mm256_fmsub_ps(vc, bxv, _mm256_mul_ps(vs, byv)));
      const __m256 dy = _mm256_sub_ps(_mm256_loadu_ps(ay + k), _mm256_fmadd_ps(vs, bxv, _mm256_mul_ps(vc, byv)));
      const __m256 dz = _mm256_sub_ps(_mm256_loadu_ps(az + k), _mm256_loadu_ps(bz + k));
      const __m256 d = _mm256_sqrt_ps(_mm256_fmadd_ps(dx, dx, _mm256_fmadd_ps(dy, dy, _mm256_mul_ps(dz, dz))));
      if (h == 0) sum0 = _mm256_add_ps(sum0, d);
      else sum1 = _mm256_add_ps(sum1, d);
    }
  }
  return HorizontalSum(_mm256_add_ps(sum0, sum1)) / static_cast<double>(p.vertices);
}

bool HasAvx2() {
  static const bool has = __builtin_cpu_supports("avx2") && __builtin_cpu_supports("fma");
  return has;
}
#endif

}  // namespace

const char* TgtKernelName(TgtKernel kernel) {
#ifdef SBMPD_TGT_X86
  if (kernel == TgtKernel::kAuto && HasAvx2()) return "avx2-fma";
#endif
  (void)kernel;
  return "portable";
}

MatrixRM VertexDistanceMatrix(const VertexSequence& v, int threads,
                              const std::function<void(int64_t)>& progress_rows, TgtKernel which) {
  const PackedFrames p = Pack(v, threads);
  const int64_t n = v.frames;
  MatrixRM out = MatrixRM::Zero(n, n);
  auto kernel = &PairDistancePortable;
  (void)which;
#ifdef SBMPD_TGT_X86
  if (which == TgtKernel::kAuto && HasAvx2()) kernel = &PairDistanceAvx2;
#endif
  // Tiles of kTile rows: the column frame is read once from memory and used kTile times while it
  // sits in cache. Tiles are handed out dynamically (the triangle makes early tiles longer).
  constexpr int64_t kTile = 4;
  const int64_t tiles = (n + kTile - 1) / kTile;
  ParallelFor(0, tiles, [&](int64_t t) {
    const int64_t r0 = t * kTile, r1 = std::min(n, r0 + kTile);
    for (int64_t s = r0; s < n; ++s) {
      for (int64_t r = r0; r < r1 && r < s; ++r) {
        const double d = kernel(p, r, s);
        out(r, s) = d;
        out(s, r) = d;
      }
    }
    if (progress_rows) progress_rows(r1 - r0);
  }, 1, threads);
  return out;
}

double VertexFrameDistance(const float* a, const float* b, int64_t vertices) {
  double car[2] = {0, 0}, cbr[2] = {0, 0};
  for (int64_t i = 0; i < vertices; ++i) {
    car[0] += a[3 * i];
    car[1] += a[3 * i + 1];
    cbr[0] += b[3 * i];
    cbr[1] += b[3 * i + 1];
  }
  for (double* c : {car, cbr}) {
    c[0] /= static_cast<double>(vertices);
    c[1] /= static_cast<double>(vertices);
  }
  double sxx = 0, sxy = 0;
  for (int64_t i = 0; i < vertices; ++i) {
    const double x = a[3 * i] - car[0], y = a[3 * i + 1] - car[1];
    const double xp = b[3 * i] - cbr[0], yp = b[3 * i + 1] - cbr[1];
    sxx += x * xp + y * yp;
    sxy += y * xp - x * yp;
  }
  const double theta = std::atan2(sxy, sxx), c = std::cos(theta), s = std::sin(theta);
  double sum = 0;
  for (int64_t i = 0; i < vertices; ++i) {
    const double xp = b[3 * i] - cbr[0], yp = b[3 * i + 1] - cbr[1];
    const double tx = c * xp - s * yp + car[0], ty = s * xp + c * yp + car[1];
    const double dx = a[3 * i] - tx, dy = a[3 * i + 1] - ty, dz = a[3 * i + 2] - double(b[3 * i + 2]);
    sum += std::sqrt(dx * dx + dy * dy + dz * dz);
  }
  return sum / static_cast<double>(vertices);
}

MatrixRM VertexDistanceMatrixReference(const VertexSequence& v) {
  const int64_t n = v.frames;
  MatrixRM out(n, n);
  for (int64_t r = 0; r < n; ++r) {
    for (int64_t s = 0; s < n; ++s) out(r, s) = VertexFrameDistance(v.frame(r), v.frame(s), v.vertices);
  }
  return out;
}

TemporalGroundTruth ComputeTgt(const VertexSequence& v, const std::vector<int64_t>& clip_frames, int window_m,
                               int threads, const std::function<void(int64_t)>& progress_rows) {
  TemporalGroundTruth t;
  t.metres = TemporalFilterBlocks(VertexDistanceMatrix(v, threads, progress_rows), clip_frames, clip_frames, window_m);
  t.normalized = NormalizeByMax(t.metres, &t.max_metres);
  return t;
}

}  // namespace sbmpd
