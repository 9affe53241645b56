#include "core/io/npy.h"

#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <fstream>

#include "core/io/atomic_file.h"
#include "core/io/error.h"
#include "core/io/test_dirs.h"

namespace sbmpd {
namespace {

TEST(Npy, RoundTripFloat64AndFloat32) {
  MatrixRM m(3, 4);
  for (int i = 0; i < 12; ++i) m.data()[i] = i * 0.25 - 1.0;
  m(1, 2) = std::nan("");
  const auto d = TestDir("npy");
  WriteNpyMatrix(d / "a.npy", m);
  MatrixRM r = ReadNpyMatrix(d / "a.npy");
  ASSERT_EQ(r.rows(), 3);
  ASSERT_EQ(r.cols(), 4);
  for (int i = 0; i < 12; ++i) {
    if (i == 6) EXPECT_TRUE(std::isnan(r.data()[i]));
    else EXPECT_EQ(r.data()[i], m.data()[i]);
  }
  WriteNpyMatrix(d / "b.npy", m, true);
  NpyArray f = ReadNpy(d / "b.npy");
  EXPECT_TRUE(f.was_float32);
  EXPECT_EQ(f.values[3], 0.25 * 3 - 1.0);
}

TEST(Npy, MatrixWriterBlocksInAnyOrderEqualWriteNpy) {
  MatrixRM m(37, 53);
  for (int64_t k = 0; k < m.size(); ++k) m.data()[k] = std::sin(0.37 * static_cast<double>(k)) * 3.0;
  m(5, 7) = std::nan("");
  const auto d = TestDir("npy_writer");
  for (bool f32 : {true, false}) {
    const auto path = d / (f32 ? "w32.npy" : "w64.npy");
    NpyMatrixWriter w(path, m.rows(), m.cols(), f32);
    // Blocks of 10 x 16 from the last to the first, each passed with the full matrix's stride.
    for (int64_t r0 = 30; r0 >= 0; r0 -= 10)
      for (int64_t c0 = 48; c0 >= 0; c0 -= 16) {
        const int64_t rows = std::min<int64_t>(10, m.rows() - r0), cols = std::min<int64_t>(16, m.cols() - c0);
        w.WriteBlock(r0, c0, rows, cols, &m(r0, c0), m.cols());
      }
    EXPECT_THROW(w.WriteBlock(30, 50, 10, 4, m.data(), m.cols()), Error);  // outside the matrix
    w.Close();
    WriteNpyMatrix(d / "dense.npy", m, f32);
    EXPECT_EQ(ReadFile(path), ReadFile(d / "dense.npy"));  // byte-identical to the one-shot writer
    EXPECT_EQ(ReadNpy(path).was_float32, f32);
  }
  EXPECT_THROW(NpyMatrixWriter(d / "no" / "such" / "folder.npy", 2, 2, true), Error);
}

TEST(Npy, HeaderIsAlignedAndParsable) {
  const double v[2] = {1, 2};
  const std::string bytes = EncodeNpy({2}, v, false);
  EXPECT_EQ((bytes.size() - 16) % 64, 0u);
  EXPECT_NE(bytes.find("'shape': (2,)"), std::string::npos);
  const std::string b3 = EncodeNpy({1, 2, 1}, v, false);
  EXPECT_NE(b3.find("'shape': (1, 2, 1)"), std::string::npos);
}

TEST(Npy, RejectsTruncatedAndWrongDtype) {
  const auto d = TestDir("npy");
  const double v[4] = {1, 2, 3, 4};
  std::string bytes = EncodeNpy({2, 2}, v, false);
  WriteFileAtomic(d / "trunc.npy", bytes.substr(0, bytes.size() - 3));
  EXPECT_THROW(ReadNpy(d / "trunc.npy"), Error);
  std::string int_bytes = bytes;
  int_bytes.replace(int_bytes.find("<f8"), 3, "<i8");
  WriteFileAtomic(d / "int.npy", int_bytes);
  try {
    ReadNpy(d / "int.npy");
    FAIL();
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("int.npy: unsupported dtype"), std::string::npos);
  }
  WriteFileAtomic(d / "junk.npy", "hello");
  EXPECT_THROW(ReadNpy(d / "junk.npy"), Error);
}

TEST(AtomicFile, NothingLeftWithoutCommit) {
  const auto d = TestDir("npy") / "atomic";
  std::filesystem::create_directories(d);
  {
    AtomicFile f(d / "out.txt");
    f.stream() << "partial";
  }
  EXPECT_TRUE(std::filesystem::is_empty(d));
  EXPECT_THROW(AtomicFile(d / "missing_dir" / "x.txt"), Error);
}

}  // namespace
}  // namespace sbmpd
