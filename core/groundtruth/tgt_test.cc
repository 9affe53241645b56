#include "core/groundtruth/tgt.h"

#include <cmath>
#include <filesystem>
#include <random>

#include <gtest/gtest.h>
#include <unistd.h>

#include "core/io/error.h"
#include "core/io/npy.h"
#include "core/similarity/temporal_filter.h"

namespace sbmpd {
namespace {

// A deforming "body": V random points on a 1.7 m column whose limbs swing with the frame.
VertexSequence SwingingBody(int64_t frames, int64_t vertices, uint32_t seed) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<float> u(-0.2f, 0.2f), h(0.f, 1.7f);
  std::vector<float> base(vertices * 3), phase(vertices);
  for (int64_t i = 0; i < vertices; ++i) {
    base[3 * i] = u(rng);
    base[3 * i + 1] = u(rng);
    base[3 * i + 2] = h(rng);
    phase[i] = u(rng) * 10;
  }
  VertexSequence v;
  v.frames = frames;
  v.vertices = vertices;
  v.xyz.resize(frames * vertices * 3);
  for (int64_t f = 0; f < frames; ++f) {
    for (int64_t i = 0; i < vertices; ++i) {
      const float swing = 0.15f * std::sin(0.3f * f + phase[i]) * (base[3 * i + 2] / 1.7f);
      float* p = v.frame(f) + 3 * i;
      p[0] = base[3 * i] + swing + 0.01f * f;  // walks along x
      p[1] = base[3 * i + 1];
      p[2] = base[3 * i + 2] + 0.05f * std::cos(0.3f * f);
    }
  }
  return v;
}

// Turns every frame about the up axis by `yaw` about (px, py) and shifts it on the floor.
VertexSequence TurnAndShift(const VertexSequence& v, double yaw, double tx, double ty) {
  VertexSequence out = v;
  const double c = std::cos(yaw), s = std::sin(yaw);
  for (int64_t i = 0; i < v.frames * v.vertices; ++i) {
    const double x = v.xyz[3 * i], y = v.xyz[3 * i + 1];
    out.xyz[3 * i] = static_cast<float>(c * x - s * y + tx);
    out.xyz[3 * i + 1] = static_cast<float>(s * x + c * y + ty);
  }
  return out;
}

TEST(TgtDistance, ClipAgainstItselfTurnedAboutUpAxisIsZero) {
  const VertexSequence a = SwingingBody(6, 500, 1);
  for (double yaw : {0.3, 2.0, -2.9, 3.1}) {
    const VertexSequence b = TurnAndShift(a, yaw, 1.3, -0.7);
    for (int64_t f = 0; f < a.frames; ++f) {
      EXPECT_NEAR(VertexFrameDistance(a.frame(f), b.frame(f), a.vertices), 0.0, 1e-6) << "yaw " << yaw;
      EXPECT_NEAR(VertexFrameDistance(b.frame(f), a.frame(f), a.vertices), 0.0, 1e-6) << "yaw " << yaw;
    }
    // Concatenated: the cross block of the fast matrix is zero on its diagonal.
    const VertexSequence both = Concatenate({a, b}, {"a", "b"});
    const MatrixRM C = VertexDistanceMatrix(both, 2);
    for (int64_t f = 0; f < a.frames; ++f) EXPECT_NEAR(C(f, a.frames + f), 0.0, 2e-5);
    EXPECT_GT(C(0, a.frames + 3), 0.01);  // different frames still differ
  }
}

TEST(TgtDistance, ClosedFormMinimisesOverYawByBruteForce) {
  // The closed form minimises squared distances; the mean unsquared distance at theta should be
  // within a hair of the brute-force minimum over theta (and never far above it).
  const VertexSequence v = SwingingBody(20, 300, 2);
  const VertexSequence turned = TurnAndShift(v, 0.8, 0, 0);
  const float* a = v.frame(2);
  const float* b = turned.frame(11);
  const double closed = VertexFrameDistance(a, b, v.vertices);
  double best = 1e9;
  for (int k = 0; k < 3600; ++k) {
    const double th = -M_PI + k * (2 * M_PI / 3600);
    double ca[2] = {0, 0}, cb[2] = {0, 0};
    for (int64_t i = 0; i < v.vertices; ++i) {
      ca[0] += a[3 * i] / v.vertices;
      ca[1] += a[3 * i + 1] / v.vertices;
      cb[0] += b[3 * i] / v.vertices;
      cb[1] += b[3 * i + 1] / v.vertices;
    }
    double sum = 0;
    for (int64_t i = 0; i < v.vertices; ++i) {
      const double x = b[3 * i] - cb[0], y = b[3 * i + 1] - cb[1];
      const double dx = a[3 * i] - (std::cos(th) * x - std::sin(th) * y + ca[0]);
      const double dy = a[3 * i + 1] - (std::sin(th) * x + std::cos(th) * y + ca[1]);
      const double dz = a[3 * i + 2] - b[3 * i + 2];
      sum += std::sqrt(dx * dx + dy * dy + dz * dz);
    }
    best = std::min(best, sum / v.vertices);
  }
  EXPECT_GE(closed, best - 1e-4);
  EXPECT_LE(closed, best * 1.05 + 1e-6);
}

TEST(TgtDistance, FastMatrixMatchesReference) {
  // 37 vertices: not a multiple of the SIMD width, so the zero padding is exercised.
  for (int64_t vertices : {37, 1000}) {
    const VertexSequence v = TurnAndShift(SwingingBody(23, vertices, 3), 0.4, 2.0, 1.0);
    const MatrixRM fast = VertexDistanceMatrix(v, 2);
    const MatrixRM ref = VertexDistanceMatrixReference(v);
    ASSERT_EQ(fast.rows(), 23);
    for (int64_t r = 0; r < 23; ++r) {
      EXPECT_EQ(fast(r, r), 0.0);
      for (int64_t s = 0; s < 23; ++s) {
        EXPECT_NEAR(fast(r, s), ref(r, s), 1e-5 + 1e-5 * ref(r, s)) << r << "," << s;
        EXPECT_EQ(fast(r, s), fast(s, r));
      }
    }
    EXPECT_GT(ref.maxCoeff(), 0.05);
    // Thread count never changes the numbers.
    EXPECT_EQ(VertexDistanceMatrix(v, 1), fast);
    // The portable kernel agrees with the reference too.
    const MatrixRM portable = VertexDistanceMatrix(v, 2, nullptr, TgtKernel::kPortable);
    EXPECT_LT((portable - ref).cwiseAbs().maxCoeff(), 1e-5 + 1e-5 * ref.maxCoeff());
  }
}

TEST(TgtFilter, MatchesDetectorFilterPerBlockAndNeverCrossesClips) {
  const VertexSequence a = SwingingBody(15, 200, 4), b = SwingingBody(11, 200, 5);
  const VertexSequence both = Concatenate({a, b}, {"a", "b"});
  const TemporalGroundTruth t = ComputeTgt(both, {15, 11}, 2, 2);
  const MatrixRM C = VertexDistanceMatrix(both, 2);
  // Block a x b equals the detector's filter of C's a x b block alone.
  const MatrixRM ab = TemporalFilter(MatrixRM(C.block(0, 15, 15, 11)), 2);
  for (int64_t i = 0; i < 15; ++i)
    for (int64_t j = 0; j < 11; ++j) EXPECT_DOUBLE_EQ(t.metres(i, 15 + j), ab(i, j));
  const MatrixRM aa = TemporalFilter(MatrixRM(C.block(0, 0, 15, 15)), 2);
  EXPECT_DOUBLE_EQ(t.metres(14, 3), aa(14, 3));
  // Filtering the whole concatenated matrix would mix clips at the boundary: it differs there.
  const MatrixRM whole = TemporalFilter(C, 2);
  EXPECT_NE(whole(14, 14 + 1 + 2), t.metres(14, 14 + 1 + 2));
  // Normalisation is the detector's.
  double mx = 0;
  const MatrixRM n = NormalizeByMax(t.metres, &mx);
  EXPECT_DOUBLE_EQ(mx, t.max_metres);
  EXPECT_EQ(n, t.normalized);
  EXPECT_DOUBLE_EQ(t.normalized.maxCoeff(), 1.0);
  // Symmetric.
  EXPECT_LT((t.metres - t.metres.transpose()).cwiseAbs().maxCoeff(), 1e-12);
}

TEST(TgtVertices, ReadsNpyAndRejectsBadShapes) {
  const auto dir = std::filesystem::temp_directory_path() / ("sbmpd_tgt_" + std::to_string(::getpid()));
  std::filesystem::create_directories(dir);
  const VertexSequence v = SwingingBody(4, 10, 6);
  WriteVerticesNpy(dir / "v.npy", v);
  const VertexSequence back = ReadVerticesNpy(dir / "v.npy");
  EXPECT_EQ(back.frames, 4);
  EXPECT_EQ(back.vertices, 10);
  EXPECT_EQ(back.xyz, v.xyz);
  const std::vector<double> flat(12, 1.0);
  WriteNpy(dir / "2d.npy", {4, 3}, flat.data());
  EXPECT_THROW(ReadVerticesNpy(dir / "2d.npy"), Error);
  std::vector<double> bad(12, 1.0);
  bad[7] = std::nan("");
  WriteNpy(dir / "nan.npy", {2, 2, 3}, bad.data());
  try {
    ReadVerticesNpy(dir / "nan.npy");
    ADD_FAILURE() << "no throw";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("nan.npy"), std::string::npos);
  }
  EXPECT_THROW(Concatenate({v, SwingingBody(2, 11, 1)}, {"a", "b"}), Error);
  std::filesystem::remove_all(dir);
}

}  // namespace
}  // namespace sbmpd
