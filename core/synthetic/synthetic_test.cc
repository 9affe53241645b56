// The synthetic studio is the rig of rigs/studio53.json (the one Blender renders with), and the
// synthetic performer stays inside every camera's image.
#include "core/synthetic/synthetic.h"

#include <gtest/gtest.h>

#include <cmath>
#include <fstream>
#include <set>
#include <sstream>

#include <nlohmann/json.hpp>

#include "core/io/error.h"
#include "core/io/test_dirs.h"
#include "core/synthetic/rig_layout.h"

namespace sbmpd {
namespace {

constexpr double kPi = 3.14159265358979323846;

nlohmann::json RigFile() {
  std::ifstream in(SourceDir() / "rigs" / "studio53.json");
  std::stringstream ss;
  ss << in.rdbuf();
  return nlohmann::json::parse(ss.str());
}

Eigen::Vector3d Point(const nlohmann::json& j) { return Eigen::Vector3d(j[0].get<double>(), j[1].get<double>(), j[2].get<double>()); }

// Expects `cam` at `centre` looking at `aim` (its +Z axis), level (image x horizontal) unless it
// looks straight down, with world up pointing up in the image.
void ExpectPose(const Camera& cam, const Eigen::Vector3d& centre, const Eigen::Vector3d& aim) {
  EXPECT_LT((cam.CenterInWorld() - centre).norm(), 1e-12) << cam.name;
  const Eigen::Vector3d view = cam.cam_from_world_R.row(2).transpose();
  EXPECT_LT((view - (aim - centre).normalized()).norm(), 1e-12) << cam.name;
  EXPECT_LT((cam.cam_from_world_R * cam.cam_from_world_R.transpose() - Eigen::Matrix3d::Identity()).norm(), 1e-12);
  EXPECT_NEAR(cam.cam_from_world_R.determinant(), 1.0, 1e-12) << cam.name;
  if (std::abs(view.z()) < 0.999) {
    EXPECT_NEAR(cam.cam_from_world_R(0, 2), 0.0, 1e-12) << cam.name;  // image x is horizontal
    EXPECT_LT(cam.cam_from_world_R(1, 2), 0.0) << cam.name;           // image down is world down
  }
  Eigen::Vector2d px;
  ASSERT_TRUE(ProjectToPixel(cam, aim, &px)) << cam.name;
  EXPECT_LT((px - Eigen::Vector2d(cam.width / 2.0 - 0.5, cam.height / 2.0 - 0.5)).norm(), 1e-6) << cam.name;
}

TEST(SyntheticRig, IsTheRigFile) {
  const nlohmann::json rig = RigFile();
  const auto cams = MakeStudioRig();
  const auto& tw = rig["towers"];
  const int towers = tw["count"].get<int>(), levels = static_cast<int>(tw["heights_m"].size());
  ASSERT_EQ(cams.size(), static_cast<size_t>(towers * levels) + rig["overhead"].size());
  ASSERT_EQ(cams.size(), 53u);
  const double w = rig["image_size"][0].get<double>();
  const double fx = (w / 2) / std::tan(rig["horizontal_fov_deg"].get<double>() * kPi / 360.0);
  for (size_t i = 0; i < cams.size(); ++i) {
    char name[16];
    std::snprintf(name, sizeof name, "cam_%02zu", i);
    EXPECT_EQ(cams[i].name, name);
    EXPECT_EQ(cams[i].width, 2048);
    EXPECT_EQ(cams[i].height, 2048);
    EXPECT_NEAR(cams[i].K(0, 0), fx, 1e-9);
    EXPECT_NEAR(cams[i].K(1, 1), fx, 1e-9);
    EXPECT_EQ(cams[i].K(0, 2), 1023.5);
    EXPECT_FALSE(cams[i].HasDistortion());
  }
  const double r = tw["radius_m"].get<double>();
  for (int t = 0; t < towers; ++t) {
    const double a = (tw["first_angle_deg"].get<double>() + 360.0 * t / towers) * kPi / 180.0;
    for (int l = 0; l < levels; ++l) {
      const Eigen::Vector3d centre(r * std::cos(a), r * std::sin(a), tw["heights_m"][static_cast<size_t>(l)].get<double>());
      ExpectPose(cams[static_cast<size_t>(t * levels + l)], centre, Point(tw["aim_point"]));
    }
  }
  for (size_t o = 0; o < rig["overhead"].size(); ++o) {
    const auto& oh = rig["overhead"][o];
    ExpectPose(cams[static_cast<size_t>(towers * levels) + o], Point(oh["position"]), Point(oh["aim_point"]));
  }
  // Looking straight down (overhead 0): the rig file's up hint (+Y) is up in the image.
  const Camera& down = cams[static_cast<size_t>(towers * levels)];
  EXPECT_NEAR(down.cam_from_world_R.row(1).dot(Point(rig["up_hint_when_looking_straight_down"])), -1.0, 1e-12);
}

TEST(SyntheticRig, SubsetsFollowTheRigFileRule) {
  const auto all = MakeStudioRig();
  auto names = [](const std::vector<Camera>& cams) {
    std::vector<std::string> n;
    for (const auto& c : cams) n.push_back(c.name);
    return n;
  };
  // N = 4: no overhead camera (round(4 * 5 / 53) = 0), one camera on each of 4 towers 90 deg apart.
  const auto four = MakeStudioRig(false, 4);
  EXPECT_EQ(names(four), (std::vector<std::string>{"cam_01", "cam_14", "cam_28", "cam_41"}));
  for (size_t i = 1; i < four.size(); ++i) {
    const Eigen::Vector3d a = four[i - 1].CenterInWorld(), b = four[i].CenterInWorld();
    EXPECT_NEAR(std::atan2(a.x() * b.y() - a.y() * b.x(), a.head<2>().dot(b.head<2>())), kPi / 2, 1e-12);
  }
  // N = 16: round(16 * 5 / 53) = 2 overhead cameras (overhead_order 0, 1: cam_48, cam_49), 14 on towers.
  const auto sixteen = MakeStudioRig(false, 16);
  ASSERT_EQ(sixteen.size(), 16u);
  EXPECT_EQ(sixteen[14].name, "cam_48");
  EXPECT_EQ(sixteen[15].name, "cam_49");
  std::set<int> towers;
  for (size_t i = 0; i < 14; ++i) towers.insert(std::stoi(sixteen[i].name.substr(4)) / 6);
  EXPECT_EQ(towers.size(), 8u);  // every tower used
  // A kept camera is the rig's camera, and its distortion does not depend on N.
  const auto d_all = MakeStudioRig(true), d_four = MakeStudioRig(true, 4);
  EXPECT_EQ(d_four[2].dist, d_all[28].dist);
  EXPECT_TRUE(d_four[2].HasDistortion());
  EXPECT_EQ(four[2].cam_from_world_R, all[28].cam_from_world_R);
  EXPECT_EQ(MakeStudioRig(false, 53).size(), 53u);
}

TEST(SyntheticRig, ThePerformerStaysInEveryImage) {
  const auto cams = MakeStudioRig();
  for (double yaw : {0.0, 1.0, 2.5}) {
    const auto poses = MakeWalkingSkeleton(240, 10, yaw);  // 8 s: more than one lap of the walking circle
    double furthest = 0;
    for (size_t f = 0; f < poses.size(); ++f) {
      for (int j = 0; j < kNumJoints; ++j) furthest = std::max(furthest, poses[f][j].head<2>().norm());
      const auto views = ProjectPose(cams, poses[f], 0.0, 1, static_cast<int64_t>(f));
      for (size_t c = 0; c < cams.size(); ++c) {
        for (int j = 0; j < kNumJoints; ++j) {
          ASSERT_EQ(views[c][static_cast<size_t>(j)].confidence, 0.9) << cams[c].name << " joint " << j << " frame " << f;
        }
      }
    }
    EXPECT_LT(furthest, 1.4);  // inside the capture volume (2.8 m across)
  }
}

TEST(SyntheticRig, BadLayoutsAreOneLineErrors) {
  auto message = [](const std::string& json) {
    try {
      ParseRigLayout(json, "bad.json");
    } catch (const Error& e) {
      return std::string(e.what());
    }
    return std::string("no error");
  };
  EXPECT_EQ(message("{").rfind("bad.json: not a rig layout: ", 0), 0u);
  EXPECT_EQ(message("{}").rfind("bad.json: not a rig layout: ", 0), 0u);
  std::string rig = RigFile().dump();
  const std::string fov = "\"horizontal_fov_deg\":56.0";
  ASSERT_NE(rig.find(fov), std::string::npos);
  EXPECT_EQ(message(std::string(rig).replace(rig.find(fov), fov.size(), "\"horizontal_fov_deg\":0")),
            "bad.json: horizontal_fov_deg must lie in (0, 180)");
  const std::string order = "\"tower_order\":[0,4,2,6,1,5,3,7]";
  ASSERT_NE(rig.find(order), std::string::npos);
  EXPECT_EQ(message(std::string(rig).replace(rig.find(order), order.size(), "\"tower_order\":[0,4,2,6,1,5,3,3]")),
            "bad.json: subset.tower_order must list 0..7 once each");
  EXPECT_EQ(ParseRigLayout(rig, "ok.json").cameras.size(), 53u);
}

}  // namespace
}  // namespace sbmpd
