#include "core/similarity/distance_matrix.h"

#include <algorithm>
#include <cmath>
#include <cstring>
#include <memory>
#include <string>

#include "core/io/error.h"
#include "core/io/parallel.h"
#include "core/similarity/alignment.h"

namespace sbmpd {
namespace {

// The fast path: frame pairs whose 25 joints are all present. Frames of b are packed in blocks
// of kLanes columns, joint-major (x[joint][lane]), centred on their own x-y centroid, in float;
// one row of a is then compared with kLanes columns at once, every operation "vertical" across
// lanes (no horizontal sums), so the compiler vectorises it fully (AVX-512 / AVX2 / SSE2 clones
// chosen at run time).
constexpr int kLanes = 32;

struct CentredFrame {
  bool full = false;
  float x[kNumJoints], y[kNumJoints], z[kNumJoints];
  float wx[kNumJoints], wy[kNumJoints];  // r_j x_j, r_j y_j: a row's terms of the yaw sums
};

// The relative joint weights r_j (exactly 1 when uniform) and the factor 25 / sum_j r_j turning the
// weighted sum over the 25 joints into S (docs/joint-weights.md).
struct KernelWeights {
  float r[kNumJoints];
  float scale;
};

KernelWeights MakeKernelWeights(const JointWeights& weights) {
  KernelWeights k;
  double sum = 0;
  for (int j = 0; j < kNumJoints; ++j) {
    k.r[j] = static_cast<float>(weights.relative(j));
    sum += weights.relative(j);
  }
  k.scale = static_cast<float>(kNumJoints / sum);
  return k;
}

// A frame with all 25 joints, centred on its weighted x-y centroid (as AlignYaw centres it).
CentredFrame Centre(const Pose& p, const JointWeights& weights) {
  CentredFrame f;
  double cx = 0, cy = 0, wsum = 0;
  for (int j = 0; j < kNumJoints; ++j) {
    if (!JointPresent(p, j)) return f;
    const double w = weights.relative(j);
    cx += w * p[j].x();
    cy += w * p[j].y();
    wsum += w;
  }
  f.full = true;
  cx /= wsum;
  cy /= wsum;
  for (int j = 0; j < kNumJoints; ++j) {
    f.x[j] = static_cast<float>(p[j].x() - cx);
    f.y[j] = static_cast<float>(p[j].y() - cy);
    f.z[j] = static_cast<float>(p[j].z());
    const float r = static_cast<float>(weights.relative(j));
    f.wx[j] = r * f.x[j];
    f.wy[j] = r * f.y[j];
  }
  return f;
}

struct alignas(64) ColumnBlock {
  float x[kNumJoints][kLanes], y[kNumJoints][kLanes], z[kNumJoints][kLanes];
};

// out[l] = aligned distance of frame a to lane l of the block (same math as AlignedDistance:
// closed-form weighted yaw from the centred x-y sums, then the weighted sum of unsquared 3D
// distances, scaled by 25 / sum_j r_j). The weights of the yaw sums are folded into a's wx, wy.
__attribute__((target_clones("avx512f", "avx2", "default")))
void RowAgainstBlock(const CentredFrame& a, const ColumnBlock& b, const KernelWeights& w, float* out) {
  float sxx[kLanes] = {}, sxy[kLanes] = {};
  for (int j = 0; j < kNumJoints; ++j) {
    const float ax = a.wx[j], ay = a.wy[j];
    for (int l = 0; l < kLanes; ++l) {
      sxx[l] += ax * b.x[j][l] + ay * b.y[j][l];
      sxy[l] += ay * b.x[j][l] - ax * b.y[j][l];
    }
  }
  float c[kLanes], s[kLanes], sum[kLanes] = {};
  for (int l = 0; l < kLanes; ++l) {
    const float r2 = sxx[l] * sxx[l] + sxy[l] * sxy[l];
    const float inv = r2 > 0.f ? 1.f / std::sqrt(r2) : 0.f;
    c[l] = r2 > 0.f ? sxx[l] * inv : 1.f;
    s[l] = sxy[l] * inv;
  }
  for (int j = 0; j < kNumJoints; ++j) {
    const float ax = a.x[j], ay = a.y[j], az = a.z[j], r = w.r[j];
    for (int l = 0; l < kLanes; ++l) {
      const float dx = ax - (c[l] * b.x[j][l] - s[l] * b.y[j][l]);
      const float dy = ay - (s[l] * b.x[j][l] + c[l] * b.y[j][l]);
      const float dz = az - b.z[j][l];
      sum[l] += r * std::sqrt(dx * dx + dy * dy + dz * dz);
    }
  }
  for (int l = 0; l < kLanes; ++l) out[l] = sum[l] * w.scale;
}

}  // namespace

struct DistanceKernel::Impl {
  const std::vector<Pose>* a = nullptr;
  const std::vector<Pose>* b = nullptr;
  DistanceOptions options;
  KernelWeights kernel_weights;
  std::vector<CentredFrame> ca, cb_storage;
  const std::vector<CentredFrame>* cb = nullptr;
  std::vector<ColumnBlock> packed;
  std::vector<uint8_t> block_full;  // per column block: every lane a frame with all 25 joints
  int64_t phase = 0;                 // column j is lane (j + phase) % kLanes of block (j + phase) / kLanes
  bool fast_ok = false;
};

DistanceKernel::DistanceKernel(const std::vector<Pose>& a, const std::vector<Pose>& b, const DistanceOptions& options,
                               int column_phase)
    : impl_(std::make_unique<Impl>()) {
  Impl& k = *impl_;
  if (column_phase < 0 || column_phase >= kLanes)
    throw Error("distance kernel: column phase " + std::to_string(column_phase) + " is outside [0, " +
                std::to_string(kLanes) + ")");
  k.phase = column_phase;
  k.a = &a;
  k.b = &b;
  k.options = options;
  const JointWeights& weights = k.options.weights;
  k.kernel_weights = MakeKernelWeights(weights);
  // The frames are prepared in parallel (one hour of capture: ~0.1 s a side on one thread).
  auto centre_all = [&](const std::vector<Pose>& poses, std::vector<CentredFrame>* out) {
    out->resize(poses.size());
    ParallelFor(0, static_cast<int64_t>(poses.size()), [&](int64_t i) {
      (*out)[static_cast<size_t>(i)] = Centre(poses[static_cast<size_t>(i)], weights);
    }, 4096, options.threads);
  };
  centre_all(a, &k.ca);
  if (&a == &b) {
    k.cb = &k.ca;
  } else {
    centre_all(b, &k.cb_storage);
    k.cb = &k.cb_storage;
  }
  const std::vector<CentredFrame>& cb = *k.cb;
  const int64_t m = static_cast<int64_t>(b.size());
  // Column blocks of b (unused lanes and incomplete frames are zero: their results are ignored),
  // shifted by the phase: block blk holds the columns blk * kLanes - phase + [0, kLanes).
  const int64_t blocks = (m + k.phase + kLanes - 1) / kLanes;
  k.packed.resize(static_cast<size_t>(blocks));
  k.block_full.assign(static_cast<size_t>(blocks), 1);
  ParallelFor(0, blocks, [&](int64_t blk) {
    ColumnBlock& B = k.packed[static_cast<size_t>(blk)];
    std::memset(&B, 0, sizeof B);
    for (int l = 0; l < kLanes; ++l) {
      const int64_t col = blk * kLanes + l - k.phase;
      if (col < 0 || col >= m || !cb[static_cast<size_t>(col)].full) {
        k.block_full[static_cast<size_t>(blk)] = 0;
        continue;
      }
      for (int j = 0; j < kNumJoints; ++j) {
        B.x[j][l] = cb[static_cast<size_t>(col)].x[j];
        B.y[j][l] = cb[static_cast<size_t>(col)].y[j];
        B.z[j][l] = cb[static_cast<size_t>(col)].z[j];
      }
    }
  }, 64, options.threads);
  // Without alignment the raw coordinates are compared, so the centred fast path does not apply.
  k.fast_ok = k.options.align && k.options.min_common_joints <= kNumJoints;
}

DistanceKernel::~DistanceKernel() = default;

int64_t DistanceKernel::rows() const { return static_cast<int64_t>(impl_->a->size()); }
int64_t DistanceKernel::cols() const { return static_cast<int64_t>(impl_->b->size()); }

int64_t DistanceKernel::PreparedBytesPerFrame() {
  return static_cast<int64_t>(sizeof(CentredFrame) + sizeof(ColumnBlock) / kLanes);
}

void DistanceKernel::Row(int64_t i, int64_t j0, int64_t j1, double* out) const {
  const Impl& k = *impl_;
  if (j1 <= j0) return;
  const std::vector<CentredFrame>& cb = *k.cb;
  const bool use_fast = k.fast_ok && k.ca[static_cast<size_t>(i)].full;
  float lane_out[kLanes];
  for (int64_t blk = (j0 + k.phase) / kLanes; blk * kLanes - k.phase < j1; ++blk) {
    const int64_t first = blk * kLanes - k.phase;  // the block's lane 0
    if (use_fast) RowAgainstBlock(k.ca[static_cast<size_t>(i)], k.packed[static_cast<size_t>(blk)], k.kernel_weights, lane_out);
    // A block of full frames inside [j0, j1): its lanes as they are (the loop below gives the same).
    if (use_fast && k.block_full[static_cast<size_t>(blk)] && first >= j0 && first + kLanes <= j1) {
      double* o = out + (first - j0);
      for (int l = 0; l < kLanes; ++l) o[l] = static_cast<double>(lane_out[l]);
      continue;
    }
    for (int l = 0; l < kLanes; ++l) {
      const int64_t j = first + l;
      if (j < j0) continue;
      if (j >= j1) break;
      out[j - j0] = (use_fast && cb[static_cast<size_t>(j)].full)
                        ? static_cast<double>(lane_out[l])
                        : AlignedDistance((*k.a)[static_cast<size_t>(i)], (*k.b)[static_cast<size_t>(j)], k.options.align,
                                          k.options.min_common_joints, k.options.weights);
    }
  }
}

MatrixRM DistanceMatrix(const std::vector<Pose>& a, const std::vector<Pose>& b, const DistanceOptions& options) {
  const bool self = &a == &b;
  const int64_t n = static_cast<int64_t>(a.size()), m = static_cast<int64_t>(b.size());
  MatrixRM out(n, m);
  const DistanceKernel kernel(a, b, options);
  ParallelFor(0, n, [&](int64_t i) {
    const int64_t j0 = self ? i : 0;
    kernel.Row(i, j0, m, out.data() + i * m + j0);
  }, 4, options.threads);
  if (self) {
    // The lower triangle from the upper, in 64 x 64 blocks (a row of blocks per task), so both the
    // rows read and the rows written stay in cache; the values are copies, so the same.
    constexpr int64_t kB = 64;
    ParallelFor(0, (n + kB - 1) / kB, [&](int64_t bi) {
      const int64_t i0 = bi * kB, i1 = std::min(n, i0 + kB);
      for (int64_t j0 = 0; j0 < i1; j0 += kB) {
        const int64_t j1 = std::min(j0 + kB, i1);
        for (int64_t i = i0; i < i1; ++i)
          for (int64_t j = j0; j < std::min(j1, i); ++j) out(i, j) = out(j, i);
      }
    }, 1, options.threads);
  }
  return out;
}

MatrixRM DistanceMatrixReference(const std::vector<Pose>& a, const std::vector<Pose>& b, const DistanceOptions& options) {
  MatrixRM out(a.size(), b.size());
  for (size_t i = 0; i < a.size(); ++i)
    for (size_t j = 0; j < b.size(); ++j)
      out(i, j) = AlignedDistance(a[i], b[j], options.align, options.min_common_joints, options.weights);
  return out;
}

}  // namespace sbmpd
