// Calibration files: the Pose2Sim/anipose TOML format (docs/formats.md).
//   [cam_01]
//   name = "cam_01"
//   size = [ 2048.0, 2048.0]                 # width, height (pixels)
//   matrix = [ [fx, 0, cx], [0, fy, cy], [0, 0, 1]]
//   distortions = [ k1, k2, p1, p2]           # optional 5th: k3
//   rotation = [ rx, ry, rz]                  # Rodrigues, cam_from_world
//   translation = [ tx, ty, tz]               # metres, cam_from_world
//   fisheye = false
// Any [metadata] table is ignored. Camera order is the file's order.
#pragma once

#include <filesystem>
#include <string>
#include <vector>

#include "core/camera/camera.h"

namespace sbmpd {

// Throws sbmpd::Error("<path>: camera '<table>': <problem>") on malformed input, fisheye = true,
// duplicate names, or no cameras.
// Every camera must pass CameraProblem (camera.h): sizes, K's form, a true rotation, a finite
// translation.
std::vector<Camera> ReadCalibrationToml(const std::filesystem::path& path);
// The same from the file's text; `source` names it in errors.
std::vector<Camera> ParseCalibrationToml(const std::string& text, const std::string& source);

// Writes atomically, numbers with 17 significant digits (exact round trip).
void WriteCalibrationToml(const std::filesystem::path& path, const std::vector<Camera>& cameras);

}  // namespace sbmpd
