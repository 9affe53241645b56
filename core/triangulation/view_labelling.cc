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
  return std::min(cap, RayGapPx(f, r, X));
}

// Two observations of one joint: the midpoint of their rays' closest approach, and its mean gap
// in the two views (pixels), capped; `cap` for (near) parallel rays or a point behind a camera.
double PairGapPx(const RayObservation& a, double fa, const RayObservation& b, double fb, double cap) {
  Eigen::Vector3d X;
  double ta, tb;
  if (!ClosestApproach(a, b, &X, &ta, &tb)) return cap;
  const double half = (a.origin + ta * a.direction - X).norm();
  return std::min(cap, 0.5 * (fa * half / ta + fb * half / tb));
}

// TriangulateJoint's robust rule with PointGapPx for the reprojection (no lens model): least
// squares, then while the worst gap is above max_reprojection_px and more than min_views remain,
// drop that ray and solve again. False when degenerate.
bool RobustPoint(const std::vector<Camera>* cameras, std::vector<RayObservation>& rays, const std::vector<double>& focal,
                 const TriangulationOptions& o, Eigen::Vector3d* X) {
  const size_t min_views = static_cast<size_t>(std::max(2, o.min_views));
  if (rays.size() < min_views) return false;
  bool consensus_tried = !o.consensus;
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
    if (!consensus_tried) {
      consensus_tried = true;
      std::vector<RayObservation> agree = ConsensusRays(*cameras, rays, o.max_reprojection_px);
      if (agree.size() >= min_views && agree.size() < rays.size()) {
        rays = std::move(agree);
        continue;
      }
    }
    rays.erase(rays.begin() + static_cast<std::ptrdiff_t>(worst));
  }
}

// One frame's observations as the labelling sees them: observation (c, j) under the current
// labels is the table's (c, label(c, j)).
class Frame {
 public:
  Frame(const std::vector<Camera>& cameras, const std::vector<RayObservation>& rays, const std::vector<uint8_t>& present,
        const TriangulationOptions& options)
      : cameras_(cameras), rays_(rays), present_(present), options_(options),
        nc_(std::min(cameras.size(), present.size() / kNumJoints)), cap_(CapPx(options)) {
    const auto& m = options.mirror;
    for (int j = 0; j < kNumJoints; ++j) {
      const int k = m[static_cast<size_t>(j)];
      if (k > j && k < kNumJoints && m[static_cast<size_t>(k)] == j) pairs_.emplace_back(j, k);
    }
    focal_.resize(nc_);
    for (size_t c = 0; c < nc_; ++c) focal_[c] = cameras[c].K(0, 0);
    swap_.assign(nc_ * kNumJoints, 0);
    ChooseAnchors(cameras);
  }

  bool Empty() const { return anchors_.size() < 2; }
  const std::vector<std::pair<int, int>>& pairs() const { return pairs_; }
  size_t cameras() const { return nc_; }
  std::vector<uint8_t>& swap() { return swap_; }

  // Observation (c, j) under the current labels, or nullptr.
  const RayObservation* Obs(size_t c, int j) const {
    const size_t i = c * kNumJoints + static_cast<size_t>(j);
    const size_t jj = static_cast<size_t>(swap_[i] ? options_.mirror[static_cast<size_t>(j)] : j);
    return present_[c * kNumJoints + jj] ? &rays_[c * kNumJoints + jj] : nullptr;
  }

  // d_ab (view_labelling.h step 2) over the anchors for the given pairs, under the current labels.
  std::vector<double> Agreement(const std::vector<std::pair<int, int>>& pairs) const {
    const size_t K = anchors_.size();
    std::vector<double> d(K * K, 0.0);
    for (size_t i = 0; i < K; ++i) {
      for (size_t k = i + 1; k < K; ++k) {
        const size_t a = anchors_[i], b = anchors_[k];
        double same = 0, crossed = 0;
        for (const auto& [l, r] : pairs) {
          const RayObservation *al = Obs(a, l), *ar = Obs(a, r), *bl = Obs(b, l), *br = Obs(b, r);
          if (!(al && ar && bl && br)) continue;
          same += Gap(*al, *bl) + Gap(*ar, *br);
          crossed += Gap(*al, *br) + Gap(*ar, *bl);
        }
        d[i * K + k] = d[k * K + i] = crossed - same;
      }
    }
    return d;
  }

  // Step 3: the anchor labelling (bit i: anchor i mirrored) minimising E, exhaustively.
  uint32_t Search(const std::vector<double>& d) const {
    const size_t K = anchors_.size();
    uint32_t best = 0;
    if (*std::min_element(d.begin(), d.end()) >= 0) return best;
    std::vector<double> h(K, 0.0), sigma(K, 1.0);
    for (size_t a = 0; a < K; ++a) for (size_t b = 0; b < K; ++b) h[a] += d[a * K + b];
    uint32_t s = 0;
    double E = 0, best_e = 0;
    const uint32_t states = 1u << K;
    for (uint32_t step = 1; step < states; ++step) {
      const size_t k = static_cast<size_t>(__builtin_ctz(step));
      const double sk = sigma[k];
      E += sk * h[k] + (sk > 0 ? cap_ : -cap_);
      const double* row = &d[k * K];
      for (size_t b = 0; b < K; ++b) h[b] -= 2.0 * sk * row[b];
      sigma[k] = -sk;
      s ^= 1u << k;
      if (E < best_e - 1e-9 || (E <= best_e + 1e-9 && __builtin_popcount(s) < __builtin_popcount(best))) {
        best = s;
        best_e = E;
      }
    }
    return best;
  }

  // Mirrors the given pairs of view c under the current labels.
  void Flip(size_t c, const std::vector<std::pair<int, int>>& pairs) {
    for (const auto& [l, r] : pairs) {
      swap_[c * kNumJoints + static_cast<size_t>(l)] ^= 1;
      swap_[c * kNumJoints + static_cast<size_t>(r)] ^= 1;
    }
  }

  // Step 4 for the given pairs: their joints from the anchors (current labels, anchor bits of
  // `anchor_flips` applied on top), then per camera whether mirroring those pairs fits better
  // by more than C; of the two readings the one that mirrors fewer cameras.
  std::vector<uint8_t> Decide(const std::vector<std::pair<int, int>>& pairs, uint32_t anchor_flips) {
    for (size_t i = 0; i < anchors_.size(); ++i) if ((anchor_flips >> i) & 1u) Flip(anchors_[i], pairs);
    std::array<Eigen::Vector3d, kNumJoints> X;
    std::array<bool, kNumJoints> ok{};
    std::vector<RayObservation> use;
    for (const auto& [l, r] : pairs) {
      for (int j : {l, r}) {
        use.clear();
        for (size_t a : anchors_) if (const RayObservation* o = Obs(a, j)) use.push_back(*o);
        ok[static_cast<size_t>(j)] = RobustPoint(&cameras_, use, focal_, options_, &X[static_cast<size_t>(j)]);
      }
    }
    for (size_t i = 0; i < anchors_.size(); ++i) if ((anchor_flips >> i) & 1u) Flip(anchors_[i], pairs);
    std::vector<uint8_t> flip(nc_, 0), inverted(nc_, 0);
    size_t n = 0, n_inverted = 0;
    for (size_t c = 0; c < nc_; ++c) {
      double as_is = 0, swapped = 0;
      for (const auto& [l, r] : pairs) {
        if (!ok[static_cast<size_t>(l)] || !ok[static_cast<size_t>(r)]) continue;
        for (const auto& [j, m] : {std::pair<int, int>{l, r}, std::pair<int, int>{r, l}}) {
          const RayObservation* o = Obs(c, j);
          if (!o) continue;
          as_is += PointGapPx(*o, focal_[c], X[static_cast<size_t>(j)], cap_);
          swapped += PointGapPx(*o, focal_[c], X[static_cast<size_t>(m)], cap_);
        }
      }
      flip[c] = swapped + cap_ < as_is;
      inverted[c] = as_is + cap_ < swapped;
      n += flip[c];
      n_inverted += inverted[c];
    }
    return n_inverted < n ? inverted : flip;
  }

  // The local search of the pair pass: from the current labels, the single anchor flip that
  // lowers E (with C per flip away from the whole-view labelling) most, while one does.
  uint32_t Descend(const std::vector<double>& d) const {
    const size_t K = anchors_.size();
    std::vector<double> sigma(K, 1.0);
    uint32_t s = 0;
    for (size_t iter = 0; iter < K; ++iter) {
      double best = -1e-9;
      size_t pick = K;
      for (size_t k = 0; k < K; ++k) {
        double delta = sigma[k] > 0 ? cap_ : -cap_;
        for (size_t b = 0; b < K; ++b) delta += sigma[k] * sigma[b] * d[k * K + b];
        if (delta < best) {
          best = delta;
          pick = k;
        }
      }
      if (pick == K) break;
      sigma[pick] = -sigma[pick];
      s ^= 1u << pick;
    }
    return s;
  }

 private:
  double Gap(const RayObservation& a, const RayObservation& b) const {
    return PairGapPx(a, focal_[static_cast<size_t>(a.camera)], b, focal_[static_cast<size_t>(b.camera)], cap_);
  }

  void ChooseAnchors(const std::vector<Camera>& cameras) {
    const auto& mirror = options_.mirror;
    auto has = [&](size_t c, int j) { return present_[c * kNumJoints + static_cast<size_t>(j)] != 0; };
    std::vector<size_t> views;
    std::vector<int> paired_joints(nc_, 0);
    for (size_t c = 0; c < nc_; ++c) {
      int complete = 0;
      for (const auto& [l, r] : pairs_) {
        complete += has(c, l) && has(c, r);
        paired_joints[c] += has(c, l) + has(c, r);
      }
      if (complete >= 2) views.push_back(c);
    }
    if (pairs_.empty() || views.size() <= static_cast<size_t>(kMaxAnchors)) {
      anchors_ = pairs_.empty() ? std::vector<size_t>{} : views;
      return;
    }
    Eigen::Vector3d centre = Eigen::Vector3d::Zero();
    int found = 0;
    std::vector<RayObservation> self;
    for (int j = 0; j < kNumJoints; ++j) {
      if (mirror[static_cast<size_t>(j)] != j) continue;
      self.clear();
      for (size_t c = 0; c < nc_; ++c) if (has(c, j)) self.push_back(rays_[c * kNumJoints + static_cast<size_t>(j)]);
      Eigen::Vector3d X;
      if (IntersectRays(self, {}, options_.min_eigen_ratio, &X)) {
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
    std::vector<Eigen::Vector3d> dir(nc_, Eigen::Vector3d::Zero());
    for (size_t c : views) dir[c] = (cameras[c].CenterInWorld() - centre).normalized();
    size_t first = views[0];
    for (size_t c : views) if (paired_joints[c] > paired_joints[first]) first = c;
    anchors_.push_back(first);
    std::vector<double> nearest(nc_, 2.0);  // max cosine to a chosen anchor (lower = farther)
    std::vector<uint8_t> chosen(nc_, 0);
    chosen[first] = 1;
    while (anchors_.size() < static_cast<size_t>(kMaxAnchors)) {
      const Eigen::Vector3d& last = dir[anchors_.back()];
      size_t best = nc_;
      for (size_t c : views) {
        if (chosen[c]) continue;
        nearest[c] = nearest[c] > 1.5 ? dir[c].dot(last) : std::max(nearest[c], dir[c].dot(last));
        if (best == nc_ || nearest[c] < nearest[best]) best = c;
      }
      anchors_.push_back(best);
      chosen[best] = 1;
    }
    std::sort(anchors_.begin(), anchors_.end());
  }

  const std::vector<Camera>& cameras_;
  const std::vector<RayObservation>& rays_;
  const std::vector<uint8_t>& present_;
  const TriangulationOptions& options_;
  size_t nc_;
  double cap_;
  std::vector<std::pair<int, int>> pairs_;
  std::vector<double> focal_;
  std::vector<size_t> anchors_;
  std::vector<uint8_t> swap_;
};

}  // namespace

ViewLabels LabelViews(const std::vector<Camera>& cameras, const std::vector<RayObservation>& rays,
                      const std::vector<uint8_t>& present, const TriangulationOptions& options) {
  ViewLabels out;
  Frame frame(cameras, rays, present, options);
  if (frame.Empty()) return out;
  // Whole views.
  const auto& all = frame.pairs();
  const std::vector<uint8_t> views = frame.Decide(all, frame.Search(frame.Agreement(all)));
  for (size_t c = 0; c < frame.cameras(); ++c) {
    if (!views[c]) continue;
    frame.Flip(c, all);
    out.flipped_views.push_back(static_cast<int>(c));
  }
  // Then each pair on its own, from the views' labels.
  if (options.pair_labelling) {
    for (const auto& p : all) {
      const std::vector<std::pair<int, int>> one = {p};
      const std::vector<uint8_t> flip = frame.Decide(one, frame.Descend(frame.Agreement(one)));
      for (size_t c = 0; c < frame.cameras(); ++c) {
        if (!flip[c]) continue;
        frame.Flip(c, one);
        out.flipped_pairs.emplace_back(static_cast<int>(c), p.first);
      }
    }
    std::sort(out.flipped_pairs.begin(), out.flipped_pairs.end());
  }
  out.swap = std::move(frame.swap());
  return out;
}

}  // namespace sbmpd
