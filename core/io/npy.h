// NumPy .npy files (format version 1.0/2.0/3.0), little-endian float32 or float64, C order:
// the matrix format between stages (docs/formats.md). Readable by numpy.load.
#pragma once

#include <cstdint>
#include <filesystem>
#include <string>
#include <string_view>
#include <vector>

#include <Eigen/Core>

namespace sbmpd {

// Row-major dense matrix of doubles; NaN marks an undefined entry.
using MatrixRM = Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>;

// An n-dimensional array as read from a .npy file, values widened to double.
struct NpyArray {
  std::vector<int64_t> shape;
  std::vector<double> values;  // C order
  bool was_float32 = false;
};

// Reads a .npy file. Throws sbmpd::Error("<path>: <problem>") on anything it cannot read exactly
// (not .npy, big-endian, Fortran order, integer dtype, a negative or overflowing shape, data
// whose size differs from the shape's). The header is parsed without regex (linear time, any
// padding); sizes are checked against the file's real size before allocating, within the
// limits of core/io/limits.h (docs/limits.md).
NpyArray ReadNpy(const std::filesystem::path& path);
// The same from the bytes of a .npy in memory; `source` names it in errors.
NpyArray ParseNpy(std::string_view bytes, const std::string& source);

// "(3, 4)", "(5,)", "()": a shape as numpy prints it.
std::string ShapeString(const std::vector<int64_t>& shape);

// Reads a 2-D .npy file as a matrix (throws unless ndim == 2).
MatrixRM ReadNpyMatrix(const std::filesystem::path& path);

// Writes `values` (C order, product(shape) entries) atomically as float64 or float32.
void WriteNpy(const std::filesystem::path& path, const std::vector<int64_t>& shape,
              const double* values, bool as_float32 = false);
void WriteNpy(const std::filesystem::path& path, const std::vector<int64_t>& shape,
              const float* values);
void WriteNpyMatrix(const std::filesystem::path& path, const MatrixRM& m, bool as_float32 = false);

// A 2-D .npy written in pieces, for matrices too large to hold: the header first, then blocks of
// entries at their place in the file (pwrite; several threads at once), as float32 or float64.
// The file at `path` is created (truncated) at once and sized to the whole matrix; write it to a
// staged path (OutputSet::Stage) and Close() it before committing, so it is renamed into place
// only when complete. Throws sbmpd::Error naming `path` on any write failure.
class NpyMatrixWriter {
 public:
  NpyMatrixWriter(const std::filesystem::path& path, int64_t rows, int64_t cols, bool as_float32);
  ~NpyMatrixWriter();
  NpyMatrixWriter(const NpyMatrixWriter&) = delete;
  NpyMatrixWriter& operator=(const NpyMatrixWriter&) = delete;
  // Entries [row0, row0 + rows) x [col0, col0 + cols) = values[r * stride + c] (thread-safe).
  void WriteBlock(int64_t row0, int64_t col0, int64_t rows, int64_t cols, const double* values, int64_t stride);
  // Flushes and closes; throws on failure. Calling it twice is harmless.
  void Close();

 private:
  std::filesystem::path path_;
  int fd_ = -1;
  int64_t rows_, cols_, data_offset_;
  bool float32_;
};

// The bytes of a .npy file (header + data), for in-memory use and tests.
std::string EncodeNpy(const std::vector<int64_t>& shape, const double* values, bool as_float32);

}  // namespace sbmpd
