// Triangulation of a whole keypoint folder, frame-parallel, with the diagnostics a user needs
// ("which camera is bad?", "why was no person triangulated?"): per camera the frames it saw the
// performer in, the joints it offered, used and had rejected, the share of the triangulated joints
// it contributed to, its median reprojection error, and whether it looks badly calibrated.
//
// Suspect cameras (a documented rule, ours): among the cameras that offered >= 20 observations,
// camera c is suspect when
//   (a) rejected_share(c) >= 0.5 and >= 3 x the median rejected_share of the other cameras, or
//   (b) median_reprojection_px(c) >= 2 px and >= 3 x the median of the other cameras' medians.
// (a) catches a bad camera under robust rejection (its rays are dropped nearly always), (b) under
// plain least squares (--max-reprojection-px 0), where it keeps its rays but not their agreement.
// A camera 1 degree off at 3 m misses by ~30 px at f ~ 1700 px: far beyond both.
#pragma once

#include <array>
#include <functional>
#include <string>
#include <utility>
#include <vector>

#include "core/camera/camera.h"
#include "core/io/progress.h"
#include "core/keypoints/keypoint_folder.h"
#include "core/triangulation/person_association.h"
#include "core/skeleton/skeleton.h"
#include "core/triangulation/triangulation.h"

namespace sbmpd {

struct CameraDiagnostics {
  std::string name;
  long long frames_with_people = 0;  // frames whose file held >= 1 person
  long long frames_detected = 0;     // frames where the performer was seen (after association)
  long long offered = 0;    // observations at or above min_confidence
  long long used = 0;       // kept in the final solve
  long long rejected = 0;   // dropped by the robust step
  long long flipped = 0;    // frames whose view the labelling mirrored back (left/right swapped)
  long long pairs_flipped = 0;  // single left/right pairs mirrored back after that (pair pass)
  double median_reprojection_px = std::nan("");  // over the observations used
  double contributed_share = 0;  // used / joints_triangulated: share of the 3D joints it helped make
  double rejected_share = 0;     // rejected / offered
  bool suspect = false;          // the rule above
};

struct TriangulationSummary {
  long long frames = 0;
  long long joints_total = 0;         // frames x 25
  long long joints_triangulated = 0;
  long long joints_too_few_views = 0;
  long long joints_degenerate = 0;
  double median_reprojection_px = std::nan("");
  std::vector<CameraDiagnostics> cameras;  // calibration order
  std::vector<std::string> cameras_without_folder;
  std::vector<std::string> suspect_cameras;  // names, calibration order
  // Whole-view left/right labelling: frames with a mirrored view, and per such frame the frame
  // number and the cameras mirrored back (calibration indices, ascending).
  long long frames_with_flipped_views = 0;
  long long views_flipped = 0;
  std::vector<std::pair<long long, std::vector<int>>> flipped_views;
  // The pair pass: (frame number, camera, the pair's first BODY_25 joint) of each single pair mirrored back.
  long long pairs_flipped = 0;
  std::vector<std::array<long long, 3>> flipped_pairs;
  long long frames_multi_person = 0;     // frames where some view held several people (associated)
  long long frames_performer_lost = 0;   // of those, frames where the performer was not found
};

// Fills contributed_share, rejected_share, suspect and suspect_cameras from the counts.
void FinishDiagnostics(TriangulationSummary* summary);

struct SequenceTriangulation {
  SkeletonSequence skeleton;  // extras: <Joint>_views and <Joint>_err_px (RMS reprojection, px)
  TriangulationSummary summary;
};

// Per-frame detections source: given a frame position, returns one PersonKeypoints per camera.
using DetectionLoader = std::function<std::vector<PersonKeypoints>(size_t frame_pos)>;

// Triangulates `num_frames` frames (frame numbers given) on DefaultThreadCount() threads.
SequenceTriangulation TriangulateSequence(const std::vector<Camera>& cameras,
                                          const std::vector<long long>& frame_numbers,
                                          const DetectionLoader& load, const TriangulationOptions& options,
                                          Progress* progress = nullptr);

// Per-frame people source: given a frame position, every person of every camera (BODY_25).
using PeopleLoader = std::function<std::vector<std::vector<PersonKeypoints>>(size_t frame_pos)>;

// Like TriangulateSequence, with bystanders: frames where every view holds one person at most are
// triangulated directly (the fast path); the others go through SelectPerformer, the performer
// being followed from frame to frame (person_association.h). Frames are processed in blocks so
// memory stays bounded.
SequenceTriangulation TriangulatePeopleSequence(const std::vector<Camera>& cameras,
                                                const std::vector<long long>& frame_numbers,
                                                const PeopleLoader& load, const TriangulationOptions& options,
                                                const AssociationOptions& association, Progress* progress = nullptr);

// Several performers (issue 26, `sbmpd triangulate --people N`): every frame goes through
// SelectPeople in frame order (a view holding one person says nothing of who it is), then each
// performer's frames are triangulated from their own detections, in parallel. people[k] is
// performer k's sequence (its summary counts the views it used); found[k][f] says whether
// performer k was found in frame f, acquired[k][f] whether that frame acquired them (their first
// sight, or after a loss). Frames are processed in blocks so memory stays bounded.
// `people` = kPeopleAuto: every person some frame shows in 3 views or more becomes a performer (up
// to kMaxPeopleAuto), in the order of first sight; one found in fewer than kMinAutoFrames frames
// over the take is dropped (detections of different people that agreed by chance).
constexpr int kPeopleAuto = 0;
constexpr int kMaxPeopleAuto = 8;
constexpr long kMinAutoFrames = 15;  // half a second at 30 fps
struct PeopleSequenceTriangulation {
  std::vector<SequenceTriangulation> people;
  std::vector<std::vector<uint8_t>> found, acquired;
};
PeopleSequenceTriangulation TriangulatePeopleSequences(const std::vector<Camera>& cameras,
                                                       const std::vector<long long>& frame_numbers,
                                                       const PeopleLoader& load, const TriangulationOptions& options,
                                                       const AssociationOptions& association, int people,
                                                       Progress* progress = nullptr);

// Convenience: load a scanned keypoint folder (keypoints of `model`, nullptr = BODY_25) and
// triangulate it with TriangulatePeopleSequence; the view labelling uses the model's mirror pairs.
SequenceTriangulation TriangulateKeypointFolder(const std::vector<Camera>& cameras, const KeypointFolder& folder,
                                                const TriangulationOptions& options, Progress* progress = nullptr,
                                                const KeypointModel* model = nullptr,
                                                const AssociationOptions& association = AssociationOptions());
// The same with TriangulatePeopleSequences for `people` performers.
PeopleSequenceTriangulation TriangulateKeypointFolderPeople(const std::vector<Camera>& cameras,
                                                            const KeypointFolder& folder,
                                                            const TriangulationOptions& options, int people,
                                                            Progress* progress = nullptr,
                                                            const KeypointModel* model = nullptr,
                                                            const AssociationOptions& association = AssociationOptions());

}  // namespace sbmpd
