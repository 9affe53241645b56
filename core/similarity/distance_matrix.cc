#include "core/similarity/distance_matrix.h"

#include <cmath>

#include "core/io/parallel.h"
#include "core/similarity/alignment.h"

namespace sbmpd {
namespace {

constexpr int kPad = 32;  // 25 joints padded with zeros: zero terms in every sum

// A frame with all joints present, centred on its x-y centroid, in float SoA layout.
struct alignas(32) PackedFrame {
  float x[kPad], y[kPad], z[kPad];
  bool full = false;
};

PackedFrame Pack(const Pose& p) {
  PackedFrame f{};
  f.full = true;
  double cx = 0, cy = 0;
  for (int j = 0; j < kNumJoints; ++j) {
    if (!JointPresent(p, j)) { f.full = false; return f; }
    cx += p[j].x();
    cy += p[j].y();
  }
  cx /= kNumJoints;
  cy /= kNumJoints;
  for (int j = 0; j < kPad; ++j) {
    f.x[j] = j < kNumJoints ? static_cast<float>(p[j].x() - cx) : 0.f;
    f.y[j] = j < kNumJoints ? static_cast<float>(p[j].y() - cy) : 0.f;
    f.z[j] = j < kNumJoints ? static_cast<float>(p[j].z()) : 0.f;
  }
  return f;
}

// Aligned distance of two full frames (same math as AlignedDistance, in float).
inline float FullDistance(const PackedFrame& a, const PackedFrame& b, bool align) {
  float c = 1.f, s = 0.f;
  if (align) {
    float sxx = 0.f, sxy = 0.f;
    for (int j = 0; j < kPad; ++j) {
      sxx += a.x[j] * b.x[j] + a.y[j] * b.y[j];
      sxy += a.y[j] * b.x[j] - a.x[j] * b.y[j];
    }
    const float r = std::sqrt(sxx * sxx + sxy * sxy);
    if (r > 0.f) {
      c = sxx / r;
      s = sxy / r;
    }
  }
  float sum = 0.f;
  for (int j = 0; j < kPad; ++j) {
    const float dx = a.x[j] - (c * b.x[j] - s * b.y[j]);
    const float dy = a.y[j] - (s * b.x[j] + c * b.y[j]);
    const float dz = a.z[j] - b.z[j];
    sum += std::sqrt(dx * dx + dy * dy + dz * dz);
  }
  return sum;
}

}  // namespace

MatrixRM DistanceMatrix(const std::vector<Pose>& a, const std::vector<Pose>& b, const DistanceOptions& options) {
  const bool self = &a == &b;
  const int64_t n = static_cast<int64_t>(a.size()), m = static_cast<int64_t>(b.size());
  MatrixRM out(n, m);
  std::vector<PackedFrame> pa(a.size()), pb;
  for (size_t i = 0; i < a.size(); ++i) pa[i] = Pack(a[i]);
  if (!self) {
    pb.resize(b.size());
    for (size_t i = 0; i < b.size(); ++i) pb[i] = Pack(b[i]);
  }
  const std::vector<PackedFrame>& qb = self ? pa : pb;
  // Without alignment the raw coordinates are compared, so the centred fast path does not apply.
  const bool fast_ok = options.align;
  ParallelFor(0, n, [&](int64_t i) {
    double* row = out.data() + i * m;
    const int64_t j0 = self ? i : 0;
    for (int64_t j = j0; j < m; ++j) {
      if (fast_ok && pa[i].full && qb[j].full) {
        row[j] = FullDistance(pa[i], qb[j], true);
      } else {
        row[j] = AlignedDistance(a[i], b[j], options.align, options.min_common_joints);
      }
    }
  }, 4, options.threads);
  if (self) {
    for (int64_t i = 0; i < n; ++i)
      for (int64_t j = 0; j < i; ++j) out(i, j) = out(j, i);
  }
  return out;
}

MatrixRM DistanceMatrixReference(const std::vector<Pose>& a, const std::vector<Pose>& b, const DistanceOptions& options) {
  MatrixRM out(a.size(), b.size());
  for (size_t i = 0; i < a.size(); ++i)
    for (size_t j = 0; j < b.size(); ++j)
      out(i, j) = AlignedDistance(a[i], b[j], options.align, options.min_common_joints);
  return out;
}

}  // namespace sbmpd
