// TRC marker files (OpenSim's format, as Pose2Sim writes them; docs/formats.md "TRC").
//   PathFileType\t4\t(X/Y/Z)\t<file name>
//   DataRate\tCameraRate\tNumFrames\tNumMarkers\tUnits\tOrigDataRate\tOrigDataStartFrame\tOrigNumFrames
//   30\t30\t<frames>\t25\tm\t30\t<first frame>\t<frames>
//   Frame#\tTime\tNose\t\t\tNeck\t\t\t...RHeel\t\t
//   \t\tX1\tY1\tZ1\tX2\t...Z25
//   1\t0.0333333333\tx\ty\tz\t...            (one row per frame, tab-separated, LF)
// Axes: TRC is Y up. As Pose2Sim's zup2yup, (X_trc, Y_trc, Z_trc) = (Y_world, Z_world, X_world) of
// sbmpd's Z-up world; back: world = (Z_trc, X_trc, Y_trc). Units metres ("m"); a file in "mm" is
// read and scaled to metres. Frame# = frame number + 1 and Time = Frame# / DataRate (Pose2Sim:
// frames 0..N-1 are written as 1..N, OrigDataStartFrame = the first frame number). A missing
// marker is an empty field (as pandas, which Pose2Sim uses, writes NaN).
#pragma once

#include <filesystem>
#include <string>
#include <vector>

#include <Eigen/Core>

#include "core/skeleton/skeleton.h"

namespace sbmpd {

inline Eigen::Vector3d TrcFromWorld(const Eigen::Vector3d& w) { return {w.y(), w.z(), w.x()}; }
inline Eigen::Vector3d WorldFromTrc(const Eigen::Vector3d& t) { return {t.z(), t.x(), t.y()}; }

struct TrcData {
  double data_rate = 30.0;
  std::string units = "m";                 // as in the file (points below are always metres)
  std::vector<std::string> markers;
  std::vector<long long> frames;           // the Frame# column
  std::vector<double> times;               // the Time column (s)
  std::vector<std::vector<Eigen::Vector3d>> points_in_world;  // [row][marker], metres, Z up; NaN = missing
};

// Reads a TRC file (Pose2Sim's, OpenSim's; extra blank lines after the header are skipped).
// Throws sbmpd::Error("<path>: line N: <problem>") on malformed input.
// Reads at most kMaxTextFileBytes; NumFrames and NumMarkers are bounded (docs/limits.md).
TrcData ReadTrc(const std::filesystem::path& path);
// The same from the file's text; `source` names it in errors.
TrcData ParseTrc(const std::string& text, const std::string& source);

// Writes the 25 BODY_25 joints of `seq` as TRC markers (names as in Body25JointNames()), Y up,
// metres, at `data_rate` frames per second, atomically.
// `header_name` is the file name written in the header (default: path's own; a staged temporary
// passes the final name).
void WriteTrc(const std::filesystem::path& path, const SkeletonSequence& seq, double data_rate,
              const std::string& header_name = "");

// The BODY_25 skeleton held by a TRC: markers named like BODY_25 joints fill those joints (others,
// such as Pose2Sim's "Head", are ignored; absent joints stay missing); frame number = Frame# - 1.
SkeletonSequence SkeletonFromTrc(const TrcData& trc);

}  // namespace sbmpd
