#include "core/evaluation/protocols.h"

#include <cmath>
#include <filesystem>
#include <fstream>
#include <random>

#include <unistd.h>

#include <gtest/gtest.h>

#include "core/io/error.h"

namespace sbmpd {
namespace {

MatrixRM RandomSymmetric(int64_t n, std::mt19937* rng, double scale) {
  std::uniform_real_distribution<double> u(0, scale);
  MatrixRM m(n, n);
  for (int64_t i = 0; i < n; ++i) {
    m(i, i) = 0;
    for (int64_t j = i + 1; j < n; ++j) m(i, j) = m(j, i) = u(*rng);
  }
  return m;
}

// Independent brute force of one protocol: explicit pair lists, pair-counting AUC.
double BruteAuc(const MatrixRM& s, const MatrixRM& t, const std::vector<ClipBlock>& blocks, bool self, int64_t band,
                double threshold, bool metres) {
  struct Pair { double s; bool pos; };
  std::vector<Pair> pairs;
  auto blockmax = [](const MatrixRM& m, int64_t r0, int64_t r1, int64_t c0, int64_t c1) {
    double mx = 0;
    for (int64_t i = r0; i < r1; ++i)
      for (int64_t j = c0; j < c1; ++j)
        if (std::isfinite(m(i, j))) mx = std::max(mx, m(i, j));
    return mx;
  };
  const int64_t n = s.rows();
  for (const ClipBlock& b : (self ? blocks : std::vector<ClipBlock>{{"all", 0, n}})) {
    const double sm = metres ? blockmax(s, 0, n, 0, n) : blockmax(s, b.begin, b.end, b.begin, b.end);
    const double tm = metres ? 1 : blockmax(t, b.begin, b.end, b.begin, b.end);
    for (int64_t i = b.begin; i < b.end; ++i)
      for (int64_t j = b.begin; j < b.end; ++j) {
        if (!(i < j) || (band >= 0 && std::abs(i - j) <= band)) continue;
        if (std::isnan(s(i, j)) || std::isnan(t(i, j))) continue;
        pairs.push_back({s(i, j) / sm, t(i, j) / tm < threshold});
      }
  }
  double wins = 0, count = 0;
  for (const Pair& p : pairs)
    for (const Pair& q : pairs)
      if (p.pos && !q.pos) {
        count += 1;
        wins += p.s < q.s ? 1 : (p.s == q.s ? 0.5 : 0);
      }
  return wins / count;
}

TEST(RocProtocols, MatchBruteForceOnThreeClips) {
  std::mt19937 rng(11);
  const std::vector<ClipBlock> blocks{{"a", 0, 12}, {"b", 12, 30}, {"c", 30, 37}};
  const int64_t n = 37;
  const MatrixRM truth = RandomSymmetric(n, &rng, 2.0);
  MatrixRM score = truth;
  std::normal_distribution<double> g(0, 0.4);
  for (int64_t i = 0; i < n; ++i)
    for (int64_t j = i + 1; j < n; ++j) score(i, j) = score(j, i) = std::round((truth(i, j) + g(rng)) * 4) / 4;
  score(3, 20) = score(20, 3) = std::nan("");  // an undefined pair
  ProtocolOptions o;
  o.exclude_band = 2;
  o.threshold = 0.4;
  const ProtocolReport r = EvaluateProtocols(score, truth, blocks, o);
  EXPECT_NEAR(r.all_pairs.roc.auc, BruteAuc(score, truth, blocks, false, -1, 0.4, false), 1e-12);
  EXPECT_NEAR(r.self_similarity.roc.auc, BruteAuc(score, truth, blocks, true, -1, 0.4, false), 1e-12);
  EXPECT_NEAR(r.self_similarity_off_band.roc.auc, BruteAuc(score, truth, blocks, true, 2, 0.4, false), 1e-12);
  EXPECT_NEAR(r.per_clip.at("b").roc.auc, BruteAuc(score, truth, {blocks[1]}, true, -1, 0.4, false), 1e-12);
  EXPECT_EQ(r.all_pairs.samples.undefined, 1);
  EXPECT_EQ(r.all_pairs.roc.positives + r.all_pairs.roc.negatives, n * (n - 1) / 2 - 1);
  // Off band: 12 + 18 + 7 frames, each clip loses the pairs with j - i in {1, 2}.
  EXPECT_EQ(r.self_similarity_off_band.samples.excluded, (11 + 10) + (17 + 16) + (6 + 5));
  EXPECT_GT(r.all_pairs.roc.auc, 0.6);  // a noisy but informative score

  // Strict protocol: truth in metres against strict_m, not normalised.
  o.truth_is_metres = true;
  o.strict_m = 0.5;
  const ProtocolReport strict = EvaluateProtocols(score, truth, blocks, o);
  EXPECT_NEAR(strict.all_pairs.roc.auc, BruteAuc(score, truth, blocks, false, -1, 0.5, true), 1e-12);
  EXPECT_NEAR(strict.self_similarity_off_band.roc.auc, BruteAuc(score, truth, blocks, true, 2, 0.5, true), 1e-12);
}

TEST(RocProtocols, ScoreScaleOfOneBlockDoesNotMatterButPoolingNormalises) {
  std::mt19937 rng(5);
  const std::vector<ClipBlock> blocks{{"a", 0, 10}, {"b", 10, 20}};
  const MatrixRM truth = RandomSymmetric(20, &rng, 1.0);
  MatrixRM score = truth;
  ProtocolOptions o;
  const ProtocolReport base = EvaluateProtocols(score, truth, blocks, o);
  EXPECT_DOUBLE_EQ(base.self_similarity.roc.auc, 1.0);  // score == truth: perfect
  score.block(10, 10, 10, 10) *= 7.0;  // clip b scored on another scale
  const ProtocolReport scaled = EvaluateProtocols(score, truth, blocks, o);
  EXPECT_DOUBLE_EQ(scaled.self_similarity.roc.auc, 1.0);  // per-block normalisation undoes it
  EXPECT_DOUBLE_EQ(scaled.per_clip.at("b").roc.auc, 1.0);
  // Strict protocol: one scale for the score, so scaling one clip's block does change the pool.
  o.truth_is_metres = true;
  o.strict_m = 0.5;
  const ProtocolReport strict_base = EvaluateProtocols(truth, truth, blocks, o);
  const ProtocolReport strict_scaled = EvaluateProtocols(score, truth, blocks, o);
  EXPECT_DOUBLE_EQ(strict_base.self_similarity.roc.auc, 1.0);
  EXPECT_LT(strict_scaled.self_similarity.roc.auc, 1.0);
  EXPECT_DOUBLE_EQ(strict_scaled.per_clip.at("b").roc.auc, 1.0);  // a clip alone: scale-free
}

TEST(RocProtocols, ErrorsOnShapeMismatchAndEmptyClass) {
  MatrixRM a = MatrixRM::Ones(4, 4), b = MatrixRM::Ones(5, 5);
  EXPECT_THROW(EvaluateProtocols(a, b, SingleBlock(4), {}), Error);
  // All truth values equal the maximum: normalised 1 >= 0.3, no positives.
  EXPECT_THROW(EvaluateProtocols(a, a, SingleBlock(4), {}), Error);
  EXPECT_THROW(EvaluateProtocols(a, a, SingleBlock(3), {}), Error);
}

}  // namespace
}  // namespace sbmpd
