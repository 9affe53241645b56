#include <algorithm>
#include <charconv>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <string_view>
#include <system_error>

#include "core/io/atomic_file.h"
#include "core/io/error.h"
#include "core/io/input_file.h"
#include "core/io/limits.h"
#include "core/io/parallel.h"
#include "core/io/text.h"
#include "core/skeleton/skeleton.h"

namespace sbmpd {
namespace {

void AppendNumber(std::string& out, double v) {
  if (!std::isfinite(v)) return;  // empty cell
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.10g", v);
  out += buf;
}

// The data rows of a skeleton CSV (`text`: whole lines, the first of them line `first_line` of
// the file) appended to `seq`, whose extras are the header's.
void ParseRows(std::string_view text, int64_t first_line, const std::vector<std::string>& header, const std::string& p,
               SkeletonSequence& seq) {
  const auto& names = Body25JointNames();
  size_t at = 0;
  auto next_line = [&](std::string_view& out) {
    if (at >= text.size()) return false;
    const size_t e = text.find('\n', at);
    const size_t stop = e == std::string_view::npos ? text.size() : e;
    out = text.substr(at, stop - at);
    at = stop + 1;
    return true;
  };
  int64_t line_no = first_line - 1;
  std::string_view row;
  std::vector<std::string_view> cells;
  std::vector<std::string> cleaned;  // copies of the cells holding '\r' (SplitLine drops it anywhere)
  while (next_line(row)) {
    ++line_no;
    if (TrimView(row).empty()) continue;
    if (const size_t n = CountCells(row, ','); n != header.size()) {
      throw Error(p, "line " + std::to_string(line_no) + ": " + std::to_string(n) + " cells, header has " +
                         std::to_string(header.size()));
    }
    // The cells as SplitLine and Trim make them, without copying (a cell holding '\r' is copied
    // without it).
    cells.clear();
    cleaned.clear();
    cleaned.reserve(header.size());
    for (size_t b = 0;;) {
      const size_t e = row.find(',', b);
      std::string_view cell = row.substr(b, e == std::string_view::npos ? std::string_view::npos : e - b);
      if (cell.find('\r') != std::string_view::npos) {
        std::string clean;
        for (char c : cell)
          if (c != '\r') clean += c;
        cleaned.push_back(std::move(clean));
        cell = cleaned.back();
      }
      cells.push_back(TrimView(cell));
      if (e == std::string_view::npos) break;
      b = e + 1;
    }
    auto parse = [&](std::string_view s, size_t col, bool allow_empty) {
      if (s.empty()) {
        if (!allow_empty) throw Error(p, "line " + std::to_string(line_no) + ": empty frame number");
        return std::nan("");
      }
      // std::from_chars rounds as strtod does (correctly); whatever it does not read whole (a
      // '+' sign, hex, out of range, junk) goes to strtod, which decides as it always did.
      double v = 0;
      const auto r = std::from_chars(s.data(), s.data() + s.size(), v);
      if (r.ec == std::errc() && r.ptr == s.data() + s.size() && std::isfinite(v)) return v;
      const std::string str(s);
      char* end = nullptr;
      v = std::strtod(str.c_str(), &end);
      if (end == str.c_str() || *end != '\0' || !std::isfinite(v)) {
        throw Error(p, "line " + std::to_string(line_no) + ", column " + Quoted(header[col]) +
                           ": not a finite number: " + Quoted(str));
      }
      return v;
    };
    const double frame = parse(cells[0], 0, false);
    if (!(std::abs(frame) <= 0x1p53))
      throw Error(p, "line " + std::to_string(line_no) + ": frame number " + Quoted(cells[0]) +
                         " is out of range (at most 2^53 in size)");
    seq.frame_numbers.push_back(static_cast<long long>(std::llround(frame)));
    Pose pose;
    for (int j = 0; j < kNumJoints; ++j) {
      double xyz[3];
      int present = 0;
      for (int a = 0; a < 3; ++a) {
        xyz[a] = parse(cells[1 + 3 * j + a], 1 + 3 * j + a, true);
        present += std::isfinite(xyz[a]) ? 1 : 0;
      }
      if (present != 0 && present != 3) {
        throw Error(p, "line " + std::to_string(line_no) + ": joint " + names[j] +
                           " has only some of x, y, z");
      }
      for (int a = 0; a < 3 && present; ++a) {
        if (!(std::abs(xyz[a]) <= kMaxCoordinateM)) {
          throw Error(p, "line " + std::to_string(line_no) + ": joint " + names[j] + ": coordinate " +
                             Quoted(std::string(cells[1 + 3 * j + a])) + " is beyond 1e4 m (a unit or file error? docs/limits.md)");
        }
      }
      pose[j] = present ? Eigen::Vector3d(xyz[0], xyz[1], xyz[2]) : Eigen::Vector3d::Constant(std::nan(""));
    }
    seq.poses.push_back(pose);
    for (size_t e = 0; e < seq.extras.size(); ++e) {
      const std::string s(cells[1 + 3 * kNumJoints + e]);
      char* end = nullptr;
      const double v = s.empty() ? std::nan("") : std::strtod(s.c_str(), &end);
      seq.extras[e].values.push_back((s.empty() || (end && *end != '\0')) ? std::nan("") : v);
    }
  }
}

// The header line: its cells (checked: 'frame', the 75 BODY_25 columns, then extras); seq's
// extras named after them.
std::vector<std::string> ParseHeader(std::string_view first, const std::string& p, SkeletonSequence& seq) {
  const std::string line(first);
  if (CountCells(line, ',') > 1 + 3 * kNumJoints + kMaxExtraColumns)
    throw Error(p, "line 1: " + std::to_string(CountCells(line, ',')) + " columns, more than the 75 joint columns and " +
                       std::to_string(kMaxExtraColumns) + " extras allowed (docs/limits.md)");
  std::vector<std::string> header = SplitLine(line, ',');
  for (auto& h : header) h = Trim(h);
  const auto& names = Body25JointNames();
  if (header.size() < 1 + 3 * kNumJoints || header[0] != "frame") {
    throw Error(p, "line 1: header must be 'frame' followed by the 75 BODY_25 columns Nose_x..RHeel_z");
  }
  static const char* axes[3] = {"_x", "_y", "_z"};
  for (int j = 0; j < kNumJoints; ++j) {
    for (int a = 0; a < 3; ++a) {
      const std::string want = names[j] + axes[a];
      if (header[1 + 3 * j + a] != want) {
        throw Error(p, "line 1: column " + std::to_string(2 + 3 * j + a) + " is " +
                           Quoted(header[1 + 3 * j + a]) + ", expected '" + want + "'");
      }
    }
  }
  for (size_t c = 1 + 3 * kNumJoints; c < header.size(); ++c) seq.extras.push_back({header[c], {}});
  return header;
}

// The rows of `rest` (whole lines, the first of them line `first_line`) appended to `seq`, in
// chunks of lines parsed in parallel (an hour of capture is ~100 MB of text), each into a
// sequence of its own, then joined in order; a chunk's line numbers start after the lines before
// it, and the first chunk's error in file order is the one reported, so errors read as a one-pass
// parse's.
void ParseRowsInParallel(std::string_view rest, int64_t first_line, const std::vector<std::string>& header,
                         const std::string& p, SkeletonSequence& seq) {
  constexpr size_t kChunkBytes = size_t{1} << 22;
  std::vector<size_t> cut{0};
  while (rest.size() - cut.back() > kChunkBytes) {
    const size_t nl = rest.find('\n', cut.back() + kChunkBytes);
    if (nl == std::string_view::npos) break;
    cut.push_back(nl + 1);
  }
  cut.push_back(rest.size());
  const size_t chunks = cut.size() - 1;
  std::vector<int64_t> line_of(chunks + 1, first_line);
  for (size_t c = 0; c < chunks; ++c)
    line_of[c + 1] = line_of[c] + std::count(rest.begin() + cut[c], rest.begin() + cut[c + 1], '\n');
  std::vector<SkeletonSequence> parts(chunks);
  for (SkeletonSequence& part : parts)  // the extras' names, none of the values read so far
    for (const ExtraColumn& e : seq.extras) part.extras.push_back({e.name, {}});
  ParallelForFirstErrorInOrder(0, static_cast<int64_t>(chunks), [&](int64_t c) {
    SkeletonSequence& part = parts[static_cast<size_t>(c)];
    ParseRows(rest.substr(cut[static_cast<size_t>(c)], cut[static_cast<size_t>(c) + 1] - cut[static_cast<size_t>(c)]),
              line_of[static_cast<size_t>(c)], header, p, part);
  });
  size_t frames = seq.poses.size();
  for (const SkeletonSequence& part : parts) frames += part.poses.size();
  if (frames > static_cast<size_t>(kMaxFrames))
    throw Error(p, "more than " + std::to_string(kMaxFrames) + " frames (docs/limits.md)");
  if (seq.poses.empty()) {  // a streamed read appends window after window: let the vectors grow
    seq.frame_numbers.reserve(frames);
    seq.poses.reserve(frames);
  }
  for (SkeletonSequence& part : parts) {
    seq.frame_numbers.insert(seq.frame_numbers.end(), part.frame_numbers.begin(), part.frame_numbers.end());
    seq.poses.insert(seq.poses.end(), part.poses.begin(), part.poses.end());
    for (size_t e = 0; e < seq.extras.size(); ++e)
      seq.extras[e].values.insert(seq.extras[e].values.end(), part.extras[e].values.begin(), part.extras[e].values.end());
    part = SkeletonSequence();
  }
}

}  // namespace

SkeletonSequence ReadSkeletonCsv(const std::filesystem::path& path) { return ReadSkeletonCsv(path, kSkeletonReadWindowBytes); }

SkeletonSequence ReadSkeletonCsv(const std::filesystem::path& path, size_t window_bytes) {
  // Streamed: a window of text at a time, cut after its last whole line, so what the read holds
  // is the window and the poses, whatever the file's size (a shoot day's CSV is gigabytes).
  const std::string p = path.string();
  InputFile in(path);
  window_bytes = std::max<size_t>(window_bytes, 1);
  std::string buf;
  SkeletonSequence seq;
  std::vector<std::string> header;
  int64_t line = 1;  // the line buf starts at
  int64_t total = 0;
  for (bool eof = false; !eof;) {
    const size_t old = buf.size();
    buf.resize(old + window_bytes);
    const size_t got = in.Read(buf.data() + old, window_bytes);
    buf.resize(old + got);
    eof = got < window_bytes;
    total += static_cast<int64_t>(got);
    // A regular file is read to its end, whatever its size; a stream (a pipe, /dev/zero) stops at
    // the streams' bound, so an endless one ends instead of hanging (docs/limits.md).
    if (!in.regular() && total > kMaxStreamBytes)
      throw Error(p, "larger than the " + ByteSize(kMaxStreamBytes) + " limit for a stream (docs/limits.md)");
    size_t end = eof ? buf.size() : buf.rfind('\n');
    if (end == std::string::npos) {  // no whole line yet
      if (buf.size() > kMaxSkeletonLineBytes)
        throw Error(p, "line " + std::to_string(line) + ": longer than " + ByteSize(static_cast<int64_t>(kMaxSkeletonLineBytes)) +
                           " (not a skeleton CSV? docs/limits.md)");
      continue;
    }
    if (!eof) ++end;  // through the newline
    std::string_view view(buf.data(), end);
    if (header.empty()) {
      const size_t nl = view.find('\n');
      if (view.empty()) throw Error(p, "empty file (expected a skeleton CSV header)");
      header = ParseHeader(view.substr(0, nl == std::string_view::npos ? view.size() : nl), p, seq);
      view = nl == std::string_view::npos ? std::string_view() : view.substr(nl + 1);
      ++line;
    }
    ParseRowsInParallel(view, line, header, p, seq);
    line += std::count(view.begin(), view.end(), '\n');
    buf.erase(0, end);
  }
  if (seq.poses.empty()) throw Error(p, "no frames (header only)");
  return seq;
}

SkeletonSequence ParseSkeletonCsv(const std::string& text, const std::string& p) {
  const size_t nl = text.find('\n');
  if (text.empty()) throw Error(p, "empty file (expected a skeleton CSV header)");
  SkeletonSequence seq;
  const std::string_view all(text);
  const std::vector<std::string> header = ParseHeader(all.substr(0, nl == std::string::npos ? all.size() : nl), p, seq);
  if (nl != std::string::npos) ParseRowsInParallel(all.substr(nl + 1), 2, header, p, seq);
  if (seq.poses.empty()) throw Error(p, "no frames (header only)");
  return seq;
}

void WriteSkeletonCsv(const std::filesystem::path& path, const SkeletonSequence& seq) {
  std::string out = "frame";
  const auto& names = Body25JointNames();
  for (int j = 0; j < kNumJoints; ++j) out += "," + names[j] + "_x," + names[j] + "_y," + names[j] + "_z";
  for (const auto& e : seq.extras) out += "," + e.name;
  out += "\n";
  for (size_t f = 0; f < seq.poses.size(); ++f) {
    out += std::to_string(f < seq.frame_numbers.size() ? seq.frame_numbers[f] : static_cast<long long>(f));
    for (int j = 0; j < kNumJoints; ++j) {
      for (int a = 0; a < 3; ++a) {
        out += ',';
        AppendNumber(out, seq.poses[f][j][a]);
      }
    }
    for (const auto& e : seq.extras) {
      out += ',';
      if (f < e.values.size()) AppendNumber(out, e.values[f]);
    }
    out += '\n';
  }
  WriteFileAtomic(path, out);
}

}  // namespace sbmpd
