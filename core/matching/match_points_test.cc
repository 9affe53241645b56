#include "core/matching/match_points.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <limits>
#include <numeric>
#include <random>
#include <tuple>
#include <unordered_map>

#include "core/io/error.h"
#include "core/similarity/temporal_filter.h"
#include "core/synthetic/synthetic.h"

namespace sbmpd {
namespace {

MatrixRM Filled(int rows, int cols, double v) { return MatrixRM::Constant(rows, cols, v); }

// The scan LocalMinima replaced (every cell's whole neighbourhood, union-find over tied cells),
// kept here as the reference the faster one must equal exactly.
struct DisjointSets {
  std::vector<int> parent;
  explicit DisjointSets(int n) : parent(n) { std::iota(parent.begin(), parent.end(), 0); }
  int Find(int x) {
    while (parent[x] != x) x = parent[x] = parent[parent[x]];
    return x;
  }
  void Unite(int a, int b) {
    a = Find(a);
    b = Find(b);
    if (a != b) parent[std::max(a, b)] = std::min(a, b);
  }
};

std::vector<Cut> ReferenceLocalMinima(const MatrixRM& S, const LocalMinimaOptions& o) {
  const int64_t rows = S.rows(), cols = S.cols();
  const int64_t m = std::max(1, o.window_m);
  const double tol = std::max(0.0, o.plateau_tolerance);
  auto eligible = [&](int64_t i, int64_t j) {
    const double v = S(i, j);
    return std::isfinite(v) && v < o.below && !(o.band >= 0 && std::llabs(i - j) <= o.band);
  };
  enum : uint8_t { kEligible = 1, kWindowMin = 2, kTied = 4 };
  std::vector<uint8_t> flags(static_cast<size_t>(rows * cols), 0);
  std::vector<int64_t> tied;
  for (int64_t i = 0; i < rows; ++i) {
    for (int64_t j = 0; j < cols; ++j) {
      if (!eligible(i, j)) continue;
      const double v = S(i, j);
      bool is_min = true, is_tied = false;
      for (int64_t a = std::max<int64_t>(0, i - m); a <= std::min(rows - 1, i + m); ++a) {
        for (int64_t b = std::max<int64_t>(0, j - m); b <= std::min(cols - 1, j + m); ++b) {
          if (a == i && b == j) continue;
          const double w = S(a, b);
          if (!std::isfinite(w)) continue;
          if (w < v - tol) is_min = false;
          // Ties matter even for a non-minimum: it disqualifies its whole flat basin.
          else if (std::abs(w - v) <= tol && eligible(a, b)) is_tied = true;
        }
      }
      const uint8_t f = kEligible | (is_min ? kWindowMin : 0) | (is_tied ? kTied : 0);
      flags[i * cols + j] = f;
      if (f & kTied) tied.push_back(i * cols + j);
    }
  }
  std::vector<Cut> cuts;
  for (int64_t k = 0; k < rows * cols; ++k) {
    if ((flags[k] & (kWindowMin | kTied)) == kWindowMin) cuts.push_back({k / cols, k % cols, S.data()[k]});
  }
  if (!tied.empty()) {
    std::unordered_map<int64_t, int> index;
    for (size_t t = 0; t < tied.size(); ++t) index[tied[t]] = static_cast<int>(t);
    DisjointSets sets(static_cast<int>(tied.size()));
    for (size_t t = 0; t < tied.size(); ++t) {
      const int64_t i = tied[t] / cols, j = tied[t] % cols;
      const double v = S(i, j);
      for (int64_t a = std::max<int64_t>(0, i - m); a <= std::min(rows - 1, i + m); ++a) {
        for (int64_t b = std::max<int64_t>(0, j - m); b <= std::min(cols - 1, j + m); ++b) {
          const auto it = index.find(a * cols + b);
          if (it != index.end() && std::abs(S(a, b) - v) <= tol) sets.Unite(static_cast<int>(t), it->second);
        }
      }
    }
    std::unordered_map<int, std::vector<int64_t>> basins;
    std::vector<int> roots;
    for (size_t t = 0; t < tied.size(); ++t) {
      const int r = sets.Find(static_cast<int>(t));
      if (basins.find(r) == basins.end()) roots.push_back(r);
      basins[r].push_back(tied[t]);
    }
    for (int r : roots) {
      const auto& cells = basins[r];
      bool all_min = true;
      double ci = 0, cj = 0;
      for (int64_t k : cells) {
        all_min = all_min && (flags[k] & kWindowMin);
        ci += static_cast<double>(k / cols);
        cj += static_cast<double>(k % cols);
      }
      if (!all_min) continue;
      ci /= static_cast<double>(cells.size());
      cj /= static_cast<double>(cells.size());
      int64_t best = cells.front();
      double best_d = std::numeric_limits<double>::infinity();
      for (int64_t k : cells) {  // cells are in raster order, so the first of equals wins
        const double d = std::hypot(static_cast<double>(k / cols) - ci, static_cast<double>(k % cols) - cj);
        if (d < best_d - 1e-12) {
          best_d = d;
          best = k;
        }
      }
      cuts.push_back({best / cols, best % cols, S.data()[best]});
    }
  }
  std::sort(cuts.begin(), cuts.end(), [](const Cut& a, const Cut& b) {
    return a.from != b.from ? a.from < b.from : a.to < b.to;
  });
  return cuts;
}

TEST(MatchPoints, LocalMinimaEqualsTheFullScanOnRandomMatrices) {
  std::mt19937 rng(7);
  int cuts_seen = 0, plateau_cases = 0;
  for (int trial = 0; trial < 400; ++trial) {
    const int rows = 1 + static_cast<int>(rng() % 40), cols = 1 + static_cast<int>(rng() % 40);
    const int levels = 2 + static_cast<int>(rng() % 6);  // few levels: many ties and flat basins
    MatrixRM S(rows, cols);
    for (int i = 0; i < rows; ++i)
      for (int j = 0; j < cols; ++j) {
        const int r = static_cast<int>(rng() % 100);
        S(i, j) = r < 5 ? std::nan("") : static_cast<double>(rng() % levels) * 0.1 + (trial % 3 == 0 ? 1e-12 * (rng() % 3) : 0.0);
      }
    LocalMinimaOptions o;
    o.window_m = static_cast<int>(rng() % 4);
    o.below = rng() % 3 == 0 ? std::numeric_limits<double>::infinity() : 0.1 * (rng() % levels);
    o.band = rng() % 2 == 0 ? -1 : static_cast<int64_t>(rng() % 5);
    o.plateau_tolerance = rng() % 2 == 0 ? 0.0 : 1e-9;
    const auto want = ReferenceLocalMinima(S, o), got = LocalMinima(S, o);
    ASSERT_EQ(got, want) << "trial " << trial << " (" << rows << " x " << cols << ", m " << o.window_m << ")";
    cuts_seen += static_cast<int>(want.size());
    plateau_cases += levels <= 3;
  }
  EXPECT_GT(cuts_seen, 400);
  EXPECT_GT(plateau_cases, 50);
  // And on a real filtered distance matrix.
  const auto a = MakeWalkingSkeleton(120, 10, 0.0), b = MakeWalkingSkeleton(100, 0, 1.0);
  const MatrixRM F = TemporalFilter(DistanceMatrix(a, b), 2);
  LocalMinimaOptions o;
  o.below = std::numeric_limits<double>::infinity();
  o.plateau_tolerance = 1e-9;
  EXPECT_EQ(LocalMinima(F, o), ReferenceLocalMinima(F, o));
  EXPECT_FALSE(LocalMinima(F, o).empty());
}

TEST(MatchPoints, PlateauGivesOneCutNotABlock) {
  MatrixRM S = Filled(40, 40, 1.0);
  S.block(10, 20, 4, 6).setConstant(0.1);  // a flat basin of 24 cells below the threshold
  MatchPointOptions o;
  const auto cuts = FindMatchPoints(S, o);
  ASSERT_EQ(cuts.size(), 1u);
  // The cell nearest the basin's centroid (11.5, 22.5); ties go to the lowest row/column.
  EXPECT_EQ(cuts[0].from, 11);
  EXPECT_EQ(cuts[0].to, 22);
  EXPECT_DOUBLE_EQ(cuts[0].cost, 0.1);
  // Deterministic: the same input gives the same cut.
  EXPECT_EQ(FindMatchPoints(S, o), cuts);
}

TEST(MatchPoints, LongPlateauStillOneCut) {
  MatrixRM S = Filled(60, 60, 1.0);
  for (int k = 0; k < 30; ++k) S(5 + k, 20 + k) = 0.05;  // a flat valley line, longer than a window
  const auto cuts = FindMatchPoints(S, {});
  ASSERT_EQ(cuts.size(), 1u);
  EXPECT_EQ(cuts[0].to - cuts[0].from, 15);
}

TEST(MatchPoints, PlateauOnAShelfIsNotAMinimum) {
  MatrixRM S = Filled(40, 40, 1.0);
  S.block(10, 10, 3, 8).setConstant(0.2);
  S(11, 18) = 0.1;  // the shelf falls into this cell
  const auto cuts = FindMatchPoints(S, {});
  ASSERT_EQ(cuts.size(), 1u);
  EXPECT_EQ(cuts[0].from, 11);
  EXPECT_EQ(cuts[0].to, 18);
}

TEST(MatchPoints, TwoMinimaInOneBasin) {
  MatrixRM S = Filled(50, 50, 1.0);
  S.block(5, 5, 15, 35).setConstant(0.25);  // one basin below the threshold...
  S(12, 10) = 0.05;                          // ...holding two separate minima
  S(12, 32) = 0.08;
  const auto cuts = FindMatchPoints(S, {});
  ASSERT_EQ(cuts.size(), 2u);
  EXPECT_EQ(cuts[0].from, 12);
  EXPECT_EQ(cuts[0].to, 10);
  EXPECT_DOUBLE_EQ(cuts[0].cost, 0.05);
  EXPECT_EQ(cuts[1].to, 32);
  // A threshold-only detector would report every cell of the basin.
  int below = 0;
  for (int64_t k = 0; k < S.size(); ++k) below += S.data()[k] < 0.3;
  EXPECT_GT(below, 500);
}

TEST(MatchPoints, TwoDipsInsideOneWindowKeepTheLower) {
  MatrixRM S = Filled(30, 30, 1.0);
  S(10, 10) = 0.10;
  S(11, 12) = 0.07;  // within the 5x5 neighbourhood of the first
  const auto cuts = FindMatchPoints(S, {});
  ASSERT_EQ(cuts.size(), 1u);
  EXPECT_EQ(cuts[0].from, 11);
  EXPECT_EQ(cuts[0].to, 12);
}

TEST(MatchPoints, ThresholdIsStrict) {
  MatrixRM S = Filled(20, 20, 1.0);
  S(5, 5) = 0.3;
  S(15, 15) = 0.29;
  MatchPointOptions o;
  o.threshold = 0.3;
  const auto cuts = FindMatchPoints(S, o);
  ASSERT_EQ(cuts.size(), 1u);
  EXPECT_EQ(cuts[0].from, 15);
}

TEST(MatchPoints, NaNIsIgnored) {
  MatrixRM S = Filled(20, 20, std::nan(""));
  S(5, 5) = 0.2;
  S(5, 6) = 0.1;
  const auto cuts = FindMatchPoints(S, {});
  ASSERT_EQ(cuts.size(), 1u);
  EXPECT_EQ(cuts[0].to, 6);
}

// Self-similarity of a periodic motion with a slow drift: valleys at |i - j| = k * period, and
// the trivial diagonal.
MatrixRM PeriodicSelf(int n, int period) {
  MatrixRM S(n, n);
  for (int i = 0; i < n; ++i)
    for (int j = 0; j < n; ++j)
      S(i, j) = 0.5 * (1 - std::cos(2 * M_PI * (i - j) / period)) + 0.002 * std::abs(i - j) +
                0.001 * std::abs(i + j - n);
  return S / S.maxCoeff();
}

TEST(MatchPoints, SameClipBandExcludesStutters) {
  const int m = 2;
  const MatrixRM S = PeriodicSelf(120, 25);
  MatchPointOptions o;
  o.window_m = m;
  o.same_clip = false;
  const auto unbanded = FindMatchPoints(S, o);
  bool found_trivial = false;
  for (const Cut& c : unbanded) found_trivial = found_trivial || std::llabs(c.from - c.to) <= 2 * m;
  EXPECT_TRUE(found_trivial);  // the diagonal is the global minimum without the band
  o.same_clip = true;
  const auto cuts = FindMatchPoints(S, o);
  ASSERT_FALSE(cuts.empty());
  for (const Cut& c : cuts) {
    EXPECT_GT(std::llabs(c.from - c.to), 2 * m) << c.from << " -> " << c.to;
    // Every cut is a real loop of about one or more periods, not the edge of the band.
    const int64_t d = std::llabs(c.from - c.to);
    EXPECT_LE(std::min(d % 25, 25 - d % 25), 2) << d;
  }
}

TEST(MatchPoints, RampIntoTheBandIsNotAMinimum) {
  MatrixRM S(60, 60);
  for (int i = 0; i < 60; ++i)
    for (int j = 0; j < 60; ++j) S(i, j) = 0.004 * std::abs(i - j);
  MatchPointOptions o;
  o.same_clip = true;
  EXPECT_TRUE(FindMatchPoints(S, o).empty());
}

TEST(MatchPoints, CutsBetweenClipsNormaliseOverAllPairs) {
  const auto walk_a = MakeWalkingSkeleton(90, 10, 0.0);
  const auto walk_b = MakeWalkingSkeleton(70, 0, 1.0);
  CutSearchOptions o;
  const auto r = FindCutsBetweenClips({&walk_a, &walk_b}, o);
  ASSERT_GT(r.max_filtered_distance_m, 0.0);
  ASSERT_FALSE(r.cuts.empty());
  bool a_to_b = false, b_to_a = false;
  for (const ClipCut& c : r.cuts) {
    EXPECT_LT(c.cost, o.threshold);
    EXPECT_NEAR(c.cost, c.distance_m / r.max_filtered_distance_m, 1e-12);
    if (c.from_clip == c.to_clip) EXPECT_GT(std::llabs(c.from_frame - c.to_frame), 2 * o.window_m);
    a_to_b = a_to_b || (c.from_clip == 0 && c.to_clip == 1);
    b_to_a = b_to_a || (c.from_clip == 1 && c.to_clip == 0);
    EXPECT_LT(c.from_frame, c.from_clip == 0 ? 90 : 70);
    EXPECT_LT(c.to_frame, c.to_clip == 0 ? 90 : 70);
  }
  EXPECT_TRUE(a_to_b);
  EXPECT_TRUE(b_to_a);
  // A -> B and B -> A are the same minima, transposed.
  int ab = 0, ba = 0;
  for (const ClipCut& c : r.cuts) {
    ab += c.from_clip == 0 && c.to_clip == 1;
    ba += c.from_clip == 1 && c.to_clip == 0;
  }
  EXPECT_EQ(ab, ba);
}

TEST(MatchPoints, AbsoluteMeanJointDistanceCriterion) {
  const auto walk_a = MakeWalkingSkeleton(90, 10, 0.0);
  const auto walk_b = MakeWalkingSkeleton(70, 0, 1.0);
  CutSearchOptions o;
  const auto all = FindCutsBetweenClips({&walk_a, &walk_b}, o);
  ASSERT_GT(all.cuts.size(), 4u);
  // Keep the cuts below the median mean joint distance: a strict, non-empty subset.
  std::vector<double> per_joint;
  for (const ClipCut& c : all.cuts) per_joint.push_back(c.distance_m / kNumJoints);
  std::sort(per_joint.begin(), per_joint.end());
  o.max_mean_joint_distance_m = per_joint[per_joint.size() / 2];
  const auto strict = FindCutsBetweenClips({&walk_a, &walk_b}, o);
  EXPECT_GT(strict.cuts.size(), 0u);
  EXPECT_LT(strict.cuts.size(), all.cuts.size());
  EXPECT_EQ(strict.max_filtered_distance_m, all.max_filtered_distance_m);
  for (const ClipCut& c : strict.cuts) {
    EXPECT_LT(c.distance_m / kNumJoints, o.max_mean_joint_distance_m);
    EXPECT_NE(std::find(all.cuts.begin(), all.cuts.end(), c), all.cuts.end());
  }
}

TEST(MatchPoints, ConcatenationLayoutKeepsBlocksApart) {
  // Two clips side by side; the layout's blocks are filtered and searched separately.
  const int n0 = 40, n1 = 30, n = n0 + n1;
  MatrixRM D = Filled(n, n, 1.0);
  for (int i = 0; i < n; ++i) D(i, i) = 0.0;
  D(5, n0 + 20) = D(n0 + 20, 5) = 0.0;  // one excellent cross-clip pair
  CutSearchOptions o;
  o.window_m = 0;
  o.distance.weights = UniformJointWeights();  // = the gate's: no clips needed to gate the cuts
  const auto r = FindCutsInBlocks(TemporalFilterBlocks(D, {n0, n1}, {n0, n1}, o.window_m), {n0, n1}, {n0, n1},
                                  /*same_sequence=*/true, o);
  ASSERT_EQ(r.cuts.size(), 2u);
  EXPECT_EQ(r.cuts[0].from_clip, 0);
  EXPECT_EQ(r.cuts[0].from_frame, 5);
  EXPECT_EQ(r.cuts[0].to_clip, 1);
  EXPECT_EQ(r.cuts[0].to_frame, 20);
  EXPECT_EQ(r.cuts[1].from_clip, 1);
  EXPECT_EQ(r.cuts[1].to_frame, 5);
  EXPECT_THROW(FindCutsInBlocks(D, {n0, n1 + 1}, {n0, n1 + 1}, true, o), Error);
}

TEST(MatchPoints, BlockMinimaAreRawAndUnthresholded) {
  MatrixRM F = Filled(30, 40, 2.0);
  F(3, 4) = 7.5;   // the block's maximum
  F(10, 20) = 0.5;  // a deep minimum
  F(20, 30) = 1.9;  // a shallow one, far above any normalised threshold of 0.3 * 7.5
  F(0, 39) = std::nan("");
  const BlockMinima b = FindBlockMinima(F, 3, 5, 2, false);
  EXPECT_EQ(b.max_filtered_distance_m, 7.5);
  ASSERT_EQ(b.cuts.size(), 2u);
  EXPECT_EQ(b.cuts[0].from_clip, 3);
  EXPECT_EQ(b.cuts[0].to_clip, 5);
  EXPECT_EQ(b.cuts[0].from_frame, 10);
  EXPECT_EQ(b.cuts[0].to_frame, 20);
  EXPECT_EQ(b.cuts[0].distance_m, 0.5);
  EXPECT_EQ(b.cuts[0].cost, 0.0);
  EXPECT_EQ(b.cuts[1].from_frame, 20);
  EXPECT_EQ(b.cuts[1].distance_m, 1.9);
  // Same clip: the band |i - j| <= 2m holds no cut.
  MatrixRM G(30, 30);
  for (int i = 0; i < 30; ++i)
    for (int j = 0; j < 30; ++j) G(i, j) = 2.0 + 0.01 * std::abs(i - j);  // a ramp into the diagonal
  G(10, 12) = 0.5;
  G(10, 25) = 0.6;
  const BlockMinima g = FindBlockMinima(G, 1, 1, 2, true);
  ASSERT_EQ(g.cuts.size(), 1u);
  EXPECT_EQ(g.cuts[0].to_frame, 25);
  // Nothing finite: no cuts, maximum 0.
  const BlockMinima empty = FindBlockMinima(Filled(5, 5, std::nan("")), 0, 0, 2, false);
  EXPECT_TRUE(empty.cuts.empty());
  EXPECT_EQ(empty.max_filtered_distance_m, 0.0);
}

TEST(MatchPoints, PairMinimaNormalisedGiveTheClipSetSearch) {
  // Stored per pair and normalised later (a take library's query) = the clip-set search.
  const auto a = MakeWalkingSkeleton(90, 10, 0.0);
  const auto b = MakeWalkingSkeleton(70, 0, 1.0);
  const auto c = MakeWalkingSkeleton(50, 20, 2.0);
  const std::vector<const std::vector<Pose>*> clips{&a, &b, &c};
  CutSearchOptions o;
  o.max_mean_joint_distance_m = 0.08;
  o.distance.weights = UniformJointWeights();  // = the gate's: NormalizeCuts gates from the stored S'
  std::vector<ClipCut> raw;
  double max_m = 0;
  for (int p = 0; p < 3; ++p) {
    for (int q = p; q < 3; ++q) {
      const ClipPairMinima pm = FindClipPairMinima(*clips[p], p == q ? nullptr : clips[q], p, q, o);
      if (p == q) EXPECT_TRUE(pm.b_to_a.cuts.empty());
      EXPECT_EQ(pm.a_to_b.max_filtered_distance_m, p == q ? pm.a_to_b.max_filtered_distance_m : pm.b_to_a.max_filtered_distance_m);
      for (const BlockMinima* bm : {&pm.a_to_b, &pm.b_to_a}) {
        max_m = std::max(max_m, bm->max_filtered_distance_m);
        raw.insert(raw.end(), bm->cuts.begin(), bm->cuts.end());
      }
    }
  }
  const CutSearchResult expected = FindCutsBetweenClips(clips, o);
  const CutSearchResult got = NormalizeCuts(raw, max_m, o);
  ASSERT_FALSE(expected.cuts.empty());
  EXPECT_EQ(got.max_filtered_distance_m, expected.max_filtered_distance_m);
  EXPECT_EQ(got.cuts, expected.cuts);
  // The raw minima hold more than survive the thresholds; an empty clip adds nothing.
  EXPECT_GT(raw.size(), expected.cuts.size());
  const std::vector<Pose> none;
  const ClipPairMinima e = FindClipPairMinima(a, &none, 0, 1, o);
  EXPECT_TRUE(e.a_to_b.cuts.empty() && e.b_to_a.cuts.empty());
  EXPECT_EQ(e.a_to_b.max_filtered_distance_m, 0.0);
}

// SortCuts gives std::sort's order (no two cuts share a cell) from every input order: grouped
// by from clip with each group in (to_clip, from_frame, to_frame) order (the take library's, the
// counting sort), grouped but shuffled within, groups out of order, already sorted, one group,
// sparse frame numbers (the fallback to a comparison sort).
TEST(MatchPoints, SortCutsGivesTheSortedOrderFromAnyInputOrder) {
  std::mt19937 rng(7);
  std::vector<ClipCut> cells;
  for (int a = 0; a < 4; ++a)
    for (int b = 0; b < 3; ++b)
      for (int f = 0; f < 60; ++f)
        for (int t = 0; t < 50; ++t)
          if (rng() % 7 == 0) {
            ClipCut c;
            c.from_clip = a, c.to_clip = b, c.from_frame = f * (a == 3 ? 100000 : 1), c.to_frame = t;
            c.distance_m = static_cast<double>(rng() % 1000);
            cells.push_back(c);
          }
  auto key = [](const ClipCut& c) { return std::make_tuple(c.from_clip, c.from_frame, c.to_clip, c.to_frame); };
  std::vector<ClipCut> sorted = cells;
  std::sort(sorted.begin(), sorted.end(), [&](const ClipCut& x, const ClipCut& y) { return key(x) < key(y); });
  auto by_target = cells;
  std::sort(by_target.begin(), by_target.end(), [](const ClipCut& x, const ClipCut& y) {
    return std::tie(x.from_clip, x.to_clip, x.from_frame, x.to_frame) < std::tie(y.from_clip, y.to_clip, y.from_frame, y.to_frame);
  });
  auto shuffled_within = by_target;
  for (size_t k = 0; k + 1 < shuffled_within.size(); k += 2)
    if (shuffled_within[k].from_clip == shuffled_within[k + 1].from_clip) std::swap(shuffled_within[k], shuffled_within[k + 1]);
  auto random = cells;
  std::shuffle(random.begin(), random.end(), rng);
  std::vector<ClipCut> one_group;
  for (const ClipCut& c : by_target)
    if (c.from_clip == 1) one_group.push_back(c);
  std::vector<ClipCut> one_group_sorted = one_group;
  std::sort(one_group_sorted.begin(), one_group_sorted.end(), [&](const ClipCut& x, const ClipCut& y) { return key(x) < key(y); });
  auto expect_equal = [&](std::vector<ClipCut> v, const std::vector<ClipCut>& want, const char* what) {
    SortCuts(v);
    ASSERT_EQ(v.size(), want.size()) << what;
    for (size_t k = 0; k < v.size(); ++k) {
      ASSERT_EQ(key(v[k]), key(want[k])) << what << " at " << k;
      ASSERT_EQ(v[k].distance_m, want[k].distance_m) << what << " at " << k;
    }
  };
  expect_equal(by_target, sorted, "grouped, target order");
  expect_equal(shuffled_within, sorted, "grouped, shuffled within");
  expect_equal(random, sorted, "random");
  expect_equal(sorted, sorted, "sorted");
  std::reverse(by_target.begin(), by_target.end());
  expect_equal(by_target, sorted, "groups descending");
  expect_equal(one_group, one_group_sorted, "one group");
  expect_equal({}, {}, "empty");
}

}  // namespace
}  // namespace sbmpd
