// OpenPose JSON keypoint files (method.md "Conventions", docs/formats.md):
//   {"version":1.3,"people":[{"person_id":[-1],"pose_keypoints_2d":[x0,y0,c0, ... ]}, ...]}
// Old files use the key "pose_keypoints". Undetected joints are 0,0,0.
#pragma once

#include <filesystem>
#include <string>
#include <string_view>
#include <vector>

#include <Eigen/Core>

namespace sbmpd {

struct Keypoint2D {
  Eigen::Vector2d pixel{0, 0};  // distorted image pixels, origin top-left
  double confidence = 0;        // 0 = not detected
};

// One detected person: `num_keypoints` keypoints in the model's order.
using PersonKeypoints = std::vector<Keypoint2D>;

// Parses the people of one OpenPose JSON document. `num_keypoints` is the model's keypoint count
// (25 for BODY_25 and BODY_25B). Person entries that are `{}` or have an empty keypoint array are
// skipped. Throws sbmpd::Error("<source>: <problem>") for invalid JSON (truncated, NaN, ...), a
// missing "people" array, a keypoint array whose length is not 3 * num_keypoints, or a
// non-finite / negative confidence.
std::vector<PersonKeypoints> ParseOpenPoseJson(std::string_view json, const std::string& source,
                                               int num_keypoints = 25);

// Reads and parses one file (same errors, naming the file).
std::vector<PersonKeypoints> ReadOpenPoseJson(const std::filesystem::path& path, int num_keypoints = 25);

// Index of the person with the highest mean confidence (ties: the first), or -1 when none.
int MostConfidentPerson(const std::vector<PersonKeypoints>& people);

// Serialises one person per entry as OpenPose JSON (version 1.3), numbers with %.6f pixels and
// %.6f confidence; used by tests and tools that write synthetic detections.
std::string EncodeOpenPoseJson(const std::vector<PersonKeypoints>& people);

// The frame number in a keypoint file name: the last run of digits in the file name before the
// extension (and before a "_keypoints" suffix), e.g. cam1_000000000042_keypoints.json -> 42,
// Static_cam_01.00005.json -> 5. Returns -1 when the name has no digits.
long long FrameNumberFromFileName(const std::string& file_name);

}  // namespace sbmpd
