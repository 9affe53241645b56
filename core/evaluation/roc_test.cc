#include "core/evaluation/roc.h"

#include <cmath>
#include <random>

#include <gtest/gtest.h>

namespace sbmpd {
namespace {

RocSamples Make(const std::vector<double>& scores, const std::vector<int>& labels) {
  RocSamples s;
  for (size_t i = 0; i < scores.size(); ++i) s.Add(scores[i], labels[i] != 0);
  return s;
}

// Independent O(P*N) Mann-Whitney: compare every positive with every negative.
double PairCountingAuc(const RocSamples& s) {
  double wins = 0;
  int64_t pairs = 0;
  for (int64_t i = 0; i < s.size(); ++i) {
    if (!s.positive[i]) continue;
    for (int64_t k = 0; k < s.size(); ++k) {
      if (s.positive[k]) continue;
      ++pairs;
      if (s.scores[i] < s.scores[k]) wins += 1;
      else if (s.scores[i] == s.scores[k]) wins += 0.5;
    }
  }
  return wins / pairs;
}

// Trapezoid area under the full (unthinned) curve: equals the Mann-Whitney AUC exactly when every
// distinct threshold is a point (a tie group is a diagonal segment = one half).
double TrapezoidArea(const std::vector<RocPoint>& p) {
  double a = 0;
  for (size_t i = 1; i < p.size(); ++i) a += (p[i].fpr - p[i - 1].fpr) * (p[i].tpr + p[i - 1].tpr) / 2;
  return a;
}

TEST(RocAuc, PerfectSeparationIsOne) {
  const RocResult r = ComputeRoc(Make({0.1, 0.2, 0.3, 0.7, 0.8}, {1, 1, 1, 0, 0}));
  EXPECT_EQ(r.positives, 3);
  EXPECT_EQ(r.negatives, 2);
  EXPECT_DOUBLE_EQ(r.auc, 1.0);
  // The curve climbs to TPR 1 before any false positive.
  ASSERT_EQ(r.points.size(), 6u);
  EXPECT_DOUBLE_EQ(r.points[3].tpr, 1.0);
  EXPECT_DOUBLE_EQ(r.points[3].fpr, 0.0);
  EXPECT_DOUBLE_EQ(r.points.back().fpr, 1.0);
}

TEST(RocAuc, InvertedScoresGiveZero) {
  // Higher score for the similar pairs: the detector is exactly wrong.
  const RocResult r = ComputeRoc(Make({0.9, 0.8, 0.1, 0.2}, {1, 1, 0, 0}));
  EXPECT_DOUBLE_EQ(r.auc, 0.0);
}

TEST(RocAuc, AllTiedIsOneHalf) {
  const RocResult r = ComputeRoc(Make({0.5, 0.5, 0.5, 0.5, 0.5}, {1, 0, 1, 0, 0}));
  EXPECT_DOUBLE_EQ(r.auc, 0.5);
  ASSERT_EQ(r.points.size(), 2u);  // (0,0) and one diagonal jump to (1,1)
}

TEST(RocAuc, HandWorkedTies) {
  // scores: pos {0.1, 0.4, 0.4}, neg {0.4, 0.6}.
  // pos 0.1 beats both negatives: 2; each pos 0.4 ties neg 0.4 (1/2) and beats 0.6 (1): 1.5 each.
  // U = 2 + 1.5 + 1.5 = 5 of P*N = 6.
  const RocResult r = ComputeRoc(Make({0.4, 0.1, 0.6, 0.4, 0.4}, {1, 1, 0, 0, 1}));
  EXPECT_DOUBLE_EQ(r.auc, 5.0 / 6.0);
  ASSERT_EQ(r.points.size(), 4u);
  EXPECT_DOUBLE_EQ(r.points[1].threshold, 0.1);
  EXPECT_DOUBLE_EQ(r.points[1].tpr, 1.0 / 3.0);
  EXPECT_DOUBLE_EQ(r.points[2].tpr, 1.0);
  EXPECT_DOUBLE_EQ(r.points[2].fpr, 0.5);
}

TEST(RocAuc, EmptyClassIsNan) {
  EXPECT_TRUE(std::isnan(ComputeRoc(Make({0.1, 0.2}, {1, 1})).auc));
  EXPECT_TRUE(std::isnan(ComputeRoc(Make({0.1, 0.2}, {0, 0})).auc));
}

TEST(RocAuc, MatchesPairCountingAndTrapezoidOnRandomTiedData) {
  std::mt19937 rng(7);
  for (int trial = 0; trial < 20; ++trial) {
    RocSamples s;
    const int n = 50 + trial * 13;
    std::uniform_int_distribution<int> level(0, 9 + trial);  // coarse values: many ties
    std::bernoulli_distribution coin(0.3);
    for (int i = 0; i < n; ++i) {
      const bool pos = coin(rng);
      s.Add(level(rng) + (pos ? -2 : 0), pos);
    }
    const RocResult r = ComputeRoc(s);
    if (r.positives == 0 || r.negatives == 0) continue;
    EXPECT_NEAR(r.auc, PairCountingAuc(s), 1e-12) << "trial " << trial;
    EXPECT_NEAR(r.auc, TrapezoidArea(r.points), 1e-12) << "trial " << trial;
    // Without points the AUC is the same.
    EXPECT_EQ(ComputeRoc(s, false).auc, r.auc);
  }
}

TEST(RocAuc, ThinningKeepsEndsAndResolution) {
  RocSamples s;
  std::mt19937 rng(3);
  std::normal_distribution<double> g(0, 1);
  for (int i = 0; i < 20000; ++i) {
    const bool pos = i % 3 == 0;
    s.Add(g(rng) + (pos ? -1 : 0), pos);
  }
  const RocResult r = ComputeRoc(s);
  const auto thin = ThinRocPoints(r.points, 200);
  EXPECT_LT(thin.size(), r.points.size() / 10);
  EXPECT_GT(thin.size(), 100u);
  EXPECT_EQ(thin.front().fpr, 0.0);
  EXPECT_EQ(thin.back().tpr, 1.0);
  EXPECT_NEAR(TrapezoidArea(thin), r.auc, 2e-3);
}

}  // namespace
}  // namespace sbmpd
