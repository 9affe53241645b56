// sbmpd triangulate: OpenPose keypoint folder + calibration -> 3D skeleton CSV or TRC (method.md 3).
#include <algorithm>
#include <cstdio>
#include <memory>

#include <nlohmann/json.hpp>

#include "core/cli/command.h"
#include "core/cli/validators.h"
#include "core/io/output_set.h"
#include "core/cli/config_args.h"
#include "core/io/error.h"
#include "core/io/progress.h"
#include "core/pipeline/triangulate.h"
#include "core/skeleton/gaps.h"
#include "core/skeleton/skeleton.h"
#include "core/skeleton/trc.h"

namespace sbmpd::cli {
namespace {

struct Options {
  explicit Options(CLI::App* sub) : config(sub) {}
  ConfigArgs config;
  std::string calib, keypoints, output, trc, models_file;
  std::vector<double> performer_at;  // floor x, y (metres) of the performer at first sight
  std::string people = "1";          // performers followed (issue 26): N or auto
  bool json = false, quiet = false;
};

bool IsTrcPath(const std::string& path) {
  std::string ext = std::filesystem::path(path).extension().string();
  std::transform(ext.begin(), ext.end(), ext.begin(), [](unsigned char c) { return static_cast<char>(std::tolower(c)); });
  return ext == ".trc";
}

// The skeleton file of `path`'s kind: TRC, a float32 array (.npy) or CSV.
void WriteSkeletonFile(OutputSet& out, const std::string& path, const SkeletonSequence& skeleton, double fps) {
  if (IsTrcPath(path)) WriteTrc(out.Stage(path), skeleton, fps, std::filesystem::path(path).filename().string());
  else if (IsSkeletonArrayPath(path)) WriteSkeletonNpy(out.Stage(path), skeleton);  // by the name asked for
  else WriteSkeletonCsv(out.Stage(path), skeleton);
}

nlohmann::json NumberOrNull(double v) { return std::isfinite(v) ? nlohmann::json(v) : nlohmann::json(); }

nlohmann::json SummaryJson(const Options& o, const StudyConfig& config, const KeypointFolder& folder, const std::vector<Camera>& cameras,
                           const TriangulationSummary& s, const GapReport& gaps) {
  nlohmann::json j;
  j["calibration"] = o.calib;
  j["keypoints"] = o.keypoints;
  j["output"] = o.output;
  if (!o.trc.empty()) j["trc"] = o.trc;
  j["parameters"] = StudyConfigJson(config)["triangulation"];
  j["config"] = StudyConfigJson(config);
  if (!o.performer_at.empty()) j["performer_at"] = o.performer_at;
  j["camera_matching"] = folder.matched_by_order ? "order" : "name";
  nlohmann::json assignment = nlohmann::json::array();
  for (const auto& v : folder.views) {
    assignment.push_back({{"camera", cameras[static_cast<size_t>(v.camera_index)].name},
                          {"folder", v.folder.filename().string()}});
  }
  j["camera_folders"] = assignment;
  j["frames"] = s.frames;
  j["joints_total"] = s.joints_total;
  j["joints_triangulated"] = s.joints_triangulated;
  j["share_triangulated"] = s.joints_total ? double(s.joints_triangulated) / s.joints_total : 0.0;
  j["joints_too_few_views"] = s.joints_too_few_views;
  j["joints_degenerate"] = s.joints_degenerate;
  j["median_reprojection_px"] = NumberOrNull(s.median_reprojection_px);
  j["cameras_without_folder"] = s.cameras_without_folder;
  j["suspect_cameras"] = s.suspect_cameras;
  nlohmann::json flips = nlohmann::json::array();
  for (const auto& [frame, cams] : s.flipped_views) {
    nlohmann::json names = nlohmann::json::array();
    for (int c : cams) names.push_back(cameras[static_cast<size_t>(c)].name);
    flips.push_back({{"frame", frame}, {"cameras", names}});
  }
  nlohmann::json pairs = nlohmann::json::array();
  for (const auto& [frame, c, joint] : s.flipped_pairs) {
    pairs.push_back({{"frame", frame}, {"camera", cameras[static_cast<size_t>(c)].name},
                     {"joint", Body25JointNames()[static_cast<size_t>(joint)]}});
  }
  j["view_labelling"] = {{"enabled", config.triangulation.view_labelling},
                         {"frames_with_flipped_views", s.frames_with_flipped_views},
                         {"views_flipped", s.views_flipped}, {"flipped", flips},
                         {"pairs_flipped", s.pairs_flipped}, {"flipped_pairs", pairs}};
  j["frames_multi_person"] = s.frames_multi_person;
  j["frames_performer_lost"] = s.frames_performer_lost;
  j["gaps"] = {{"joints_filled", gaps.joints_filled}, {"gaps_filled", gaps.gaps_filled}, {"gaps_left", gaps.gaps_left}};
  nlohmann::json cams = nlohmann::json::array();
  for (const auto& c : s.cameras) {
    cams.push_back({{"name", c.name}, {"frames_with_people", c.frames_with_people}, {"frames_detected", c.frames_detected},
                    {"offered", c.offered}, {"used", c.used}, {"rejected", c.rejected}, {"flipped", c.flipped},
                    {"pairs_flipped", c.pairs_flipped},
                    {"rejected_share", c.rejected_share}, {"contributed_share", c.contributed_share},
                    {"median_reprojection_px", NumberOrNull(c.median_reprojection_px)}, {"suspect", c.suspect}});
  }
  j["cameras"] = cams;
  return j;
}

void PrintHuman(const TriangulationSummary& s, const GapReport& gaps) {
  std::printf("triangulated %lld frames: %.1f%% of joints (%lld too few views, %lld degenerate)\n", s.frames,
              s.joints_total ? 100.0 * s.joints_triangulated / s.joints_total : 0.0, s.joints_too_few_views,
              s.joints_degenerate);
  std::printf("median reprojection error: %.3f px\n", s.median_reprojection_px);
  if (s.frames_multi_person > 0) {
    std::printf("several people in some view: %lld frames associated, performer not found in %lld\n",
                s.frames_multi_person, s.frames_performer_lost);
  }
  if (s.views_flipped > 0) {
    std::vector<const CameraDiagnostics*> by_flips;
    for (const auto& c : s.cameras) if (c.flipped > 0) by_flips.push_back(&c);
    std::stable_sort(by_flips.begin(), by_flips.end(), [](const auto* a, const auto* b) { return a->flipped > b->flipped; });
    std::printf("mirrored views undone: %lld in %lld frames; most:", s.views_flipped, s.frames_with_flipped_views);
    for (size_t i = 0; i < by_flips.size() && i < 5; ++i) std::printf(" %s (%lld)", by_flips[i]->name.c_str(), by_flips[i]->flipped);
    std::printf("\n");
  }
  if (s.pairs_flipped > 0) std::printf("single left/right pairs undone: %lld\n", s.pairs_flipped);
  std::printf("gaps: %lld filled (%lld joint-frames), %lld left missing\n", gaps.gaps_filled, gaps.joints_filled,
              gaps.gaps_left);
  std::printf("%-16s %8s %8s %10s %10s %10s %9s %9s %10s\n", "camera", "people", "seen", "offered", "used",
              "rejected", "contrib%", "reject%", "median px");
  for (const auto& c : s.cameras) {
    std::printf("%-16s %8lld %8lld %10lld %10lld %10lld %9.1f %9.1f %10.3f%s\n", c.name.c_str(), c.frames_with_people,
                c.frames_detected, c.offered, c.used, c.rejected, 100.0 * c.contributed_share,
                100.0 * c.rejected_share, c.median_reprojection_px, c.suspect ? "  SUSPECT" : "");
  }
  std::vector<const CameraDiagnostics*> order;
  for (const auto& c : s.cameras) if (c.rejected > 0) order.push_back(&c);
  std::stable_sort(order.begin(), order.end(), [](const auto* a, const auto* b) {
    return a->rejected_share > b->rejected_share;
  });
  if (order.empty()) {
    std::printf("no views rejected\n");
  } else {
    std::printf("cameras most often rejected:");
    for (size_t i = 0; i < order.size() && i < 5; ++i) {
      std::printf(" %s (%.1f%%)", order[i]->name.c_str(), 100.0 * order[i]->rejected_share);
    }
    std::printf("\n");
  }
  if (!s.suspect_cameras.empty()) {
    std::printf("suspect cameras (check their calibration):");
    for (const auto& n : s.suspect_cameras) std::printf(" %s", n.c_str());
    std::printf("\n");
  }
}

// Why nothing was triangulated, in one line, from the counts.
std::string NothingTriangulatedReason(const TriangulationSummary& s, const TriangulationConfig& t) {
  long long with_people = 0, seen = 0, offered = 0;
  for (const auto& c : s.cameras) {
    with_people += c.frames_with_people > 0;
    seen += c.frames_detected > 0;
    offered += c.offered > 0;
  }
  if (with_people == 0) return "no camera's files hold a person (empty \"people\" everywhere?)";
  if (seen < 2) return "the performer was found in fewer than 2 cameras (bystanders only, or --association-px too small?)";
  if (offered < 2) {
    return "fewer than 2 cameras have joints at confidence >= " + std::to_string(t.min_confidence) +
           " (wrong --model, or --min-confidence too high?)";
  }
  return "the cameras' rays never agree (wrong calibration, or camera folders matched to the wrong cameras?)";
}

// Several performers: each one's skeleton (and TRC) file, the summary per performer with the
// frames where they were lost and where they were acquired.
// --people: 1-kMaxPeopleAuto, or auto (kPeopleAuto).
int ParsePeople(const std::string& text) {
  if (text == "auto") return kPeopleAuto;
  try {
    size_t used = 0;
    const int n = std::stoi(text, &used);
    if (used == text.size() && n >= 1 && n <= kMaxPeopleAuto) return n;
  } catch (const std::exception&) {
  }
  throw Error("--people", "'" + text + "' is not 1-" + std::to_string(kMaxPeopleAuto) + " or auto");
}

int RunPeople(const Options& o, int people_count, const StudyConfig& config, const KeypointSession& session,
              Progress* progress) {
  const TriangulationConfig& t = config.triangulation;
  const TriangulatedPeople take = TriangulateSessionPeople(session, t, people_count, o.keypoints, progress);
  const int found = static_cast<int>(take.result.people.size());
  OutputSet out({o.calib, o.models_file});
  const std::vector<long long>& numbers = session.folder.frame_numbers;
  nlohmann::json people = nlohmann::json::array();
  for (int k = 0; k < found; ++k) {
    const SequenceTriangulation& r = take.result.people[static_cast<size_t>(k)];
    const std::string path = PerformerSkeletonPath(o.output, k + 1);
    WriteSkeletonFile(out, path, r.skeleton, t.fps);
    if (!o.trc.empty()) WriteSkeletonFile(out, PerformerSkeletonPath(o.trc, k + 1), r.skeleton, t.fps);
    const auto& found = take.result.found[static_cast<size_t>(k)];
    const auto& acquired = take.result.acquired[static_cast<size_t>(k)];
    nlohmann::json lost = nlohmann::json::array(), acq = nlohmann::json::array();
    long long frames_found = 0;
    for (size_t f = 0; f < found.size(); ++f) {
      frames_found += found[f];
      if (acquired[f]) acq.push_back(numbers[f]);
      if (!found[f] && (f == 0 || found[f - 1])) lost.push_back({numbers[f], numbers[f]});
      if (!found[f]) lost.back()[1] = numbers[f];
    }
    nlohmann::json pj = SummaryJson(o, config, session.folder, session.cameras, r.summary,
                                    take.gaps[static_cast<size_t>(k)]);
    pj["person"] = k + 1;
    pj["output"] = path;
    pj["frames_found"] = frames_found;
    pj["acquired_at_frames"] = acq;
    pj["lost_frames"] = lost;  // [first, last] frame numbers of each stretch the performer was not found
    people.push_back(pj);
  }
  out.Commit();  // every performer's files or none
  if (o.json) {
    PrintJson({{"people", found}, {"people_asked", o.people}, {"calibration", o.calib}, {"keypoints", o.keypoints},
               {"performers", people}});
    return 0;
  }
  if (o.quiet) return 0;
  for (const nlohmann::json& pj : people) {
    std::printf("performer %d: found in %lld of %lld frames (acquired at frame%s", pj["person"].get<int>(),
                pj["frames_found"].get<long long>(), pj["frames"].get<long long>(),
                pj["acquired_at_frames"].size() == 1 ? "" : "s");
    for (const auto& f : pj["acquired_at_frames"]) std::printf(" %lld", f.get<long long>());
    std::printf("), %.1f%% of joints, median reprojection %.3f px -> %s\n",
                100.0 * pj["share_triangulated"].get<double>(),
                pj["median_reprojection_px"].is_null() ? std::nan("") : pj["median_reprojection_px"].get<double>(),
                pj["output"].get<std::string>().c_str());
  }
  return 0;
}

int Run(const Options& o) {
  const StudyConfig config = o.config.Resolve();
  const int people_count = ParsePeople(o.people);
  if (people_count != 1 && !o.performer_at.empty())
    throw Error("--performer-at", "names the one performer to follow; with --people " + o.people +
                                      " every performer the views show is followed");
  const TriangulationConfig& t = config.triangulation;
  const KeypointSession session = OpenKeypointSession(o.calib, o.keypoints, t, o.models_file);
  const std::vector<Camera>& cameras = session.cameras;
  const KeypointFolder& folder = session.folder;
  for (const std::string& w : session.rig_warnings)
    std::fprintf(stderr, "sbmpd triangulate: warning: %s: %s\n", o.calib.c_str(), w.c_str());
  if (folder.matched_by_order && !o.quiet) {
    std::fprintf(stderr, "sbmpd triangulate: folder names differ from the camera names: matched by order\n");
    for (const auto& v : folder.views) {
      std::fprintf(stderr, "  camera %s <- folder %s\n", cameras[static_cast<size_t>(v.camera_index)].name.c_str(),
                   v.folder.filename().string().c_str());
    }
  }
  for (const auto& name : folder.cameras_without_folder) {
    std::fprintf(stderr, "sbmpd triangulate: warning: calibrated camera '%s' has no folder in %s: skipped\n",
                 name.c_str(), o.keypoints.c_str());
  }
  Progress progress("triangulate", static_cast<int64_t>(folder.frame_numbers.size()), "frames", !o.quiet && !o.json);
  if (people_count != 1) return RunPeople(o, people_count, config, session, &progress);
  std::optional<Eigen::Vector2d> performer_at;
  if (!o.performer_at.empty()) performer_at = Eigen::Vector2d(o.performer_at[0], o.performer_at[1]);
  const TriangulatedTake take = TriangulateSession(session, t, performer_at, &progress);
  const SequenceTriangulation& result = take.result;
  const GapReport& gaps = take.gaps;
  OutputSet out({o.calib, o.models_file});
  WriteSkeletonFile(out, o.output, result.skeleton, t.fps);
  if (!o.trc.empty())
    WriteTrc(out.Stage(o.trc), result.skeleton, t.fps, std::filesystem::path(o.trc).filename().string());
  const nlohmann::json summary = SummaryJson(o, config, folder, cameras, result.summary, gaps);
  out.Commit();  // both skeleton files or neither, an existing one kept on any failure
  if (result.summary.joints_triangulated == 0) {
    std::fprintf(stderr, "sbmpd triangulate: warning: no joint was triangulated: %s\n",
                 NothingTriangulatedReason(result.summary, t).c_str());
  }
  if (!result.summary.suspect_cameras.empty() && !o.quiet) {
    std::string names;
    for (const auto& n : result.summary.suspect_cameras) names += " " + n;
    std::fprintf(stderr, "sbmpd triangulate: warning: suspect cameras (badly calibrated?):%s\n", names.c_str());
  }
  if (o.json) PrintJson(summary);
  else if (!o.quiet) PrintHuman(result.summary, gaps);
  return 0;
}

const CommandRegistrar reg("triangulate", "Triangulate OpenPose 2D keypoints of calibrated cameras into 3D BODY_25 skeletons (CSV or TRC)",
  [](CLI::App* sub) -> Runner {
    auto o = std::make_shared<Options>(sub);
    sub->add_option("--calib", o->calib, "Calibration TOML (Pose2Sim/anipose format)")->required();
    sub->add_option("--keypoints", o->keypoints,
                    "Folder with one subfolder of OpenPose JSON per camera (matched by name, else by order)")->required();
    sub->add_option("-o,--output", o->output, "Output skeleton: CSV, a float32 array when the name ends in .npy, or TRC when it ends in .trc")->required();
    sub->add_option("--trc", o->trc, "Also write the skeleton as TRC (OpenSim markers, Y up, metres)");
    o->config.Bind("--model", "triangulation.model");
    sub->add_option("--models-file", o->models_file,
                    "Keypoint models JSON (default: the built-in core/keypoints/models/keypoint_models.json)");
    o->config.Bind("--min-confidence", "triangulation.min_confidence");
    o->config.Bind("--min-views", "triangulation.min_views");
    o->config.Bind("--max-reprojection-px", "triangulation.max_reprojection_px");
    o->config.BindFlag("--weight-by-confidence", "triangulation.weight_by_confidence", true,
                       "Weight each ray by its confidence");
    o->config.BindFlag("--no-view-labelling", "triangulation.view_labelling", false,
                       "Triangulate every view's left/right labels as detected (no mirrored-view labelling)");
    o->config.BindFlag("--no-consensus", "triangulation.consensus", false,
                       "Robust step: drop the worst view from the least squares of all views (no consensus start)");
    o->config.Bind("--association-px", "triangulation.association_px");
    o->config.Bind("--acquisition-radius-m", "triangulation.acquisition_radius_m");
    sub->add_option("--performer-at", o->performer_at,
                    "With several people: the performer stands near this floor point at first sight (X,Y metres; "
                    "default: the capture volume's centre)")
        ->expected(2)->delimiter(',')->check(FiniteRange(-1e6, 1e6));
    sub->add_option("--people", o->people,
                    "Performers to follow: 1-8, or auto (everyone seen in 3 views or more, up to 8): with more "
                    "than one each is associated across views and tracked over frames, and -o FILE writes "
                    "FILE_1, FILE_2, ... (docs/formats.md \"Several performers\")")
        ->capture_default_str();
    o->config.Bind("--max-gap", "triangulation.max_gap");
    o->config.Bind("--fps", "triangulation.fps", "Frame rate written to TRC");
    sub->add_flag("--json", o->json, "Print a JSON summary instead of the table");
    sub->add_flag("-q,--quiet", o->quiet, "No progress or summary");
    return [o] { return Run(*o); };
  });

}  // namespace
}  // namespace sbmpd::cli
