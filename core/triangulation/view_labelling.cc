#include "core/triangulation/view_labelling.h"

#include <algorithm>
#include <cmath>
#include <utility>

namespace sbmpd {
namespace {

double CapPx(const TriangulationOptions& o) { return o.max_reprojection_px > 0 ? 2.0 * o.max_reprojection_px : 40.0; }

// The pixel distance of X from the observation's ray, f x perpendicular distance / depth
// (the reprojection error without the lens model); `cap` when X is behind the camera.
double PointGapPx(const RayObservation& r, double f, const Eigen::Vector3d& X, double cap) {
  const Eigen::Vector3d v = X - r.origin;
  const double depth = v.dot(r.direction);
  if (!(depth > 1e-9)) return cap;
  return std::min(cap, f * (v - depth * r.direction).norm() / depth);
}

// Two observations of one joint: the midpoint of their rays' closest approach, and its mean gap
// in the two views (pixels), capped; `cap` for (near) parallel rays or a point behind a camera.
double PairGapPx(const RayObservation& a, double fa, const RayObservation& b, double fb, double cap) {
  const Eigen::Vector3d w = a.origin - b.origin;
  const double c = a.direction.dot(b.direction);
  const double denom = 1.0 - c * c;
  if (!(denom > 1e-10)) return cap;
  const double da = a.direction.dot(w), db = b.direction.dot(w);
  const double ta = (c * db - da) / denom, tb = (db - c * da) / denom;
  if (!(ta > 1e-9) || !(tb > 1e-9)) return cap;
  const double half = 0.5 * ((a.origin + ta * a.direction) - (b.origin + tb * b.direction)).norm();
  return std::min(cap, 0.5 * (fa * half / ta + fb * half / tb));
}

// TriangulateJoint's robust rule with PointGapPx for the reprojection (no lens model): least
// squares, then while the worst gap is above max_reprojection_px and more than min_views remain,
// drop that ray and solve again. False when degenerate.
bool RobustPoint(std::vector<RayObservation>& rays, const std::vector<double>& focal, const TriangulationOptions& o,
                 Eigen::Vector3d* X) {
  const size_t min_views = static_cast<size_t>(std::max(2, o.min_views));
  if (rays.size() < min_views) return false;
  for (;;) {
    if (!IntersectRays(rays, {}, o.min_eigen_ratio, X)) return false;
    if (!(o.max_reprojection_px > 0) || rays.size() <= min_views) return true;
    size_t worst = 0;
    double worst_px = -1;
    for (size_t i = 0; i < rays.size(); ++i) {
      const double e = PointGapPx(rays[i], focal[static_cast<size_t>(rays[i].camera)], *X, 1e300);
      if (e > worst_px) {
        worst_px = e;
        worst = i;
      }
    }
    if (worst_px <= o.max_reprojection_px) return true;
    rays.erase(rays.begin() + static_cast<std::ptrdiff_t>(worst));
  }
}

}  // namespace

std::vector<int> FindMirroredViews(const std::vector<Camera>& cameras, const std::vector<RayObservation>& rays,
                                   const std::vector<uint8_t>& present, const TriangulationOptions& options) {
  const size_t nc = std::min(cameras.size(), present.size() / kNumJoints);
  const auto& mirror = options.mirror;
  std::vector<std::pair<int, int>> pairs;
  for (int j = 0; j < kNumJoints; ++j) {
    const int k = mirror[static_cast<size_t>(j)];
    if (k > j && k < kNumJoints && mirror[static_cast<size_t>(k)] == j) pairs.emplace_back(j, k);
  }
  if (pairs.empty() || nc < 2) return {};
  const double cap = CapPx(options), prior = cap;
  auto has = [&](size_t c, int j) { return present[c * kNumJoints + static_cast<size_t>(j)] != 0; };
  auto ray = [&](size_t c, int j) -> const RayObservation& { return rays[c * kNumJoints + static_cast<size_t>(j)]; };
  std::vector<double> focal(nc);
  for (size_t c = 0; c < nc; ++c) focal[c] = cameras[c].K(0, 0);

  // 1. Labelled views and anchors.
  std::vector<size_t> views;
  std::vector<int> paired_joints(nc, 0);
  for (size_t c = 0; c < nc; ++c) {
    int complete = 0;
    for (const auto& [l, r] : pairs) {
      complete += has(c, l) && has(c, r);
      paired_joints[c] += has(c, l) + has(c, r);
    }
    if (complete >= 2) views.push_back(c);
  }
  if (views.size() < 2) return {};
  std::vector<size_t> anchors;
  if (views.size() <= static_cast<size_t>(kMaxAnchors)) {
    anchors = views;
  } else {
    Eigen::Vector3d centre = Eigen::Vector3d::Zero();
    int found = 0;
    std::vector<RayObservation> self;
    for (int j = 0; j < kNumJoints; ++j) {
      if (mirror[static_cast<size_t>(j)] != j) continue;
      self.clear();
      for (size_t c = 0; c < nc; ++c) if (has(c, j)) self.push_back(ray(c, j));
      Eigen::Vector3d X;
      if (IntersectRays(self, {}, options.min_eigen_ratio, &X)) {
        centre += X;
        ++found;
      }
    }
    if (found > 0) {
      centre /= found;
    } else {
      for (size_t c : views) centre += cameras[c].CenterInWorld();
      centre /= static_cast<double>(views.size());
    }
    std::vector<Eigen::Vector3d> dir(nc, Eigen::Vector3d::Zero());
    for (size_t c : views) dir[c] = (cameras[c].CenterInWorld() - centre).normalized();
    size_t first = views[0];
    for (size_t c : views) if (paired_joints[c] > paired_joints[first]) first = c;
    anchors.push_back(first);
    std::vector<double> nearest(nc, 2.0);  // max cosine to a chosen anchor (lower = farther)
    std::vector<uint8_t> chosen(nc, 0);
    chosen[first] = 1;
    while (anchors.size() < static_cast<size_t>(kMaxAnchors)) {
      const Eigen::Vector3d& last = dir[anchors.back()];
      size_t best = nc;
      for (size_t c : views) {
        if (chosen[c]) continue;
        nearest[c] = nearest[c] > 1.5 ? dir[c].dot(last) : std::max(nearest[c], dir[c].dot(last));
        if (best == nc || nearest[c] < nearest[best]) best = c;
      }
      anchors.push_back(best);
      chosen[best] = 1;
    }
    std::sort(anchors.begin(), anchors.end());
  }

  // 2. Pairwise agreement of the anchors.
  const size_t K = anchors.size();
  std::vector<double> d(K * K, 0.0);
  for (size_t i = 0; i < K; ++i) {
    for (size_t k = i + 1; k < K; ++k) {
      const size_t a = anchors[i], b = anchors[k];
      double same = 0, crossed = 0;
      for (const auto& [l, r] : pairs) {
        if (!(has(a, l) && has(a, r) && has(b, l) && has(b, r))) continue;
        same += PairGapPx(ray(a, l), focal[a], ray(b, l), focal[b], cap) +
                PairGapPx(ray(a, r), focal[a], ray(b, r), focal[b], cap);
        crossed += PairGapPx(ray(a, l), focal[a], ray(b, r), focal[b], cap) +
                   PairGapPx(ray(a, r), focal[a], ray(b, l), focal[b], cap);
      }
      d[i * K + k] = d[k * K + i] = crossed - same;
    }
  }

  // 3. Exhaustive search over the anchors' labellings, one flip per step (Gray code). With
  // sigma_a = +-1 (as detected / mirrored), E = sum_{a<b} d_ab (1 - sigma_a sigma_b) / 2 + C |s|;
  // flipping k changes it by sigma_k h_k +- C, h_k = sum_b d_kb sigma_b, kept up to date.
  // When every pair agrees as detected (d_ab >= 0, the usual case), s = 0 is the optimum: any
  // flipped set pays its cut and C per view, so the search is skipped.
  uint32_t best = 0;
  if (*std::min_element(d.begin(), d.end()) < 0) {
    std::vector<double> h(K, 0.0), sigma(K, 1.0);
    for (size_t a = 0; a < K; ++a) for (size_t b = 0; b < K; ++b) h[a] += d[a * K + b];
    uint32_t s = 0;
    double E = 0, best_e = 0;
    const uint32_t states = 1u << K;
    for (uint32_t step = 1; step < states; ++step) {
      const size_t k = static_cast<size_t>(__builtin_ctz(step));
      const double sk = sigma[k];
      E += sk * h[k] + (sk > 0 ? prior : -prior);
      const double* row = &d[k * K];
      for (size_t b = 0; b < K; ++b) h[b] -= 2.0 * sk * row[b];
      sigma[k] = -sk;
      s ^= 1u << k;
      if (E < best_e - 1e-9 || (E <= best_e + 1e-9 && __builtin_popcount(s) < __builtin_popcount(best))) {
        best = s;
        best_e = E;
      }
    }
  }
  std::vector<uint8_t> flip(nc, 0);
  for (size_t i = 0; i < K; ++i) flip[anchors[i]] = (best >> i) & 1u;

  // 4. The paired joints from the anchors as labelled, then every view against them.
  std::array<Eigen::Vector3d, kNumJoints> X;
  std::array<bool, kNumJoints> ok{};
  std::vector<RayObservation> use;
  for (const auto& [l, r] : pairs) {
    for (int j : {l, r}) {
      use.clear();
      for (size_t a : anchors) {
        const int jj = flip[a] ? mirror[static_cast<size_t>(j)] : j;
        if (has(a, jj)) use.push_back(ray(a, jj));
      }
      ok[static_cast<size_t>(j)] = RobustPoint(use, focal, options, &X[static_cast<size_t>(j)]);
    }
  }
  // A view is mirrored when its labels fit the points better swapped, by more than the prior.
  // The points themselves are mirrored when the anchors' labelling was: then the views that fit
  // better *as detected* are the mirrored ones. Of the two readings, the one that mirrors fewer
  // views is taken (the first on a tie).
  std::vector<uint8_t> flip_inverted(nc, 0);
  std::fill(flip.begin(), flip.end(), 0);
  size_t flipped = 0, flipped_inverted = 0;
  for (size_t c = 0; c < nc; ++c) {
    double as_is = 0, swapped = 0;
    for (const auto& [l, r] : pairs) {
      if (!ok[static_cast<size_t>(l)] || !ok[static_cast<size_t>(r)]) continue;
      for (int j : {l, r}) {
        if (!has(c, j)) continue;
        as_is += PointGapPx(ray(c, j), focal[c], X[static_cast<size_t>(j)], cap);
        swapped += PointGapPx(ray(c, j), focal[c], X[static_cast<size_t>(mirror[static_cast<size_t>(j)])], cap);
      }
    }
    flip[c] = swapped + prior < as_is;
    flip_inverted[c] = as_is + prior < swapped;
    flipped += flip[c];
    flipped_inverted += flip_inverted[c];
  }
  if (flipped_inverted < flipped) flip.swap(flip_inverted);
  std::vector<int> out;
  for (size_t c = 0; c < nc; ++c) if (flip[c]) out.push_back(static_cast<int>(c));
  return out;
}

}  // namespace sbmpd
