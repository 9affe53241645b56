#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <random>
#include <string>
#include <vector>

#include "core/io/atomic_file.h"
#include "core/io/error.h"
#include "core/io/npy.h"
#include "core/skeleton/skeleton.h"
#include "core/io/test_dirs.h"

namespace sbmpd {
namespace {

std::string Header() {
  std::string h = "frame";
  for (const auto& n : Body25JointNames()) h += "," + n + "_x," + n + "_y," + n + "_z";
  return h;
}

TEST(SkeletonCsv, RoundTripWithMissingAndExtras) {
  SkeletonSequence s;
  for (int f = 0; f < 3; ++f) {
    Pose p;
    for (int j = 0; j < kNumJoints; ++j) p[j] = Eigen::Vector3d(0.1 * j + f, -0.25 * j, 1.0 + 0.01 * j);
    if (f == 1) p[4] = Eigen::Vector3d::Constant(std::nan(""));
    s.poses.push_back(p);
    s.frame_numbers.push_back(10 + f);
  }
  s.extras.push_back({"views", {3, 4, std::nan("")}});
  const auto path = TestDir("csv") / "s.csv";
  WriteSkeletonCsv(path, s);
  const std::string text = ReadFile(path);
  EXPECT_EQ(text.substr(0, Header().size()), Header());
  SkeletonSequence r = ReadSkeletonCsv(path);
  ASSERT_EQ(r.size(), 3u);
  EXPECT_EQ(r.frame_numbers[2], 12);
  EXPECT_FALSE(JointPresent(r.poses[1], 4));
  EXPECT_TRUE(JointPresent(r.poses[0], 4));
  EXPECT_NEAR(r.poses[2][24].x(), 0.1 * 24 + 2, 1e-9);
  ASSERT_EQ(r.extras.size(), 1u);
  EXPECT_EQ(r.extras[0].values[1], 4);
  EXPECT_TRUE(std::isnan(r.extras[0].values[2]));
}

TEST(SkeletonCsv, MalformedInputsNameTheFileAndLine) {
  const auto d = TestDir("csv");
  auto expect_error = [&](const std::string& name, const std::string& content, const std::string& needle) {
    WriteFileAtomic(d / name, content);
    try {
      ReadSkeletonCsv(d / name);
      ADD_FAILURE() << name << " parsed";
    } catch (const Error& e) {
      const std::string msg = e.what();
      EXPECT_NE(msg.find(name), std::string::npos) << msg;
      EXPECT_NE(msg.find(needle), std::string::npos) << msg;
    }
  };
  std::string row = "0";
  for (int i = 0; i < 75; ++i) row += ",1.5";
  expect_error("empty.csv", "", "empty file");
  expect_error("badheader.csv", "frame,a,b\n", "header");
  expect_error("short.csv", Header() + "\n0,1,2\n", "line 2");
  std::string nan_row = row;
  nan_row.replace(nan_row.find("1.5"), 3, "nan");
  expect_error("nan.csv", Header() + "\n" + nan_row + "\n", "not a finite number");
  expect_error("headeronly.csv", Header() + "\n", "no frames");
  std::string partial = "0,,1.5,1.5";
  for (int i = 3; i < 75; ++i) partial += ",1.5";
  expect_error("partial.csv", Header() + "\n" + partial + "\n", "only some of x, y, z");
  // Issue 25: a coordinate of 1e300 passed and made every distance of the take undefined.
  for (const char* huge : {"1e300", "-1.0001e4"}) {
    std::string far = row;
    far.replace(far.find("1.5"), 3, huge);
    expect_error("far.csv", Header() + "\n" + far + "\n", "beyond 1e4 m");
  }
  std::string edge = row;
  edge.replace(edge.find("1.5"), 3, "-1e4");
  WriteFileAtomic(d / "edge.csv", Header() + "\n" + edge + "\n");
  EXPECT_EQ(ReadSkeletonCsv(d / "edge.csv").poses[0][0].x(), -1e4);
}

// A file of many megabytes is parsed in chunks in parallel: the frames come out in file order,
// blank lines count in the line numbers, and of two bad lines the first is the one reported.
TEST(SkeletonCsv, ALargeFileParsesInOrderAndNamesItsFirstBadLine) {
  const auto d = TestDir("csv");
  std::string text = Header() + "\n";
  const int rows = 30000;  // ~20 MB: several chunks
  std::vector<int> blank_after{7, 12345, 20000};
  for (int f = 0; f < rows; ++f) {
    text += std::to_string(f * 3);
    // Coordinates within the physical bound (1e4 m): the row number modulo 5000.
    for (int c = 0; c < 75; ++c) text += "," + std::to_string(f % 5000) + "." + std::to_string(c % 10) + "25";
    text += "\n";
    for (int b : blank_after)
      if (f == b) text += "\n";
  }
  WriteFileAtomic(d / "large.csv", text);
  const SkeletonSequence s = ReadSkeletonCsv(d / "large.csv");
  ASSERT_EQ(s.size(), static_cast<size_t>(rows));
  for (int f = 0; f < rows; f += 997) {
    EXPECT_EQ(s.frame_numbers[static_cast<size_t>(f)], 3LL * f);
    EXPECT_EQ(s.poses[static_cast<size_t>(f)][24].z(), std::stod(std::to_string(f % 5000) + ".425"));
  }
  EXPECT_EQ(s.frame_numbers.back(), 3LL * (rows - 1));
  // Rows 25000 and 29000 (0-based) broken: lines 25000 + 2 + 3 blank lines, and later.
  auto line_of = [&](int row) {
    size_t at = 0;
    for (int k = 0; k < row + 1; ++k) at = text.find('\n', at) + 1;  // past the header and `row` rows
    for (int b : blank_after)
      if (b < row) at = text.find('\n', at) + 1;
    return at;
  };
  std::string bad = text;
  for (int row : {29000, 25000}) {
    const size_t at = line_of(row);
    bad.replace(at, bad.find(',', at) - at, "x");
  }
  WriteFileAtomic(d / "large_bad.csv", bad);
  try {
    ReadSkeletonCsv(d / "large_bad.csv");
    ADD_FAILURE() << "large_bad.csv parsed";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("line 25005, column"), std::string::npos) << e.what();
  }
}

// Issue 24: the CSV is read a window at a time (a shoot day's CSV was refused at 256 MiB). Any
// window gives the whole-text parse's result and its first error, with the same line number.
TEST(SkeletonCsv, AStreamedReadInAnyWindowEqualsTheWholeTextsParse) {
  const auto d = TestDir("csv_windows");
  std::string text = Header() + ",views\n";
  for (int f = 0; f < 400; ++f) {
    text += std::to_string(f);
    for (int c = 0; c < 75; ++c) text += (f % 7 == 3 && c < 3) ? "," : "," + std::to_string(0.001 * (f + c));
    text += "," + std::to_string(f % 4) + (f % 50 == 0 ? "\r\n\n" : "\n");
  }
  text.pop_back();  // a last line without its newline
  WriteFileAtomic(d / "w.csv", text);
  const SkeletonSequence whole = ParseSkeletonCsv(text, "w.csv");
  for (size_t window : {size_t{1}, size_t{7}, size_t{999}, size_t{4096}, size_t{65536}, kSkeletonReadWindowBytes}) {
    const SkeletonSequence got = ReadSkeletonCsv(d / "w.csv", window);
    ASSERT_EQ(got.size(), whole.size()) << window;
    EXPECT_EQ(got.frame_numbers, whole.frame_numbers) << window;
    for (size_t f = 0; f < got.size(); ++f)
      for (int j = 0; j < kNumJoints; ++j)
        EXPECT_TRUE(got.poses[f][j].isApprox(whole.poses[f][j]) || (std::isnan(got.poses[f][j].x()) && std::isnan(whole.poses[f][j].x())))
            << window << " " << f;
    ASSERT_EQ(got.extras.size(), 1u);
    EXPECT_EQ(got.extras[0].values, whole.extras[0].values);
  }
  std::string bad = text;
  bad.insert(bad.find("\n317,") + 1, "oops\n");
  WriteFileAtomic(d / "bad.csv", bad);
  std::string want;
  try {
    ParseSkeletonCsv(bad, (d / "bad.csv").string());
  } catch (const Error& e) {
    want = e.what();
  }
  ASSERT_NE(want.find("cells"), std::string::npos) << want;
  for (size_t window : {size_t{5}, size_t{3000}, kSkeletonReadWindowBytes}) {
    try {
      ReadSkeletonCsv(d / "bad.csv", window);
      ADD_FAILURE() << window;
    } catch (const Error& e) {
      EXPECT_EQ(std::string(e.what()), want) << window;
    }
  }
  // A line longer than the bound (no newline in sight) is an error, not an ever-growing buffer.
  WriteFileAtomic(d / "long.csv", Header() + "\n" + std::string(size_t{3} << 20, '1'));
  try {
    ReadSkeletonCsv(d / "long.csv", 1 << 16);
    ADD_FAILURE();
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("line 2: longer than 1"), std::string::npos) << e.what();
  }
}

// Issue 24: the skeleton array (.npy float32, frames x 25 x 3) is read wherever a CSV is.
TEST(SkeletonArray, RoundTripAndTheCsvReadersChecks) {
  const auto d = TestDir("skeleton_npy");
  SkeletonSequence s;
  for (int f = 0; f < 5; ++f) {
    Pose p;
    for (int j = 0; j < kNumJoints; ++j) p[j] = Eigen::Vector3d(0.5 * j - f, 0.25 * f, 1.0 + 0.125 * j);
    if (f == 2) p[7] = Eigen::Vector3d::Constant(std::nan(""));
    s.poses.push_back(p);
    s.frame_numbers.push_back(f);
  }
  WriteSkeleton(d / "s.npy", s);
  const NpyArray raw = ReadNpy(d / "s.npy");
  EXPECT_TRUE(raw.was_float32);
  EXPECT_EQ(raw.shape, (std::vector<int64_t>{5, 25, 3}));
  const SkeletonSequence r = ReadSkeleton(d / "s.npy");
  ASSERT_EQ(r.size(), 5u);
  EXPECT_EQ(r.frame_numbers, s.frame_numbers);
  for (int f = 0; f < 5; ++f)
    for (int j = 0; j < kNumJoints; ++j) {
      if (f == 2 && j == 7) {
        EXPECT_TRUE(std::isnan(r.poses[2][7].x()) && std::isnan(r.poses[2][7].z()));
        continue;
      }
      EXPECT_EQ(r.poses[f][j], s.poses[f][j]);  // these values are exact in float32
    }
  auto error_of = [&](const std::vector<int64_t>& shape, std::vector<double> values) {
    WriteNpy(d / "bad.npy", shape, values.data());
    try {
      ReadSkeleton(d / "bad.npy");
    } catch (const Error& e) {
      return std::string(e.what());
    }
    return std::string();
  };
  std::vector<double> ok(2 * 75, 1.0);
  EXPECT_NE(error_of({2, 75}, ok).find("shape (2, 75), expected (frames, 25, 3)"), std::string::npos);
  EXPECT_NE(error_of({0, 25, 3}, {}).find("no frames"), std::string::npos);
  std::vector<double> partial = ok;
  partial[75 + 3 * 2 + 1] = std::nan("");  // frame 1, joint 2 (RShoulder), its y
  EXPECT_NE(error_of({2, 25, 3}, partial).find("frame 1, joint RShoulder has only some of x, y, z"), std::string::npos);
  std::vector<double> far = ok;
  far[3] = 2e4;
  EXPECT_NE(error_of({2, 25, 3}, far).find("frame 0, joint Neck: a coordinate beyond 1e4 m"), std::string::npos);
  std::vector<double> inf = ok;
  inf[0] = INFINITY;
  EXPECT_NE(error_of({2, 25, 3}, inf).find("not a finite number"), std::string::npos);
  EXPECT_EQ(error_of({2, 25, 3}, ok), "");
}

// The reader's numbers are strtod's, whatever the spelling: the fast path (std::from_chars) and
// the strtod fallback agree on every cell, and a cell either reads or fails as strtod decides.
TEST(SkeletonCsv, NumbersAreStrtodsInEverySpelling) {
  std::mt19937_64 rng(11);
  std::uniform_real_distribution<double> u(-5.0, 5.0);
  const char* fixed[] = {"+1.5", " 2.25 ", "\t-0.75\t", "0x1p-2", "1e-320", "-0", ".5", "5.", "1E+2", "1.5\r",
                         "0.1000000000000000055511151231257827", "2.4703282292062328e-324", "007", "1\r.25"};
  std::vector<std::string> spellings;
  for (const char* f : fixed) spellings.push_back(f);
  char buf[64];
  while (spellings.size() < 75 * 40) {
    const double v = u(rng);
    const int style = static_cast<int>(spellings.size() % 4);
    if (style == 0) std::snprintf(buf, sizeof buf, "%.17g", v);
    else if (style == 1) std::snprintf(buf, sizeof buf, "%.10g", v);
    else if (style == 2) std::snprintf(buf, sizeof buf, "%.3e", v);
    else std::snprintf(buf, sizeof buf, "%a", v);
    spellings.push_back(buf);
  }
  std::string text = Header() + "\n";
  for (size_t r = 0; r < spellings.size() / 75; ++r) {
    text += std::to_string(r);
    for (size_t c = 0; c < 75; ++c) text += "," + spellings[r * 75 + c];
    text += "\r\n";
  }
  const SkeletonSequence seq = ParseSkeletonCsv(text, "spellings.csv");
  ASSERT_EQ(seq.size(), spellings.size() / 75);
  for (size_t k = 0; k < seq.size() * 75; ++k) {
    std::string clean;
    for (char c : spellings[k]) if (c != '\r') clean += c;
    const double want = std::strtod(clean.c_str(), nullptr);
    const double got = seq.poses[k / 75][(k % 75) / 3][static_cast<int>(k % 3)];
    EXPECT_EQ(std::memcmp(&got, &want, sizeof got), 0) << "cell '" << spellings[k] << "': " << got << " vs " << want;
  }
  // What strtod does not read whole is an error, as it was.
  for (const char* bad : {"1.5x", "1e400", "inf", "0x", "1,5"}) {
    std::string row = "0";
    for (int i = 0; i < 75; ++i) row += i == 7 ? std::string(",") + bad : ",1.5";
    EXPECT_THROW(ParseSkeletonCsv(Header() + "\n" + row + "\n", "bad.csv"), Error) << bad;
  }
}

// Regression (issue 12): /dev/zero (an endless stream) as a skeleton CSV read forever.
TEST(SkeletonCsv, EndlessStreamIsAnError) {
  try {
    ReadSkeletonCsv("/dev/zero");
    FAIL();
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("/dev/zero"), std::string::npos) << e.what();
  }
}

// Regression (issue 12): raw cell bytes (newlines, escapes, megabytes) were echoed into errors;
// frame numbers beyond 2^53 went through llround unchecked.
TEST(SkeletonCsv, ErrorsArePrintableAndBounded) {
  const auto d = TestDir("csv_hostile");
  std::string row = "0";
  for (int i = 0; i < 75; ++i) row += ",1";
  auto error_of = [&](const std::string& text) {
    WriteFileAtomic(d / "bad.csv", text);
    try {
      ReadSkeletonCsv(d / "bad.csv");
    } catch (const Error& e) {
      return std::string(e.what());
    }
    return std::string();
  };
  std::string bad = row;
  bad.replace(bad.size() - 1, 1, std::string(100000, 'z') + "\x1b");
  std::string msg = error_of(Header() + "\n" + bad + "\n");
  EXPECT_NE(msg.find("not a finite number"), std::string::npos);
  EXPECT_LT(msg.size(), 300u) << msg.size();
  EXPECT_EQ(msg.find('\x1b'), std::string::npos);
  msg = error_of(Header() + "\n1e300" + row.substr(1) + "\n");
  EXPECT_NE(msg.find("frame number '1e300' is out of range"), std::string::npos) << msg;
  msg = error_of(Header() + "\n" + std::string(1000000, ',') + "\n");
  EXPECT_NE(msg.find("1000001 cells, header has 76"), std::string::npos) << msg;
  msg = error_of(Header() + std::string(2000, ',') + "\n");
  EXPECT_NE(msg.find("more than the 75 joint columns"), std::string::npos) << msg;
}
}  // namespace
}  // namespace sbmpd
