// ROC curves and the exact area under them (method.md section 6).
//
// Each sample is one unordered frame pair: a detector score (lower = more similar) and a label
// (positive = similar by the ground truth). The classifier "similar when score <= t" is swept over
// every distinct score t. The AUC is the Mann-Whitney U statistic, computed exactly from counts:
//   AUC = P(score_pos < score_neg) + 1/2 P(score_pos == score_neg),
// i.e. ties between a positive and a negative count one half (Hanley & McNeil 1982). It is never
// integrated from a sampled curve.
#pragma once

#include <cstdint>
#include <vector>

namespace sbmpd {

struct RocPoint {
  double threshold;  // classify "similar" when score <= threshold (-inf for the (0, 0) point)
  double fpr, tpr;   // FP / (FP + TN), TP / (TP + FN)
};

struct RocResult {
  int64_t positives = 0, negatives = 0;
  double auc = 0;                // NaN when a class is empty
  std::vector<RocPoint> points;  // from (0, 0) to (1, 1), one per distinct score (if requested)
};

// A set of labelled samples being collected for one ROC.
struct RocSamples {
  std::vector<double> scores;
  std::vector<uint8_t> positive;  // 1 = similar
  int64_t undefined = 0;          // pairs left out because score or truth was NaN
  int64_t excluded = 0;           // pairs left out by a protocol rule (e.g. the trivial band)

  void Add(double score, bool is_positive) {
    scores.push_back(score);
    positive.push_back(is_positive ? 1 : 0);
  }
  void Append(const RocSamples& other);
  int64_t size() const { return static_cast<int64_t>(scores.size()); }
};

// The ROC of `samples` (scores must be finite). With `with_points` false only the counts and the
// AUC are computed. O(n log n).
RocResult ComputeRoc(const RocSamples& samples, bool with_points = true);

// Thins a curve for plotting/CSV: keeps the first and last points and every point whose FPR or
// TPR differs from the last kept one by at least 1 / max_points (corners of the staircase are
// approximated to that resolution; the AUC is never computed from the thinned curve).
// max_points <= 0 keeps everything.
std::vector<RocPoint> ThinRocPoints(const std::vector<RocPoint>& points, int max_points);

}  // namespace sbmpd
