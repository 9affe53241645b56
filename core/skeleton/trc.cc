#include "core/skeleton/trc.h"

#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <sstream>

#include "core/io/atomic_file.h"
#include "core/io/checked_math.h"
#include "core/io/error.h"
#include "core/io/limits.h"
#include "core/io/text.h"

namespace sbmpd {
namespace {

// Parses a number; empty or "nan" (any case) give NaN. Returns false when not a number.
bool ParseNumber(const std::string& cell, double* v) {
  const std::string s = Trim(cell);
  if (s.empty() || s == "nan" || s == "NaN" || s == "NAN") {
    *v = std::nan("");
    return true;
  }
  char* end = nullptr;
  *v = std::strtod(s.c_str(), &end);
  return end && *end == '\0' && std::isfinite(*v);
}

void AppendNumber(std::string& out, double v) {
  if (!std::isfinite(v)) return;  // empty field
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.10g", v);
  out += buf;
}

}  // namespace

TrcData ReadTrc(const std::filesystem::path& path) { return ParseTrc(ReadFile(path), path.string()); }

TrcData ParseTrc(const std::string& text, const std::string& p) {
  std::istringstream in(text);
  std::string line;
  int64_t line_no = 0;
  auto next = [&](const char* what) {
    if (!std::getline(in, line)) throw Error(p, "line " + std::to_string(line_no + 1) + ": missing " + what);
    ++line_no;
  };
  auto fail = [&](const std::string& problem) { throw Error(p, "line " + std::to_string(line_no) + ": " + problem); };
  next("the PathFileType line");
  if (line.rfind("PathFileType", 0) != 0) fail("not a TRC file (expected 'PathFileType')");
  next("the header keys");
  const std::vector<std::string> keys = SplitLine(line, '\t');
  next("the header values");
  const std::vector<std::string> values = SplitLine(line, '\t');
  TrcData out;
  long long num_frames = -1, num_markers = -1;
  for (size_t i = 0; i < keys.size(); ++i) {
    const std::string k = Trim(keys[i]);
    const std::string v = i < values.size() ? Trim(values[i]) : "";
    double d = 0;
    if (k == "DataRate") {
      if (!ParseNumber(v, &d) || !(d > 0 && d <= 1e6)) fail("DataRate " + Quoted(v) + " is not a positive number up to 1e6");
      out.data_rate = d;
    } else if (k == "NumFrames") {
      const auto n = ParseNumber(v, &d) ? ExactInteger(d, 0, kMaxFrames) : std::nullopt;
      if (!n) fail("NumFrames " + Quoted(v) + " is not a count in [0, " + std::to_string(kMaxFrames) + "]");
      num_frames = *n;
    } else if (k == "NumMarkers") {
      const auto n = ParseNumber(v, &d) ? ExactInteger(d, 1, kMaxTrcMarkers) : std::nullopt;
      if (!n) fail("NumMarkers " + Quoted(v) + " is not a count in [1, " + std::to_string(kMaxTrcMarkers) + "]");
      num_markers = *n;
    } else if (k == "Units") {
      out.units = v;
    }
  }
  if (num_markers < 0) fail("no NumMarkers in the header");
  double scale = 1.0;
  if (out.units == "mm") scale = 1e-3;
  else if (out.units == "cm") scale = 1e-2;
  else if (out.units != "m") fail("unknown Units " + Quoted(out.units) + " (expected m, cm or mm)");
  next("the marker names");
  if (CountCells(line, '\t') > 2 * (2 + 3 * static_cast<size_t>(num_markers)) + 16)
    fail(std::to_string(CountCells(line, '\t')) + " fields on the marker line, more than NumMarkers " +
         std::to_string(num_markers) + " allows");
  const std::vector<std::string> names = SplitLine(line, '\t');
  if (names.size() < 2 || Trim(names[0]) != "Frame#") fail("marker line must start with 'Frame#\\tTime'");
  for (size_t i = 2; i < names.size(); ++i) {
    const std::string n = Trim(names[i]);
    if (!n.empty()) out.markers.push_back(n);
  }
  if (static_cast<long long>(out.markers.size()) != num_markers) {
    fail(std::to_string(out.markers.size()) + " marker names, NumMarkers says " + std::to_string(num_markers));
  }
  next("the X1 Y1 Z1 line");
  const size_t m = out.markers.size();
  while (std::getline(in, line)) {
    ++line_no;
    if (Trim(line).empty()) continue;
    if (CountCells(line, '\t') > 2 * (2 + 3 * m) + 16)
      fail(std::to_string(CountCells(line, '\t')) + " fields, expected " + std::to_string(2 + 3 * m));
    std::vector<std::string> cells = SplitLine(line, '\t');
    while (cells.size() > 2 + 3 * m && Trim(cells.back()).empty()) cells.pop_back();
    if (cells.size() != 2 + 3 * m) fail(std::to_string(cells.size()) + " fields, expected " + std::to_string(2 + 3 * m));
    double frame = 0, time = 0;
    if (!ParseNumber(cells[0], &frame) || !(std::abs(frame) <= 0x1p53))
      fail("Frame# " + Quoted(cells[0]) + " is not a number of at most 2^53 in size");
    if (!ParseNumber(cells[1], &time)) fail("Time " + Quoted(cells[1]) + " is not a number");
    std::vector<Eigen::Vector3d> row(m);
    for (size_t k = 0; k < m; ++k) {
      Eigen::Vector3d t;
      for (int a = 0; a < 3; ++a) {
        if (!ParseNumber(cells[2 + 3 * k + static_cast<size_t>(a)], &t[a])) {
          fail("marker " + Quoted(out.markers[k]) + ": " + Quoted(cells[2 + 3 * k + static_cast<size_t>(a)]) +
               " is not a number");
        }
      }
      row[k] = t.allFinite() ? Eigen::Vector3d(WorldFromTrc(t) * scale) : Eigen::Vector3d::Constant(std::nan(""));
      if (t.allFinite() && !(row[k].cwiseAbs().maxCoeff() <= kMaxCoordinateM)) {
        fail("marker " + Quoted(out.markers[k]) + ": a coordinate beyond 1e4 m (a unit or file error? docs/limits.md)");
      }
    }
    out.frames.push_back(static_cast<long long>(std::llround(frame)));
    out.times.push_back(time);
    out.points_in_world.push_back(std::move(row));
  }
  if (num_frames >= 0 && static_cast<long long>(out.frames.size()) != num_frames) {
    throw Error(p, std::to_string(out.frames.size()) + " frame rows, NumFrames says " + std::to_string(num_frames));
  }
  return out;
}

void WriteTrc(const std::filesystem::path& path, const SkeletonSequence& seq, double data_rate,
              const std::string& header_name) {
  if (!(data_rate > 0)) throw Error(path.string(), "TRC needs a positive frame rate");
  const auto& names = Body25JointNames();
  const size_t n = seq.size();
  const long long first = n ? seq.frame_numbers.front() : 0;
  std::string out;
  char buf[256];
  out += "PathFileType\t4\t(X/Y/Z)\t" + (header_name.empty() ? path.filename().string() : header_name) + "\n";
  out += "DataRate\tCameraRate\tNumFrames\tNumMarkers\tUnits\tOrigDataRate\tOrigDataStartFrame\tOrigNumFrames\n";
  std::snprintf(buf, sizeof buf, "%.10g\t%.10g\t%zu\t%d\tm\t%.10g\t%lld\t%zu\n", data_rate, data_rate, n, kNumJoints,
                data_rate, first, n);
  out += buf;
  out += "Frame#\tTime";
  for (int j = 0; j < kNumJoints; ++j) out += "\t" + names[j] + "\t\t";
  out += "\n\t";
  for (int j = 1; j <= kNumJoints; ++j) {
    std::snprintf(buf, sizeof buf, "\tX%d\tY%d\tZ%d", j, j, j);
    out += buf;
  }
  out += "\n";
  for (size_t f = 0; f < n; ++f) {
    const long long frame = seq.frame_numbers[f] + 1;
    std::snprintf(buf, sizeof buf, "%lld\t%.10g", frame, double(frame) / data_rate);
    out += buf;
    for (int j = 0; j < kNumJoints; ++j) {
      const Eigen::Vector3d t = TrcFromWorld(seq.poses[f][j]);
      for (int a = 0; a < 3; ++a) {
        out += '\t';
        if (JointPresent(seq.poses[f], j)) AppendNumber(out, t[a]);
      }
    }
    out += '\n';
  }
  WriteFileAtomic(path, out);
}

SkeletonSequence SkeletonFromTrc(const TrcData& trc) {
  const auto& names = Body25JointNames();
  std::vector<int> joint_of(trc.markers.size(), -1);
  for (size_t k = 0; k < trc.markers.size(); ++k) {
    for (int j = 0; j < kNumJoints; ++j) if (names[j] == trc.markers[k]) joint_of[k] = j;
  }
  SkeletonSequence seq;
  for (size_t r = 0; r < trc.frames.size(); ++r) {
    seq.frame_numbers.push_back(trc.frames[r] - 1);
    Pose pose = MissingPose();
    for (size_t k = 0; k < trc.markers.size(); ++k) {
      if (joint_of[k] >= 0) pose[joint_of[k]] = trc.points_in_world[r][k];
    }
    seq.poses.push_back(pose);
  }
  return seq;
}

}  // namespace sbmpd
