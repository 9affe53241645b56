#include "core/io/npy.h"

#include <cstring>
#include <regex>

#include "core/io/atomic_file.h"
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

NpyArray ReadNpy(const std::filesystem::path& path) {
  const std::string bytes = ReadFile(path);
  const std::string p = path.string();
  if (bytes.size() < 10 || bytes.compare(0, 6, "\x93NUMPY") != 0) throw Error(p, "not a .npy file");
  const int major = static_cast<unsigned char>(bytes[6]);
  size_t header_len = 0, offset = 0;
  if (major == 1) {
    header_len = static_cast<unsigned char>(bytes[8]) | (static_cast<unsigned char>(bytes[9]) << 8);
    offset = 10;
  } else if (major == 2 || major == 3) {
    if (bytes.size() < 12) throw Error(p, "truncated .npy header");
    header_len = 0;
    for (int i = 0; i < 4; ++i) header_len |= static_cast<size_t>(static_cast<unsigned char>(bytes[8 + i])) << (8 * i);
    offset = 12;
  } else {
    throw Error(p, "unsupported .npy version " + std::to_string(major));
  }
  if (bytes.size() < offset + header_len) throw Error(p, "truncated .npy header");
  const std::string header = bytes.substr(offset, header_len);
  std::smatch m;
  if (!std::regex_search(header, m, std::regex("'descr'\\s*:\\s*'([^']*)'"))) throw Error(p, "npy header has no descr");
  const std::string descr = m[1];
  NpyArray out;
  size_t item = 0;
  if (descr == "<f8" || descr == "=f8") {
    item = 8;
  } else if (descr == "<f4" || descr == "=f4") {
    item = 4;
    out.was_float32 = true;
  } else {
    throw Error(p, "unsupported dtype '" + descr + "' (need little-endian float32 or float64)");
  }
  if (std::regex_search(header, m, std::regex("'fortran_order'\\s*:\\s*True"))) throw Error(p, "Fortran-order arrays are not supported (save with C order)");
  if (!std::regex_search(header, m, std::regex("'shape'\\s*:\\s*\\(([^)]*)\\)"))) throw Error(p, "npy header has no shape");
  const std::string shape_str = m[1];
  std::regex num("\\d+");
  for (auto it = std::sregex_iterator(shape_str.begin(), shape_str.end(), num); it != std::sregex_iterator(); ++it) {
    out.shape.push_back(std::stoll(it->str()));
  }
  const int64_t n = Product(out.shape);
  const size_t data_offset = offset + header_len;
  if (bytes.size() - data_offset != static_cast<size_t>(n) * item) {
    throw Error(p, "data size does not match shape (truncated or corrupt .npy)");
  }
  out.values.resize(static_cast<size_t>(n));
  const char* data = bytes.data() + data_offset;
  if (item == 8) {
    std::memcpy(out.values.data(), data, static_cast<size_t>(n) * 8);
  } else {
    for (int64_t i = 0; i < n; ++i) {
      float f;
      std::memcpy(&f, data + i * 4, 4);
      out.values[static_cast<size_t>(i)] = f;
    }
  }
  return out;
}

MatrixRM ReadNpyMatrix(const std::filesystem::path& path) {
  NpyArray a = ReadNpy(path);
  if (a.shape.size() != 2) throw Error(path.string(), "expected a 2-D matrix, got " + std::to_string(a.shape.size()) + " dimensions");
  MatrixRM m(a.shape[0], a.shape[1]);
  if (!a.values.empty()) std::memcpy(m.data(), a.values.data(), a.values.size() * sizeof(double));
  return m;
}

}  // namespace sbmpd
