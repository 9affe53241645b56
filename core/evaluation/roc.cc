#include "core/evaluation/roc.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <numeric>

namespace sbmpd {

void RocSamples::Append(const RocSamples& other) {
  scores.insert(scores.end(), other.scores.begin(), other.scores.end());
  positive.insert(positive.end(), other.positive.begin(), other.positive.end());
  undefined += other.undefined;
  excluded += other.excluded;
}

RocResult ComputeRoc(const RocSamples& samples, bool with_points) {
  RocResult r;
  const int64_t n = samples.size();
  for (int64_t i = 0; i < n; ++i) (samples.positive[i] ? r.positives : r.negatives)++;
  std::vector<int64_t> order(n);
  std::iota(order.begin(), order.end(), 0);
  std::sort(order.begin(), order.end(), [&](int64_t a, int64_t b) { return samples.scores[a] < samples.scores[b]; });
  const int64_t P = r.positives, N = r.negatives;
  // Twice the Mann-Whitney U of the positives: for each tie group, its positives beat every
  // negative with a strictly larger score (2 each) and tie with the group's negatives (1 each).
  // Integer arithmetic: exact up to ~4e18 (far beyond any pair count here).
  int64_t u2 = 0, tp = 0, fp = 0;
  if (with_points) r.points.push_back({-std::numeric_limits<double>::infinity(), 0.0, 0.0});
  for (int64_t k = 0; k < n;) {
    const double t = samples.scores[order[k]];
    int64_t gp = 0, gn = 0;
    while (k < n && samples.scores[order[k]] == t) {
      (samples.positive[order[k]] ? gp : gn)++;
      ++k;
    }
    const int64_t negatives_above = N - fp - gn;
    u2 += gp * (2 * negatives_above + gn);
    tp += gp;
    fp += gn;
    if (with_points) {
      r.points.push_back({t, N > 0 ? static_cast<double>(fp) / N : std::nan(""),
                          P > 0 ? static_cast<double>(tp) / P : std::nan("")});
    }
  }
  r.auc = (P > 0 && N > 0) ? static_cast<double>(static_cast<long double>(u2) / (2.0L * P * N)) : std::nan("");
  return r;
}

std::vector<RocPoint> ThinRocPoints(const std::vector<RocPoint>& points, int max_points) {
  if (max_points <= 0 || static_cast<int64_t>(points.size()) <= max_points) return points;
  const double step = 1.0 / max_points;
  std::vector<RocPoint> out;
  out.push_back(points.front());
  for (size_t i = 1; i + 1 < points.size(); ++i) {
    const RocPoint& last = out.back();
    if (std::abs(points[i].fpr - last.fpr) >= step || std::abs(points[i].tpr - last.tpr) >= step) {
      out.push_back(points[i]);
    }
  }
  out.push_back(points.back());
  return out;
}

}  // namespace sbmpd
