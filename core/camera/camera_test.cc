#include "core/camera/camera.h"

#include <gtest/gtest.h>

#include <opencv2/calib3d.hpp>

#include <filesystem>
#include <random>

#include "core/camera/calibration.h"
#include "core/io/atomic_file.h"
#include "core/io/error.h"
#include "core/synthetic/synthetic.h"
#include "core/io/test_dirs.h"

namespace sbmpd {
namespace {

TEST(Camera, ProjectionMatchesOpenCv) {
  const auto cams = MakeStudioRig(/*distorted=*/true);
  std::mt19937 rng(3);
  std::uniform_real_distribution<double> u(-0.8, 0.8), h(0.0, 1.9);
  for (const auto& cam : cams) {
    cv::Mat K(3, 3, CV_64F), d(1, 5, CV_64F), rvec(3, 1, CV_64F), tvec(3, 1, CV_64F);
    for (int r = 0; r < 3; ++r) for (int c = 0; c < 3; ++c) K.at<double>(r, c) = cam.K(r, c);
    for (int i = 0; i < 5; ++i) d.at<double>(0, i) = cam.dist[static_cast<size_t>(i)];
    const Eigen::Vector3d rv = RodriguesFromRotation(cam.cam_from_world_R);
    for (int i = 0; i < 3; ++i) { rvec.at<double>(i) = rv[i]; tvec.at<double>(i) = cam.cam_from_world_t[i]; }
    std::vector<cv::Point3d> pts;
    for (int i = 0; i < 20; ++i) pts.emplace_back(u(rng), u(rng), h(rng));
    std::vector<cv::Point2d> ref;
    cv::projectPoints(pts, rvec, tvec, K, d, ref);
    for (size_t i = 0; i < pts.size(); ++i) {
      Eigen::Vector2d px;
      ASSERT_TRUE(ProjectToPixel(cam, Eigen::Vector3d(pts[i].x, pts[i].y, pts[i].z), &px));
      EXPECT_NEAR(px.x(), ref[i].x, 1e-6) << cam.name;
      EXPECT_NEAR(px.y(), ref[i].y, 1e-6) << cam.name;
    }
  }
}

TEST(Camera, UndistortInvertsDistortAndMatchesOpenCv) {
  const std::array<double, 5> d = {-0.12, 0.05, 0.0012, -0.0008, 0.004};
  for (double x = -0.5; x <= 0.5; x += 0.1) {
    for (double y = -0.5; y <= 0.5; y += 0.1) {
      const Eigen::Vector2d n(x, y);
      const Eigen::Vector2d back = Undistort(d, Distort(d, n));
      EXPECT_NEAR((back - n).norm(), 0.0, 1e-12);
    }
  }
  cv::Mat K = cv::Mat::eye(3, 3, CV_64F), dist(1, 5, CV_64F);
  for (int i = 0; i < 5; ++i) dist.at<double>(0, i) = d[static_cast<size_t>(i)];
  std::vector<cv::Point2d> in = {{0.3, -0.2}}, out;
  const Eigen::Vector2d dd = Distort(d, {0.3, -0.2});
  in[0] = {dd.x(), dd.y()};
  cv::undistortPoints(in, out, K, dist, cv::noArray(), cv::noArray(),
                      cv::TermCriteria(cv::TermCriteria::COUNT | cv::TermCriteria::EPS, 100, 1e-15));
  EXPECT_NEAR(out[0].x, 0.3, 1e-9);
  EXPECT_NEAR(out[0].y, -0.2, 1e-9);
}

TEST(Camera, PointBehindIsNotProjectedAndRaysPassThroughPoints) {
  const auto cams = MakeStudioRig(true);
  Eigen::Vector2d px(-1, -1);
  const Camera& c = cams[0];
  const Eigen::Vector3d in_front(0, 0, 1.0);
  const Eigen::Vector3d behind = 2.0 * c.CenterInWorld() - in_front;  // mirrored through the centre
  EXPECT_TRUE(ProjectToPixel(c, in_front, &px));
  EXPECT_FALSE(ProjectToPixel(c, behind, &px));
  const Eigen::Vector3d X(0.2, -0.3, 1.1);
  ASSERT_TRUE(ProjectToPixel(c, X, &px));
  const Eigen::Vector3d d = PixelRayInWorld(c, px);
  const Eigen::Vector3d o = c.CenterInWorld();
  const Eigen::Vector3d v = X - o;
  EXPECT_NEAR((v - v.dot(d) * d).norm(), 0.0, 1e-10);
}

TEST(Calibration, RoundTripIsExact) {
  const auto cams = MakeStudioRig(true);
  const auto path = TestDir("cam") / "rig.toml";
  WriteCalibrationToml(path, cams);
  const auto back = ReadCalibrationToml(path);
  ASSERT_EQ(back.size(), cams.size());
  for (size_t i = 0; i < cams.size(); ++i) {
    EXPECT_EQ(back[i].name, cams[i].name);
    EXPECT_EQ(back[i].width, 2048);
    EXPECT_EQ(back[i].K, cams[i].K);
    EXPECT_EQ(back[i].dist, cams[i].dist);
    EXPECT_NEAR((back[i].cam_from_world_R - cams[i].cam_from_world_R).norm(), 0.0, 1e-14);
    EXPECT_EQ(back[i].cam_from_world_t, cams[i].cam_from_world_t);
  }
}

TEST(Calibration, ReadsPose2SimSampleFormat) {
  const std::string text = R"([cam_01]
name = "cam_01"
size = [ 1088.0, 1920.0]
matrix = [ [ 1681.2, 0.0, 532.9], [ 0.0, 1681.0, 948.1], [ 0.0, 0.0, 1.0]]
distortions = [ -0.0007, 0.0021, 9.5e-06, 1.07e-05]
rotation = [ 1.688, 1.048, -0.419]
translation = [ 0.321, 0.956, 2.890]
fisheye = false

[metadata]
adjusted = false
error = 0.0
)";
  const auto path = TestDir("cam") / "p2s.toml";
  WriteFileAtomic(path, text);
  const auto cams = ReadCalibrationToml(path);
  ASSERT_EQ(cams.size(), 1u);
  EXPECT_EQ(cams[0].width, 1088);
  EXPECT_EQ(cams[0].height, 1920);
  EXPECT_DOUBLE_EQ(cams[0].dist[3], 1.07e-05);
  EXPECT_EQ(cams[0].dist[4], 0.0);
}

TEST(Calibration, MalformedFilesGiveOneLineErrors) {
  const auto d = TestDir("cam");
  auto expect_error = [&](const std::string& name, const std::string& text, const std::string& needle) {
    WriteFileAtomic(d / name, text);
    try {
      ReadCalibrationToml(d / name);
      ADD_FAILURE() << name;
    } catch (const Error& e) {
      const std::string msg = e.what();
      EXPECT_NE(msg.find(name), std::string::npos) << msg;
      EXPECT_NE(msg.find(needle), std::string::npos) << msg;
      EXPECT_EQ(msg.find('\n'), std::string::npos) << msg;
    }
  };
  const std::string good = "[c]\nname=\"c\"\nsize=[10,10]\nmatrix=[[1,0,0],[0,1,0],[0,0,1]]\ndistortions=[0,0,0,0]\nrotation=[0,0,0]\ntranslation=[0,0,1]\n";
  expect_error("syntax.toml", "[c\nname=", "TOML syntax error");
  expect_error("nomatrix.toml", "[c]\nsize=[10,10]\n", "matrix");
  expect_error("badsize.toml", "[c]\nsize=[10]\nmatrix=[[1,0,0],[0,1,0],[0,0,1]]\n", "'size' has 1 entries");
  std::string fish = good + "fisheye = true\n";
  expect_error("fisheye.toml", fish, "fisheye");
  expect_error("empty.toml", "[metadata]\nx=1\n", "no camera");
  std::string dup = good + "[c2]\nname=\"c\"\nsize=[10,10]\nmatrix=[[1,0,0],[0,1,0],[0,0,1]]\ndistortions=[0,0,0,0]\nrotation=[0,0,0]\ntranslation=[0,0,1]\n";
  expect_error("dup.toml", dup, "duplicate");
  EXPECT_THROW(ReadCalibrationToml(d / "does_not_exist.toml"), Error);
}

// Regression (issue 12): a calibration with an absurd rotation was accepted (and every joint
// then failed, the warning blaming confidence); now the reader names the camera and the field.
TEST(Calibration, NonRotationsAndAbsurdValuesAreRejected) {
  const auto d = TestDir("cam_hostile");
  auto error_of = [&](const std::string& rotation, const std::string& matrix, const std::string& size,
                      const std::string& translation) {
    WriteFileAtomic(d / "c.toml", "[c]\nname=\"c\"\nsize=" + size + "\nmatrix=" + matrix + "\ndistortions=[0,0,0,0]\nrotation=" +
                                      rotation + "\ntranslation=" + translation + "\n");
    try {
      ReadCalibrationToml(d / "c.toml");
    } catch (const Error& e) {
      return std::string(e.what());
    }
    return std::string();
  };
  const std::string K = "[[1000,0,500],[0,1000,500],[0,0,1]]", size = "[1000,1000]", t = "[0,0,3]";
  EXPECT_EQ(error_of("[0.1,0.2,0.3]", K, size, t), "");
  EXPECT_NE(error_of("[1e200,1e200,1e200]", K, size, t).find("camera 'c': rotation"), std::string::npos);
  EXPECT_NE(error_of("[1e5,0,0]", K, size, t).find("Rodrigues vector of length"), std::string::npos);
  EXPECT_NE(error_of("[0,0,0]", "[[1000,0,500],[0,1000,500],[0,0,2]]", size, t).find("matrix must be"), std::string::npos);
  EXPECT_NE(error_of("[0,0,0]", "[[-1000,0,500],[0,1000,500],[0,0,1]]", size, t).find("focal"), std::string::npos);
  EXPECT_NE(error_of("[0,0,0]", K, "[1e300,1000]", t).find("size must be"), std::string::npos);
  EXPECT_NE(error_of("[0,0,0]", K, size, "[1e300,0,0]").find("translation"), std::string::npos);
  EXPECT_NE(error_of("[0,0,0]", K, size, "[nan,0,0]").find("not a finite number"), std::string::npos);
  Camera c;
  c.width = c.height = 10;
  c.cam_from_world_R = 2 * Eigen::Matrix3d::Identity();
  EXPECT_NE(CameraProblem(c).find("not a rotation"), std::string::npos);
  c.cam_from_world_R = -Eigen::Matrix3d::Identity();  // det -1: a reflection
  EXPECT_NE(CameraProblem(c).find("not a rotation"), std::string::npos);
}

// Regression (issue 12): every camera at one pose "triangulated" every joint at the camera
// centre without a word; the rig check names it.
TEST(Calibration, RigGeometryWarnings) {
  Camera a;
  a.name = "a";
  a.cam_from_world_t = Eigen::Vector3d(0, 0, 3);
  Camera b = a;
  b.name = "b";
  const std::vector<std::string> one_point = RigGeometryWarnings({a, b});
  ASSERT_EQ(one_point.size(), 1u);
  EXPECT_NE(one_point[0].find("at one point"), std::string::npos);
  Camera c = a;
  c.name = "c";
  c.cam_from_world_t = Eigen::Vector3d(1, 0, 3);
  const std::vector<std::string> dup = RigGeometryWarnings({a, b, c});
  ASSERT_EQ(dup.size(), 1u);
  EXPECT_NE(dup[0].find("'a' and 'b'"), std::string::npos);
  EXPECT_TRUE(RigGeometryWarnings({a, c}).empty());
}
}  // namespace
}  // namespace sbmpd
