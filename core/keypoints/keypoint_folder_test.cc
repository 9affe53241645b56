// Camera-folder matching (by name, else by order as Pose2Sim) and the real Pose2Sim files.
#include "core/keypoints/keypoint_folder.h"

#include <gtest/gtest.h>

#include <filesystem>

#include "core/io/atomic_file.h"
#include "core/io/error.h"
#include "core/synthetic/synthetic.h"
#include "core/io/test_dirs.h"

namespace sbmpd {
namespace {

std::string OnePerson(double x) {
  PersonKeypoints p(25);
  for (auto& k : p) k = {Eigen::Vector2d(x, 1), 0.9};
  return EncodeOpenPoseJson({p});
}

// Expects ScanKeypointFolder(dir, cameras) to fail with a message containing `needle`.
void ExpectScanError(const std::filesystem::path& dir, const std::vector<Camera>& cameras, const std::string& needle) {
  try {
    ScanKeypointFolder(dir, cameras);
    ADD_FAILURE() << dir;
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find(needle), std::string::npos) << e.what();
  }
}

// The Pose2Sim demo trial, found beside the repository (../shared) when present.
std::filesystem::path DemoTrial() {
  return SourceDir().parent_path() / "shared" /
         "realdata" / "pose2sim_demo" / "S00_Demo_Session" / "S00_P00_SingleParticipant" / "S00_P00_T00_StaticTrial";
}

TEST(KeypointFolder, NaturalLess) {
  EXPECT_TRUE(NaturalLess("cam2", "cam10"));
  EXPECT_FALSE(NaturalLess("cam10", "cam2"));
  EXPECT_TRUE(NaturalLess("cam01_json", "cam02_json"));
  EXPECT_TRUE(NaturalLess("a", "b"));
  EXPECT_FALSE(NaturalLess("x", "x"));
}

TEST(KeypointFolder, FoldersNamedOtherwiseAreMatchedByNaturalOrder) {
  const auto cams = MakeStudioRig(false, 3);  // cam_00, cam_01, cam_02
  const auto dir = FreshTestDir("kf_order");
  // Natural order: c2_json, c10_json, c11_json (lexicographic would put c10 first).
  const char* names[3] = {"c10_json", "c2_json", "c11_json"};
  const double xs[3] = {10, 2, 11};
  for (int i = 0; i < 3; ++i) {
    std::filesystem::create_directories(dir / names[i]);
    WriteFileAtomic(dir / names[i] / "f.0001.json", OnePerson(xs[i]));
  }
  const KeypointFolder k = ScanKeypointFolder(dir, cams);
  EXPECT_TRUE(k.matched_by_order);
  ASSERT_EQ(k.views.size(), 3u);
  EXPECT_EQ(k.views[0].folder.filename(), "c2_json");
  EXPECT_EQ(k.views[1].folder.filename(), "c10_json");
  EXPECT_EQ(k.views[2].folder.filename(), "c11_json");
  const auto det = LoadFrameDetections(k, cams.size(), 0);
  EXPECT_EQ(det[0][0].pixel.x(), 2);
  EXPECT_EQ(det[1][0].pixel.x(), 10);
  EXPECT_EQ(det[2][0].pixel.x(), 11);
  EXPECT_TRUE(k.cameras_without_folder.empty());
}

TEST(KeypointFolder, ExactNamesStayStrict) {
  const auto cams = MakeStudioRig(false, 2);
  // One folder named like a camera, one not: no fallback, the stray folder is an error.
  const auto mixed = FreshTestDir("kf_mixed");
  for (const std::string n : {cams[0].name, std::string("cam01_json")}) {
    std::filesystem::create_directories(mixed / n);
    WriteFileAtomic(mixed / n / "a_1.json", OnePerson(1));
  }
  ExpectScanError(mixed, cams, "no camera named 'cam01_json'");
  // No names match and the counts differ: cannot match by order.
  const auto three = FreshTestDir("kf_three");
  for (const char* n : {"a_json", "b_json", "c_json"}) {
    std::filesystem::create_directories(three / n);
    WriteFileAtomic(three / n / "a_1.json", OnePerson(1));
  }
  ExpectScanError(three, cams, "3 folders, 2 cameras");
  // Exact names: matched by name whatever the order.
  const auto exact = FreshTestDir("kf_exact");
  for (int i : {1, 0}) {
    std::filesystem::create_directories(exact / cams[static_cast<size_t>(i)].name);
    WriteFileAtomic(exact / cams[static_cast<size_t>(i)].name / "a_1.json", OnePerson(i));
  }
  const KeypointFolder k = ScanKeypointFolder(exact, cams);
  EXPECT_FALSE(k.matched_by_order);
  const auto det = LoadFrameDetections(k, cams.size(), 0);
  EXPECT_EQ(det[0][0].pixel.x(), 0);
  EXPECT_EQ(det[1][0].pixel.x(), 1);
}

TEST(KeypointFolder, LoadFramePeopleKeepsEveryoneAndMapsTheModel) {
  const auto cams = MakeStudioRig(false, 1);
  const auto dir = FreshTestDir("kf_people");
  std::filesystem::create_directories(dir / cams[0].name);
  PersonKeypoints a(25), b(25);
  for (int i = 0; i < 25; ++i) {
    a[static_cast<size_t>(i)] = {Eigen::Vector2d(i, 0), 0.5};
    b[static_cast<size_t>(i)] = {Eigen::Vector2d(i, 100), 0.9};
  }
  const std::string two = EncodeOpenPoseJson({a, b});
  const std::string head = "\"people\":[";
  const std::string doc = two.substr(0, two.find(head) + head.size()) + "{}," + two.substr(two.find(head) + head.size());
  WriteFileAtomic(dir / cams[0].name / "x_000000000003_keypoints.json", doc);
  const KeypointFolder k = ScanKeypointFolder(dir, cams);
  const KeypointModel b25b = LoadKeypointModel("body25b");
  const auto people = LoadFramePeople(k, 1, 0, &b25b);
  ASSERT_EQ(people[0].size(), 2u);
  EXPECT_EQ(people[0][1][1].pixel, Eigen::Vector2d(17, 100));  // BODY_25 Neck <- BODY_25B 17
  EXPECT_EQ(LoadFrameDetections(k, 1, 0, &b25b)[0][1].pixel, Eigen::Vector2d(17, 100));  // most confident: b
}

TEST(KeypointFolder, RealPose2SimFiles) {
  const auto trial = DemoTrial();
  if (!std::filesystem::exists(trial)) GTEST_SKIP() << trial << " not found";
  for (const char* folder : {"pose", "pose-associated"}) {
    // Pose2Sim's camera names are cam_01..cam_04, its folders cam01_json..cam04_json.
    std::vector<Camera> cams = MakeStudioRig(false, 4);
    for (int i = 0; i < 4; ++i) cams[static_cast<size_t>(i)].name = "cam_0" + std::to_string(i + 1);
    const KeypointFolder k = ScanKeypointFolder(trial / folder, cams);
    EXPECT_TRUE(k.matched_by_order);
    ASSERT_EQ(k.views.size(), 4u);
    for (int i = 0; i < 4; ++i) EXPECT_EQ(k.views[static_cast<size_t>(i)].folder.filename(), "cam0" + std::to_string(i + 1) + "_json");
    // 5-digit names Static_cam_01.00000.json .. 00011.
    EXPECT_EQ(k.frame_numbers.size(), 12u);
    EXPECT_EQ(k.frame_numbers.front(), 0);
    EXPECT_EQ(k.frame_numbers.back(), 11);
    const KeypointModel b25b = LoadKeypointModel("body25b");
    const auto people = LoadFramePeople(k, 4, 0, &b25b);
    for (const auto& view : people) {
      ASSERT_FALSE(view.empty());
      EXPECT_GT(view[0][1].confidence, 0.0);  // Neck present
      EXPECT_GT(view[0][8].confidence, 0.0);  // MidHip from the hips
      EXPECT_EQ(view[0][15].confidence, 0.0); // REye: zero in this data set
    }
  }
}

TEST(KeypointFolder, FrameNumberDigitCounts) {
  EXPECT_EQ(FrameNumberFromFileName("walk.0012.json"), 12);                        // 4 digits
  EXPECT_EQ(FrameNumberFromFileName("Static_cam_01.00011.json"), 11);              // 5 digits
  EXPECT_EQ(FrameNumberFromFileName("cam_01_000000001234_keypoints.json"), 1234);  // 12 digits
}

TEST(KeypointFolder, NaturalFrameOrderAndMissingFolders) {
  const auto dir = FreshTestDir("kp_natural");
  const auto cams = MakeStudioRig(false, 3);
  std::filesystem::create_directories(dir / cams[0].name);
  std::filesystem::create_directories(dir / cams[1].name);
  const std::string doc = OnePerson(1);
  for (const char* f : {"x_9.json", "x_10.json", "x_100.json", "x_2.json"}) WriteFileAtomic(dir / cams[0].name / f, doc);
  WriteFileAtomic(dir / cams[1].name / "y_0010.json", doc);
  const KeypointFolder k = ScanKeypointFolder(dir, cams);
  EXPECT_EQ(k.frame_numbers, (std::vector<long long>{2, 9, 10, 100}));
  ASSERT_EQ(k.cameras_without_folder.size(), 1u);
  EXPECT_EQ(k.cameras_without_folder[0], cams[2].name);
  const auto det = LoadFrameDetections(k, cams.size(), 2);  // frame 10: both cameras
  EXPECT_EQ(det[0].size(), 25u);
  EXPECT_EQ(det[1].size(), 25u);
  EXPECT_TRUE(det[2].empty());
  EXPECT_TRUE(LoadFrameDetections(k, cams.size(), 0)[1].empty());  // frame 2: camera 1 has no file
}

TEST(KeypointFolder, BadLayoutsAreErrors) {
  const auto cams = MakeStudioRig(false, 2);
  ExpectScanError(FreshTestDir("kp_none") / "missing", cams, "does not exist");
  ExpectScanError(FreshTestDir("kp_empty"), cams, "no camera subfolders");
  const auto stray = FreshTestDir("kp_stray");
  std::filesystem::create_directories(stray / "cam_99");
  ExpectScanError(stray, cams, "no camera named 'cam_99'");
  const auto nojson = FreshTestDir("kp_nojson");
  std::filesystem::create_directories(nojson / cams[0].name);
  ExpectScanError(nojson, cams, "holds no .json");
  const auto dup = FreshTestDir("kp_dup");
  std::filesystem::create_directories(dup / cams[0].name);
  WriteFileAtomic(dup / cams[0].name / "a_1.json", "{}");
  WriteFileAtomic(dup / cams[0].name / "b_001.json", "{}");
  ExpectScanError(dup, cams, "frame number 1 also used");
}

// Regression (issue 12): a symbolic-link loop in the keypoint folder was an uncaught
// std::filesystem::filesystem_error (exit 3, no file named).
TEST(KeypointFolder, SymlinkLoopIsAnErrorNamingTheEntry) {
  namespace fs = std::filesystem;
  const auto d = FreshTestDir("kp_loop");
  std::vector<Camera> cams = MakeStudioRig(false, 2);
  cams.resize(1);
  fs::create_directories(d / cams[0].name);
  WriteFileAtomic(d / cams[0].name / "f_000001.json", OnePerson(10));
  fs::create_symlink(d / "loop_b", d / "loop_a");
  fs::create_symlink(d / "loop_a", d / "loop_b");
  ExpectScanError(d, cams, "loop_");
  fs::remove(d / "loop_a");
  fs::remove(d / "loop_b");
  fs::create_symlink(d / cams[0].name / "self.json", d / cams[0].name / "self.json");
  ExpectScanError(d, cams, "self.json");
}
}  // namespace
}  // namespace sbmpd
