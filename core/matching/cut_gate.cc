#include "core/matching/cut_gate.h"

#include <cmath>
#include <limits>
#include <string>
#include <utility>

#include "core/io/error.h"
#include "core/similarity/alignment.h"
#include "core/similarity/temporal_filter.h"

namespace sbmpd {
namespace {

// AlignedDistance for two frames with all 25 joints (the common case), without its per-joint
// presence tests and with the rotation's cosine and sine from the yaw sums directly
// (C / R, S / R with R = hypot(C, S), instead of cos and sin of atan2(S, C)): the same value to
// rounding (cut_gate_test compares them), a few times faster. Other frames go to AlignedDistance.
double FullFrameDistance(const Pose& a, const Pose& b, const JointWeights& weights) {
  double cxa = 0, cya = 0, cxb = 0, cyb = 0, ws = 0;
  for (int j = 0; j < kNumJoints; ++j) {
    const double w = weights.relative(j);
    cxa += w * a[j].x();
    cya += w * a[j].y();
    cxb += w * b[j].x();
    cyb += w * b[j].y();
    ws += w;
  }
  cxa /= ws, cya /= ws, cxb /= ws, cyb /= ws;
  double C = 0, S = 0;
  for (int j = 0; j < kNumJoints; ++j) {
    const double w = weights.relative(j);
    const double x = a[j].x() - cxa, y = a[j].y() - cya, xp = b[j].x() - cxb, yp = b[j].y() - cyb;
    C += w * (x * xp + y * yp);
    S += w * (y * xp - x * yp);
  }
  const double R = std::hypot(C, S);
  const double c = R > 0 ? C / R : 1.0, s = R > 0 ? S / R : 0.0;  // atan2(0, 0) = 0: no turn
  double sum = 0;
  for (int j = 0; j < kNumJoints; ++j) {
    const double xp = b[j].x() - cxb, yp = b[j].y() - cyb;
    const double dx = a[j].x() - (c * xp - s * yp + cxa), dy = a[j].y() - (s * xp + c * yp + cya);
    const double dz = a[j].z() - b[j].z();
    sum += weights.relative(j) * std::sqrt(dx * dx + dy * dy + dz * dz);
  }
  return sum * kNumJoints / ws;
}

bool Full(const Pose& p) {
  for (int j = 0; j < kNumJoints; ++j)
    if (!JointPresent(p, j)) return false;
  return true;
}

}  // namespace

double GateFrameDistance(const Pose& a, const Pose& b, const DistanceOptions& options) {
  if (options.align && Full(a) && Full(b) && options.min_common_joints <= kNumJoints)
    return FullFrameDistance(a, b, options.weights);
  return AlignedDistance(a, b, options.align, options.min_common_joints, options.weights);
}

bool GateReadsScore(const CutSearchOptions& options) {
  if (options.max_mean_joint_distance_m <= 0) return true;
  const JointWeights &g = options.gate_weights, &w = options.distance.weights;
  for (int j = 0; j < kNumJoints; ++j)
    if (g.weight(j) != w.weight(j)) return false;
  return true;
}

CutGate::CutGate(std::vector<ClipPoses> row_clips, std::vector<ClipPoses> col_clips, bool same_sequence,
                 const CutSearchOptions& options)
    : rows_(std::move(row_clips)),
      cols_(std::move(col_clips)),
      same_sequence_(same_sequence),
      reads_score_(GateReadsScore(options)),
      max_mean_joint_m_(options.max_mean_joint_distance_m),
      window_m_(options.window_m),
      taps_(TemporalFilterWeights(options.window_m)),
      distance_(options.distance) {
  distance_.weights = options.gate_weights;
}

CutGate CutGate::ForComparison(const std::vector<Pose>& a, const std::vector<Pose>* b,
                               const std::vector<int64_t>& a_clips, const CutSearchOptions& options) {
  std::vector<ClipPoses> rows;
  int64_t first = 0;
  if (a_clips.empty()) rows.push_back({a.data(), static_cast<int64_t>(a.size()), 0});
  for (int64_t frames : a_clips) {
    if (frames < 0 || first + frames > static_cast<int64_t>(a.size()))
      throw Error("clip layout: the clips hold more frames than the sequence's " + std::to_string(a.size()));
    rows.push_back({a.data() + first, frames, first});
    first += frames;
  }
  if (!b) return CutGate(rows, rows, true, options);
  return CutGate(std::move(rows), {{b->data(), static_cast<int64_t>(b->size()), 0}}, false, options);
}

CutGate CutGate::ForClipSet(const std::vector<const std::vector<Pose>*>& clips, const CutSearchOptions& options,
                            const std::vector<int64_t>& frames) {
  if (!frames.empty() && frames.size() != clips.size())
    throw Error("cut gate: " + std::to_string(frames.size()) + " frame counts for " + std::to_string(clips.size()) +
                " clips");
  std::vector<ClipPoses> set;
  int64_t first = 0;
  for (size_t k = 0; k < clips.size(); ++k) {
    set.push_back({clips[k]->data(), static_cast<int64_t>(clips[k]->size()), first});
    first += frames.empty() ? static_cast<int64_t>(clips[k]->size()) : frames[k];
  }
  return CutGate(set, set, /*same_sequence=*/true, options);
}

double CutGate::Distance(const ClipCut& cut) const {
  if (cut.from_clip < 0 || static_cast<size_t>(cut.from_clip) >= rows_.size() || cut.to_clip < 0 ||
      static_cast<size_t>(cut.to_clip) >= cols_.size())
    throw Error("cut gate: a cut names a clip outside the comparison");
  const ClipPoses &r = rows_[static_cast<size_t>(cut.from_clip)], &c = cols_[static_cast<size_t>(cut.to_clip)];
  const int64_t i = cut.from_frame, j = cut.to_frame;
  if (i < 0 || i >= r.frames || j < 0 || j >= c.frames) throw Error("cut gate: a cut's frame is outside its clip");
  // S at (a, b) of the block, ordered by global frame in a self-comparison (S is symmetric there).
  auto S = [&](int64_t a, int64_t b) {
    const Pose *pa = &r.data[a], *pb = &c.data[b];
    if (same_sequence_ && r.first + a > c.first + b) std::swap(pa, pb);
    return GateFrameDistance(*pa, *pb, distance_);
  };
  const int m = window_m_;
  if (m == 0) return S(i, j);
  // The taps (i + k, j + k), k in [-m, m), filtered by the one implementation of the filter. It
  // reads only that diagonal, so the window holds just the diagonal: with stride 0, entry (a, b)
  // is diagonal[b - (j - m)], which for a tap (i + k, j + k) is diagonal[k + m].
  std::vector<double> diagonal(static_cast<size_t>(2 * m), std::numeric_limits<double>::quiet_NaN());
  for (int k = -m; k < m; ++k) {
    const int64_t a = i + k, b = j + k;
    if (a < 0 || b < 0 || a >= r.frames || b >= c.frames) continue;
    diagonal[static_cast<size_t>(k + m)] = S(a, b);
  }
  const FilterWindow w{diagonal.data(), i - m, j - m, 0};
  double out = 0;
  TemporalFilterRegion(w, r.frames, c.frames, m, taps_, i, i + 1, j, j + 1, &out, 1);
  return out;
}

bool CutGate::Passes(const ClipCut& cut) const {
  return PassesMeanJointDistance(reads_score_ ? cut.distance_m : Distance(cut), max_mean_joint_m_);
}

}  // namespace sbmpd
