#include "core/io/npy.h"

#include <fcntl.h>
#include <unistd.h>

#include <cerrno>
#include <cstring>

#include <cstring>
#include <algorithm>
#include <optional>

#include "core/io/atomic_file.h"
#include "core/io/checked_math.h"
#include "core/io/input_file.h"
#include "core/io/limits.h"
#include "core/io/error.h"

namespace sbmpd {
namespace {

std::string Header(const std::vector<int64_t>& shape, const char* descr) {
  std::string shape_str = "(";
  for (size_t i = 0; i < shape.size(); ++i) {
    shape_str += std::to_string(shape[i]);
    if (shape.size() == 1 || i + 1 < shape.size()) shape_str += ",";
    if (i + 1 < shape.size()) shape_str += " ";
  }
  shape_str += ")";
  std::string dict = std::string("{'descr': '") + descr + "', 'fortran_order': False, 'shape': " +
                     shape_str + ", }";
  // Magic (6) + version (2) + header length (2) + dict + padding + '\n', a multiple of 64.
  size_t total = 10 + dict.size() + 1;
  size_t pad = (64 - total % 64) % 64;
  dict.append(pad, ' ');
  dict += '\n';
  std::string out = "\x93NUMPY";
  out += '\x01';
  out += '\x00';
  const uint16_t len = static_cast<uint16_t>(dict.size());
  out += static_cast<char>(len & 0xff);
  out += static_cast<char>(len >> 8);
  return out + dict;
}

int64_t Product(const std::vector<int64_t>& shape) {
  int64_t n = 1;
  for (int64_t s : shape) n *= s;
  return n;
}

}  // namespace

std::string EncodeNpy(const std::vector<int64_t>& shape, const double* values, bool as_float32) {
  const int64_t n = Product(shape);
  std::string out = Header(shape, as_float32 ? "<f4" : "<f8");
  if (as_float32) {
    std::vector<float> f(values, values + n);
    out.append(reinterpret_cast<const char*>(f.data()), f.size() * sizeof(float));
  } else {
    out.append(reinterpret_cast<const char*>(values), static_cast<size_t>(n) * sizeof(double));
  }
  return out;
}

void WriteNpy(const std::filesystem::path& path, const std::vector<int64_t>& shape,
              const double* values, bool as_float32) {
  WriteFileAtomic(path, EncodeNpy(shape, values, as_float32));
}

void WriteNpy(const std::filesystem::path& path, const std::vector<int64_t>& shape,
              const float* values) {
  std::string out = Header(shape, "<f4");
  out.append(reinterpret_cast<const char*>(values), static_cast<size_t>(Product(shape)) * sizeof(float));
  WriteFileAtomic(path, out);
}

void WriteNpyMatrix(const std::filesystem::path& path, const MatrixRM& m, bool as_float32) {
  WriteNpy(path, {m.rows(), m.cols()}, m.data(), as_float32);
}

NpyMatrixWriter::NpyMatrixWriter(const std::filesystem::path& path, int64_t rows, int64_t cols, bool as_float32)
    : path_(path), rows_(rows), cols_(cols), float32_(as_float32) {
  const std::string header = Header({rows, cols}, as_float32 ? "<f4" : "<f8");
  data_offset_ = static_cast<int64_t>(header.size());
  fd_ = ::open(path.c_str(), O_WRONLY | O_CREAT | O_TRUNC | O_CLOEXEC, 0644);
  if (fd_ < 0) throw Error(path.string(), std::string("cannot write: ") + std::strerror(errno));
  const int64_t bytes = data_offset_ + rows * cols * (as_float32 ? 4 : 8);
  if (::ftruncate(fd_, static_cast<off_t>(bytes)) != 0 ||
      ::pwrite(fd_, header.data(), header.size(), 0) != static_cast<ssize_t>(header.size())) {
    const std::string why = std::strerror(errno);
    ::close(fd_);
    fd_ = -1;
    throw Error(path.string(), "cannot write " + std::to_string(bytes) + " bytes: " + why);
  }
}

NpyMatrixWriter::~NpyMatrixWriter() {
  if (fd_ >= 0) ::close(fd_);
}

void NpyMatrixWriter::WriteBlock(int64_t row0, int64_t col0, int64_t rows, int64_t cols, const double* values,
                                 int64_t stride) {
  if (fd_ < 0) throw Error(path_.string(), "written after it was closed");
  if (row0 < 0 || col0 < 0 || rows < 0 || cols < 0 || row0 + rows > rows_ || col0 + cols > cols_)
    throw Error(path_.string(), "a block outside the matrix");
  const size_t item = float32_ ? 4 : 8;
  std::vector<char> buffer(static_cast<size_t>(cols) * item);
  for (int64_t r = 0; r < rows; ++r) {
    const double* in = values + r * stride;
    if (float32_) {
      for (int64_t c = 0; c < cols; ++c) {
        const float f = static_cast<float>(in[c]);
        std::memcpy(buffer.data() + c * 4, &f, 4);
      }
    } else {
      std::memcpy(buffer.data(), in, buffer.size());
    }
    const off_t at = static_cast<off_t>(data_offset_ + ((row0 + r) * cols_ + col0) * static_cast<int64_t>(item));
    size_t done = 0;
    while (done < buffer.size()) {
      const ssize_t n = ::pwrite(fd_, buffer.data() + done, buffer.size() - done, at + static_cast<off_t>(done));
      if (n < 0 && errno == EINTR) continue;
      if (n <= 0) throw Error(path_.string(), std::string("write failed: ") + std::strerror(errno));
      done += static_cast<size_t>(n);
    }
  }
}

void NpyMatrixWriter::Close() {
  if (fd_ < 0) return;
  const int fd = fd_;
  fd_ = -1;
  if (::close(fd) != 0) throw Error(path_.string(), std::string("write failed: ") + std::strerror(errno));
}

namespace {

// The bytes of a .npy, from a file or from memory: Read(dst, n) returns how many it gave;
// Remaining() is the exact number left, or -1 when unknown (a stream).
class MemorySource {
 public:
  explicit MemorySource(std::string_view bytes) : bytes_(bytes) {}
  size_t Read(char* dst, size_t n) {
    n = std::min(n, bytes_.size() - pos_);
    if (n > 0) std::memcpy(dst, bytes_.data() + pos_, n);  // dst may be null when n is 0
    pos_ += n;
    return n;
  }
  int64_t Remaining() const { return static_cast<int64_t>(bytes_.size() - pos_); }

 private:
  std::string_view bytes_;
  size_t pos_ = 0;
};

class FileSource {
 public:
  explicit FileSource(InputFile& file) : file_(file) {}
  size_t Read(char* dst, size_t n) {
    const size_t got = file_.Read(dst, n);
    pos_ += static_cast<int64_t>(got);
    return got;
  }
  int64_t Remaining() const { return file_.regular() ? file_.size() - pos_ : -1; }

 private:
  InputFile& file_;
  int64_t pos_ = 0;
};

// A tiny reader of the header's Python dict literal: {'descr': '<f8', 'fortran_order': False,
// 'shape': (3, 4), } (numpy's format, keys in any order). No regex: linear in the header's length.
class HeaderParser {
 public:
  HeaderParser(std::string_view text, const std::string& source) : t_(text), src_(source) {}

  void Skip() {
    while (p_ < t_.size() && (t_[p_] == ' ' || t_[p_] == '\t' || t_[p_] == '\n' || t_[p_] == '\r')) ++p_;
  }
  bool Eat(char c) {
    Skip();
    if (p_ < t_.size() && t_[p_] == c) {
      ++p_;
      return true;
    }
    return false;
  }
  void Expect(char c, const char* what) {
    if (!Eat(c)) Fail(std::string("expected ") + what);
  }
  [[noreturn]] void Fail(const std::string& problem) const {
    throw Error(src_, "npy header: " + problem + " at byte " + std::to_string(p_) + " of " +
                          Quoted(t_, 120));
  }
  std::string String() {
    Skip();
    if (p_ >= t_.size() || (t_[p_] != '\'' && t_[p_] != '"')) Fail("expected a quoted string");
    const char q = t_[p_++];
    const size_t end = t_.find(q, p_);
    if (end == std::string_view::npos) Fail("unterminated string");
    std::string out(t_.substr(p_, end - p_));
    p_ = end + 1;
    return out;
  }
  bool Bool() {
    Skip();
    if (t_.substr(p_, 4) == "True") {
      p_ += 4;
      return true;
    }
    if (t_.substr(p_, 5) == "False") {
      p_ += 5;
      return false;
    }
    Fail("expected True or False");
  }
  std::vector<int64_t> Shape() {
    Expect('(', "'(' opening the shape");
    std::vector<int64_t> shape;
    while (!Eat(')')) {
      Skip();
      if (p_ < t_.size() && t_[p_] == '-') Fail("negative dimension in the shape");
      const size_t b = p_;
      int64_t v = 0;
      while (p_ < t_.size() && t_[p_] >= '0' && t_[p_] <= '9') {
        const auto mul = CheckedMul(v, 10);
        const auto add = mul ? CheckedAdd(*mul, t_[p_] - '0') : std::nullopt;
        if (!add) Fail("dimension too large");
        v = *add;
        ++p_;
      }
      if (p_ == b) Fail("expected a dimension (a non-negative integer)");
      if (static_cast<int>(shape.size()) >= kMaxNpyDimensions)
        Fail("more than " + std::to_string(kMaxNpyDimensions) + " dimensions");
      shape.push_back(v);
      if (Eat(')')) break;
      Expect(',', "',' or ')' in the shape");
    }
    return shape;
  }
  bool AtEnd() {
    Skip();
    return p_ == t_.size();
  }

 private:
  std::string_view t_;
  const std::string& src_;
  size_t p_ = 0;
};

struct NpyLayout {
  size_t item = 8;
  bool float32 = false;
  std::vector<int64_t> shape;
  int64_t count = 1;
};

NpyLayout ParseHeaderDict(std::string_view header, const std::string& p) {
  HeaderParser h(header, p);
  NpyLayout out;
  bool have_descr = false, have_order = false, have_shape = false, fortran = false;
  std::string descr;
  h.Expect('{', "'{'");
  while (!h.Eat('}')) {
    const std::string key = h.String();
    h.Expect(':', "':' after a key");
    if (key == "descr" && !have_descr) {
      descr = h.String();
      have_descr = true;
    } else if (key == "fortran_order" && !have_order) {
      fortran = h.Bool();
      have_order = true;
    } else if (key == "shape" && !have_shape) {
      out.shape = h.Shape();
      have_shape = true;
    } else {
      h.Fail("unexpected or repeated key " + Quoted(key, 40));
    }
    if (h.Eat('}')) break;
    h.Expect(',', "',' or '}' after a value");
  }
  if (!h.AtEnd()) h.Fail("text after the closing '}'");
  if (!have_descr) throw Error(p, "npy header has no descr");
  if (!have_shape) throw Error(p, "npy header has no shape");
  if (descr == "<f8" || descr == "=f8") {
    out.item = 8;
  } else if (descr == "<f4" || descr == "=f4") {
    out.item = 4;
    out.float32 = true;
  } else {
    throw Error(p, "unsupported dtype " + Quoted(descr, 40) + " (need little-endian float32 or float64)");
  }
  if (fortran) throw Error(p, "Fortran-order arrays are not supported (save with C order)");
  for (int64_t d : out.shape) {
    const auto n = CheckedMul(out.count, d);
    if (!n) throw Error(p, "shape " + ShapeString(out.shape) + " has too many elements");
    out.count = *n;
  }
  return out;
}

template <typename Source>
NpyArray DecodeNpy(Source& in, const std::string& p) {
  char pre[12];
  if (in.Read(pre, 10) != 10 || std::memcmp(pre, "\x93NUMPY", 6) != 0) throw Error(p, "not a .npy file");
  const int major = static_cast<unsigned char>(pre[6]);
  uint64_t header_len = 0;
  if (major == 1) {
    header_len = static_cast<unsigned char>(pre[8]) | (static_cast<unsigned char>(pre[9]) << 8);
  } else if (major == 2 || major == 3) {
    if (in.Read(pre + 10, 2) != 2) throw Error(p, "truncated .npy header");
    for (int i = 0; i < 4; ++i) header_len |= static_cast<uint64_t>(static_cast<unsigned char>(pre[8 + i])) << (8 * i);
  } else {
    throw Error(p, "unsupported .npy version " + std::to_string(major));
  }
  if (header_len > static_cast<uint64_t>(kMaxNpyHeaderBytes))
    throw Error(p, "npy header of " + ByteSize(static_cast<int64_t>(header_len)) + " is longer than the " +
                       ByteSize(kMaxNpyHeaderBytes) + " limit (docs/limits.md)");
  const int64_t remaining = in.Remaining();
  if (remaining >= 0 && static_cast<uint64_t>(remaining) < header_len) throw Error(p, "truncated .npy header");
  std::string header(header_len, '\0');
  if (in.Read(header.data(), header.size()) != header.size()) throw Error(p, "truncated .npy header");
  const NpyLayout layout = ParseHeaderDict(header, p);
  NpyArray out;
  out.shape = layout.shape;
  out.was_float32 = layout.float32;
  const auto data_bytes = CheckedMul(layout.count, static_cast<int64_t>(layout.item));
  const int64_t left = in.Remaining();
  if (!data_bytes || (left >= 0 && left != *data_bytes)) {
    throw Error(p, "data size does not match shape " + ShapeString(layout.shape) + " (truncated or corrupt .npy: " +
                       (left >= 0 ? std::to_string(left) : std::string("?")) + " data bytes for " +
                       std::to_string(layout.count) + " values of " + std::to_string(layout.item) + " bytes)");
  }
  if (left < 0 && *data_bytes > kMaxStreamBytes)
    throw Error(p, "a stream of more than the " + ByteSize(kMaxStreamBytes) + " limit (docs/limits.md)");
  const size_t n = static_cast<size_t>(layout.count);
  out.values.resize(n);
  if (layout.item == 8) {
    if (in.Read(reinterpret_cast<char*>(out.values.data()), n * 8) != n * 8) throw Error(p, "truncated .npy data");
  } else {
    std::vector<float> f(n);
    if (in.Read(reinterpret_cast<char*>(f.data()), n * 4) != n * 4) throw Error(p, "truncated .npy data");
    std::copy(f.begin(), f.end(), out.values.begin());
  }
  if (left < 0) {
    char extra;
    if (in.Read(&extra, 1) != 0) throw Error(p, "data size does not match shape (bytes after the data)");
  }
  return out;
}

}  // namespace

std::string ShapeString(const std::vector<int64_t>& shape) {
  std::string s = "(";
  for (size_t i = 0; i < shape.size(); ++i) s += (i ? ", " : "") + std::to_string(shape[i]);
  return s + (shape.size() == 1 ? ",)" : ")");
}

NpyArray ParseNpy(std::string_view bytes, const std::string& source) {
  MemorySource in(bytes);
  return DecodeNpy(in, source);
}

NpyArray ReadNpy(const std::filesystem::path& path) {
  InputFile file(path);
  if (file.regular() && file.size() > kMaxBinaryFileBytes)
    throw Error(path.string(), "is " + ByteSize(file.size()) + ", more than the " + ByteSize(kMaxBinaryFileBytes) +
                                   " limit for a .npy (docs/limits.md)");
  FileSource in(file);
  return DecodeNpy(in, path.string());
}

MatrixRM ReadNpyMatrix(const std::filesystem::path& path) {
  NpyArray a = ReadNpy(path);
  if (a.shape.size() != 2) throw Error(path.string(), "expected a 2-D matrix, got " + std::to_string(a.shape.size()) + " dimensions");
  MatrixRM m(a.shape[0], a.shape[1]);
  if (!a.values.empty()) std::memcpy(m.data(), a.values.data(), a.values.size() * sizeof(double));
  return m;
}

}  // namespace sbmpd
