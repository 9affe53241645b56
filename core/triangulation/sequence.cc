#include "core/triangulation/sequence.h"

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <functional>

#include "core/io/parallel.h"

namespace sbmpd {
namespace {

double Median(std::vector<float>& v) {
  if (v.empty()) return std::nan("");
  const size_t mid = v.size() / 2;
  std::nth_element(v.begin(), v.begin() + static_cast<std::ptrdiff_t>(mid), v.end());
  double m = v[mid];
  if (v.size() % 2 == 0) {
    m = 0.5 * (m + *std::max_element(v.begin(), v.begin() + static_cast<std::ptrdiff_t>(mid)));
  }
  return m;
}


bool AnyJoint(const PersonKeypoints& p) {
  for (const auto& k : p) if (k.confidence > 0.0) return true;
  return false;
}

double MedianOf(std::vector<double> v) {
  v.erase(std::remove_if(v.begin(), v.end(), [](double x) { return !std::isfinite(x); }), v.end());
  if (v.empty()) return std::nan("");
  std::sort(v.begin(), v.end());
  const size_t m = v.size() / 2;
  return v.size() % 2 ? v[m] : 0.5 * (v[m - 1] + v[m]);
}

// Builds the skeleton and the summary from per-frame results; `has_people` and `detected` are
// frames x cameras flags.
SequenceTriangulation Assemble(const std::vector<Camera>& cameras, const std::vector<long long>& frame_numbers,
                               const std::vector<FrameTriangulation>& frames, const std::vector<uint8_t>& has_people,
                               const std::vector<uint8_t>& detected) {
  const size_t n = frame_numbers.size();
  const size_t nc = cameras.size();
  SequenceTriangulation out;
  out.skeleton.frame_numbers = frame_numbers;
  out.skeleton.poses.resize(n);
  const auto& names = Body25JointNames();
  std::vector<ExtraColumn> views(kNumJoints), errs(kNumJoints);
  for (int j = 0; j < kNumJoints; ++j) {
    views[j].name = names[j] + "_views";
    errs[j].name = names[j] + "_err_px";
    views[j].values.resize(n);
    errs[j].values.resize(n);
  }
  TriangulationSummary& s = out.summary;
  s.frames = static_cast<long long>(n);
  s.joints_total = static_cast<long long>(n) * kNumJoints;
  s.cameras.resize(nc);
  for (size_t c = 0; c < nc; ++c) s.cameras[c].name = cameras[c].name;
  std::vector<std::vector<float>> residuals(nc);
  std::vector<float> all_residuals;
  for (size_t f = 0; f < n; ++f) {
    for (size_t c = 0; c < nc; ++c) {
      s.cameras[c].frames_with_people += has_people[f * nc + c];
      s.cameras[c].frames_detected += detected[f * nc + c];
    }
    out.skeleton.poses[f] = frames[f].pose;
    if (!frames[f].flipped_cameras.empty()) {
      ++s.frames_with_flipped_views;
      s.views_flipped += static_cast<long long>(frames[f].flipped_cameras.size());
      for (int c : frames[f].flipped_cameras) ++s.cameras[static_cast<size_t>(c)].flipped;
      s.flipped_views.emplace_back(frame_numbers[f], frames[f].flipped_cameras);
    }
    for (const auto& [c, joint] : frames[f].flipped_pairs) {
      ++s.pairs_flipped;
      ++s.cameras[static_cast<size_t>(c)].pairs_flipped;
      s.flipped_pairs.push_back({frame_numbers[f], c, joint});
    }
    for (int j = 0; j < kNumJoints; ++j) {
      const JointTriangulation& jt = frames[f].joints[j];
      views[j].values[f] = jt.views_used;
      errs[j].values[f] = jt.rms_reprojection_px;
      switch (jt.status) {
        case JointStatus::kOk: ++s.joints_triangulated; break;
        case JointStatus::kTooFewViews: ++s.joints_too_few_views; break;
        case JointStatus::kDegenerate: ++s.joints_degenerate; break;
      }
      for (int c : jt.rejected_cameras) {
        ++s.cameras[static_cast<size_t>(c)].rejected;
        ++s.cameras[static_cast<size_t>(c)].offered;
      }
      for (const auto& [c, e] : jt.residuals_px) {
        ++s.cameras[static_cast<size_t>(c)].used;
        ++s.cameras[static_cast<size_t>(c)].offered;
        residuals[static_cast<size_t>(c)].push_back(static_cast<float>(e));
        all_residuals.push_back(static_cast<float>(e));
      }
    }
  }
  for (size_t c = 0; c < nc; ++c) s.cameras[c].median_reprojection_px = Median(residuals[c]);
  s.median_reprojection_px = Median(all_residuals);
  for (int j = 0; j < kNumJoints; ++j) out.skeleton.extras.push_back(std::move(views[j]));
  for (int j = 0; j < kNumJoints; ++j) out.skeleton.extras.push_back(std::move(errs[j]));
  FinishDiagnostics(&s);
  return out;
}

}  // namespace

void FinishDiagnostics(TriangulationSummary* summary) {
  constexpr long long kMinOffered = 20;
  auto& cams = summary->cameras;
  summary->suspect_cameras.clear();
  for (auto& c : cams) {
    c.contributed_share = summary->joints_triangulated ? double(c.used) / summary->joints_triangulated : 0.0;
    c.rejected_share = c.offered ? double(c.rejected) / c.offered : 0.0;
    c.suspect = false;
  }
  for (size_t i = 0; i < cams.size(); ++i) {
    if (cams[i].offered < kMinOffered) continue;
    std::vector<double> others_rejected, others_median;
    for (size_t k = 0; k < cams.size(); ++k) {
      if (k == i || cams[k].offered < kMinOffered) continue;
      others_rejected.push_back(cams[k].rejected_share);
      others_median.push_back(cams[k].median_reprojection_px);
    }
    if (others_rejected.empty()) continue;
    const double r = MedianOf(others_rejected), e = MedianOf(others_median);
    const bool by_rejection = cams[i].rejected_share >= 0.5 && cams[i].rejected_share >= 3.0 * r;
    const bool by_error = std::isfinite(cams[i].median_reprojection_px) && cams[i].median_reprojection_px >= 2.0 &&
                          std::isfinite(e) && cams[i].median_reprojection_px >= 3.0 * e;
    cams[i].suspect = by_rejection || by_error;
    if (cams[i].suspect) summary->suspect_cameras.push_back(cams[i].name);
  }
}

SequenceTriangulation TriangulateSequence(const std::vector<Camera>& cameras,
                                          const std::vector<long long>& frame_numbers,
                                          const DetectionLoader& load, const TriangulationOptions& options,
                                          Progress* progress) {
  const size_t n = frame_numbers.size();
  const size_t nc = cameras.size();
  std::vector<FrameTriangulation> frames(n);
  std::vector<uint8_t> seen(n * nc, 0);
  ParallelFor(0, static_cast<int64_t>(n), [&](int64_t f) {
    const std::vector<PersonKeypoints> det = load(static_cast<size_t>(f));
    for (size_t c = 0; c < nc && c < det.size(); ++c) seen[static_cast<size_t>(f) * nc + c] = AnyJoint(det[c]);
    frames[static_cast<size_t>(f)] = TriangulateFrame(cameras, det, options);
    if (progress) progress->Add(1);
  }, 8);
  if (progress) progress->Finish();
  return Assemble(cameras, frame_numbers, frames, seen, seen);
}

SequenceTriangulation TriangulatePeopleSequence(const std::vector<Camera>& cameras,
                                                const std::vector<long long>& frame_numbers,
                                                const PeopleLoader& load, const TriangulationOptions& options,
                                                const AssociationOptions& association, Progress* progress) {
  constexpr size_t kBlock = 1024;
  const size_t n = frame_numbers.size();
  const size_t nc = cameras.size();
  std::vector<FrameTriangulation> frames(n);
  std::vector<uint8_t> has_people(n * nc, 0), detected(n * nc, 0);
  PerformerTrack track;
  long long multi = 0, lost = 0;
  for (size_t b0 = 0; b0 < n; b0 += kBlock) {
    const size_t bn = std::min(kBlock, n - b0);
    std::vector<std::vector<std::vector<PersonKeypoints>>> pending(bn);
    std::vector<uint8_t> is_pending(bn, 0);
    // 1. Load (parallel); frames with one person per view at most are triangulated at once.
    ParallelFor(0, static_cast<int64_t>(bn), [&](int64_t i) {
      const size_t f = b0 + static_cast<size_t>(i);
      std::vector<std::vector<PersonKeypoints>> people = load(f);
      bool several = false;
      for (size_t c = 0; c < nc && c < people.size(); ++c) {
        has_people[f * nc + c] = !people[c].empty();
        several = several || people[c].size() > 1;
      }
      if (several) {
        pending[static_cast<size_t>(i)] = std::move(people);
        is_pending[static_cast<size_t>(i)] = 1;
        return;
      }
      std::vector<PersonKeypoints> det(nc);
      for (size_t c = 0; c < nc && c < people.size(); ++c) {
        if (people[c].empty()) continue;
        det[c] = std::move(people[c][0]);
        detected[f * nc + c] = AnyJoint(det[c]);
      }
      frames[f] = TriangulateFrame(cameras, det, options);
      if (progress) progress->Add(1);
    }, 8);
    // 2. Association in frame order (the track runs through the single-person frames too).
    std::vector<std::vector<PersonKeypoints>> chosen(bn);
    for (size_t i = 0; i < bn; ++i) {
      const size_t f = b0 + i;
      if (!is_pending[i]) {
        UpdateTrackFromPose(frames[f].pose, association, &track);
        continue;
      }
      ++multi;
      PerformerSelection sel = SelectPerformer(cameras, pending[i], options, association, &track);
      if (!sel.found) ++lost;
      for (size_t c = 0; c < nc && c < sel.detections.size(); ++c) detected[f * nc + c] = AnyJoint(sel.detections[c]);
      chosen[i] = std::move(sel.detections);
      pending[i].clear();
    }
    // 3. Triangulate the associated frames (parallel).
    ParallelFor(0, static_cast<int64_t>(bn), [&](int64_t i) {
      if (!is_pending[static_cast<size_t>(i)]) return;
      frames[b0 + static_cast<size_t>(i)] = TriangulateFrame(cameras, chosen[static_cast<size_t>(i)], options);
      if (progress) progress->Add(1);
    }, 8);
  }
  if (progress) progress->Finish();
  SequenceTriangulation out = Assemble(cameras, frame_numbers, frames, has_people, detected);
  out.summary.frames_multi_person = multi;
  out.summary.frames_performer_lost = lost;
  return out;
}

PeopleSequenceTriangulation TriangulatePeopleSequences(const std::vector<Camera>& cameras,
                                                       const std::vector<long long>& frame_numbers,
                                                       const PeopleLoader& load, const TriangulationOptions& options,
                                                       const AssociationOptions& association, int people,
                                                       Progress* progress) {
  constexpr size_t kBlock = 1024;
  const bool automatic = people == kPeopleAuto;
  const size_t n = frame_numbers.size(), nc = cameras.size();
  size_t np = automatic ? 0 : static_cast<size_t>(std::max(0, people));
  std::vector<std::vector<FrameTriangulation>> frames(np, std::vector<FrameTriangulation>(n));
  std::vector<uint8_t> has_people(n * nc, 0);
  std::vector<std::vector<uint8_t>> detected(np, std::vector<uint8_t>(n * nc, 0));
  PeopleSequenceTriangulation out;
  out.found.assign(np, std::vector<uint8_t>(n, 0));
  out.acquired.assign(np, std::vector<uint8_t>(n, 0));
  std::vector<PeopleTrack> tracks(np);
  for (size_t b0 = 0; b0 < n; b0 += kBlock) {
    const size_t bn = std::min(kBlock, n - b0);
    std::vector<std::vector<std::vector<PersonKeypoints>>> loaded(bn);
    ParallelFor(0, static_cast<int64_t>(bn), [&](int64_t i) {
      const size_t f = b0 + static_cast<size_t>(i);
      loaded[static_cast<size_t>(i)] = load(f);
      for (size_t c = 0; c < nc && c < loaded[static_cast<size_t>(i)].size(); ++c)
        has_people[f * nc + c] = !loaded[static_cast<size_t>(i)][c].empty();
    }, 8);
    // Association in frame order; then each performer's frames triangulated (parallel).
    std::vector<std::vector<std::vector<PersonKeypoints>>> chosen(bn);
    for (size_t i = 0; i < bn; ++i) {
      const size_t f = b0 + i;
      std::vector<PerformerSelection> sel =
          SelectPeople(cameras, loaded[i], options, association, &tracks, automatic ? kMaxPeopleAuto : 0);
      for (; np < tracks.size(); ++np) {  // new performers (auto): not seen in the frames before
        frames.emplace_back(n);
        detected.emplace_back(n * nc, 0);
        out.found.emplace_back(n, 0);
        out.acquired.emplace_back(n, 0);
      }
      for (size_t k = 0; k < np; ++k) {
        out.found[k][f] = sel[k].found;
        out.acquired[k][f] = sel[k].found && sel[k].acquired;
        for (size_t c = 0; c < nc && c < sel[k].detections.size(); ++c)
          detected[k][f * nc + c] = sel[k].found && AnyJoint(sel[k].detections[c]);
        chosen[i].push_back(sel[k].found ? std::move(sel[k].detections) : std::vector<PersonKeypoints>(nc));
      }
      loaded[i].clear();
    }
    for (size_t i = 0; i < bn; ++i) chosen[i].resize(np, std::vector<PersonKeypoints>(nc));
    ParallelFor(0, static_cast<int64_t>(bn * np), [&](int64_t job) {
      const size_t i = static_cast<size_t>(job) / np, k = static_cast<size_t>(job) % np;
      frames[k][b0 + i] = TriangulateFrame(cameras, chosen[i][k], options);
    }, 8);
    if (progress) progress->Add(static_cast<int64_t>(bn));
  }
  if (automatic) {
    // Auto: a performer found in fewer than kMinAutoFrames frames is taken for a chance agreement
    // of detections, not a person; the others keep their order of first sight.
    size_t kept = 0;
    for (size_t k = 0; k < np; ++k) {
      if (std::count(out.found[k].begin(), out.found[k].end(), 1) < kMinAutoFrames) continue;
      if (kept != k) {
        frames[kept] = std::move(frames[k]);
        detected[kept] = std::move(detected[k]);
        out.found[kept] = std::move(out.found[k]);
        out.acquired[kept] = std::move(out.acquired[k]);
      }
      ++kept;
    }
    np = kept;
    frames.resize(np);
    detected.resize(np);
    out.found.resize(np);
    out.acquired.resize(np);
  }
  if (progress) progress->Finish();
  for (size_t k = 0; k < np; ++k) {
    out.people.push_back(Assemble(cameras, frame_numbers, frames[k], has_people, detected[k]));
    long long lost = 0;
    for (size_t f = 0; f < n; ++f) lost += !out.found[k][f];
    out.people.back().summary.frames_multi_person = static_cast<long long>(n);
    out.people.back().summary.frames_performer_lost = lost;
  }
  return out;
}

PeopleSequenceTriangulation TriangulateKeypointFolderPeople(const std::vector<Camera>& cameras,
                                                            const KeypointFolder& folder,
                                                            const TriangulationOptions& options, int people,
                                                            Progress* progress, const KeypointModel* model,
                                                            const AssociationOptions& association) {
  auto load = [&](size_t pos) { return LoadFramePeople(folder, cameras.size(), pos, model); };
  TriangulationOptions with_model = options;
  if (model) with_model.mirror = model->body25_mirror;
  PeopleSequenceTriangulation out =
      TriangulatePeopleSequences(cameras, folder.frame_numbers, load, with_model, association, people, progress);
  for (SequenceTriangulation& p : out.people) p.summary.cameras_without_folder = folder.cameras_without_folder;
  return out;
}

SequenceTriangulation TriangulateKeypointFolder(const std::vector<Camera>& cameras, const KeypointFolder& folder,
                                                const TriangulationOptions& options, Progress* progress,
                                                const KeypointModel* model, const AssociationOptions& association) {
  auto load = [&](size_t pos) { return LoadFramePeople(folder, cameras.size(), pos, model); };
  TriangulationOptions with_model = options;  // the model's own left/right pairs
  if (model) with_model.mirror = model->body25_mirror;
  SequenceTriangulation out =
      TriangulatePeopleSequence(cameras, folder.frame_numbers, load, with_model, association, progress);
  out.summary.cameras_without_folder = folder.cameras_without_folder;
  return out;
}

}  // namespace sbmpd
