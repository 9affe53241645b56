#include "core/camera/calibration.h"

#include <cmath>
#include <cstdio>
#include <set>

#include <toml++/toml.h>

#include "core/io/atomic_file.h"
#include "core/io/error.h"
#include "core/io/limits.h"

namespace sbmpd {
namespace {

double Number(const toml::node* node, const std::string& where) {
  if (node) {
    if (auto v = node->value<double>()) {
      if (std::isfinite(*v)) return *v;
      throw Error(where + ": not a finite number");
    }
  }
  throw Error(where + ": expected a number");
}

std::vector<double> NumberArray(const toml::table& t, const char* key, size_t min_n, size_t max_n,
                                const std::string& where) {
  const toml::array* a = t[key].as_array();
  if (!a) throw Error(where + ": missing array '" + key + "'");
  if (a->size() < min_n || a->size() > max_n) {
    throw Error(where + ": '" + key + "' has " + std::to_string(a->size()) + " entries, expected " +
                std::to_string(min_n) + (max_n != min_n ? "-" + std::to_string(max_n) : std::string()));
  }
  std::vector<double> out;
  for (size_t i = 0; i < a->size(); ++i) out.push_back(Number(a->get(i), where + ": " + key + "[" + std::to_string(i) + "]"));
  return out;
}

std::string Fmt(double v) {
  char buf[40];
  std::snprintf(buf, sizeof buf, "%.17g", v);
  std::string s = buf;
  if (s.find_first_of(".eEn") == std::string::npos) s += ".0";
  return s;
}

}  // namespace

std::vector<Camera> ReadCalibrationToml(const std::filesystem::path& path) {
  return ParseCalibrationToml(ReadFile(path), path.string());
}

std::vector<Camera> ParseCalibrationToml(const std::string& text, const std::string& p) {
  toml::table root;
  try {
    root = toml::parse(text, p);
  } catch (const toml::parse_error& e) {
    throw Error(p, "line " + std::to_string(e.source().begin.line) + ": TOML syntax error: " +
                       Printable(e.description(), 200));
  }
  std::vector<Camera> cams;
  std::set<std::string> names;
  for (auto&& [key, node] : root) {
    const std::string table_name(key.str());
    if (table_name == "metadata") continue;
    const toml::table* t = node.as_table();
    const std::string where = p + ": camera " + Quoted(table_name);
    if (!t) throw Error(where + ": expected a table");
    Camera cam;
    if (auto name = (*t)["name"].value<std::string>()) cam.name = *name;
    else cam.name = table_name;
    if (!names.insert(cam.name).second) throw Error(where + ": duplicate camera name " + Quoted(cam.name));
    const auto size = NumberArray(*t, "size", 2, 2, where);
    if (!(size[0] >= 1 && size[0] <= kMaxImageSidePx && size[1] >= 1 && size[1] <= kMaxImageSidePx))
      throw Error(where + ": size must be 1 .. " + std::to_string(kMaxImageSidePx) + " pixels a side");
    cam.width = static_cast<int>(std::lround(size[0]));
    cam.height = static_cast<int>(std::lround(size[1]));
    const toml::array* m = (*t)["matrix"].as_array();
    if (!m || m->size() != 3) throw Error(where + ": 'matrix' must be 3x3");
    for (int r = 0; r < 3; ++r) {
      const toml::array* row = m->get(r) ? m->get(r)->as_array() : nullptr;
      if (!row || row->size() != 3) throw Error(where + ": 'matrix' must be 3x3");
      for (int c = 0; c < 3; ++c) cam.K(r, c) = Number(row->get(c), where + ": matrix[" + std::to_string(r) + "][" + std::to_string(c) + "]");
    }
    const auto d = NumberArray(*t, "distortions", 4, 5, where);
    for (size_t i = 0; i < d.size(); ++i) cam.dist[i] = d[i];
    const auto r = NumberArray(*t, "rotation", 3, 3, where);
    const auto tr = NumberArray(*t, "translation", 3, 3, where);
    const Eigen::Vector3d rvec(r[0], r[1], r[2]);
    if (!(rvec.norm() <= kMaxRodriguesNorm))
      throw Error(where + ": rotation is a Rodrigues vector of length " + std::to_string(rvec.norm()) +
                  " rad, more than " + std::to_string(static_cast<int>(kMaxRodriguesNorm)) +
                  " (Pose2Sim and OpenCV write at most pi; docs/limits.md)");
    cam.cam_from_world_R = RotationFromRodrigues(rvec);
    cam.cam_from_world_t = Eigen::Vector3d(tr[0], tr[1], tr[2]);
    if (const std::string problem = CameraProblem(cam); !problem.empty()) throw Error(where + ": " + problem);
    if (auto fisheye = (*t)["fisheye"].value<bool>(); fisheye && *fisheye) {
      throw Error(where + ": fisheye cameras are not supported");
    }
    cams.push_back(cam);
  }
  if (cams.empty()) throw Error(p, "no camera tables found");
  return cams;
}

void WriteCalibrationToml(const std::filesystem::path& path, const std::vector<Camera>& cameras) {
  std::string out;
  for (const Camera& c : cameras) {
    const Eigen::Vector3d r = RodriguesFromRotation(c.cam_from_world_R);
    out += "[" + c.name + "]\n";
    out += "name = \"" + c.name + "\"\n";
    out += "size = [ " + Fmt(c.width) + ", " + Fmt(c.height) + "]\n";
    out += "matrix = [";
    for (int i = 0; i < 3; ++i) {
      out += " [ " + Fmt(c.K(i, 0)) + ", " + Fmt(c.K(i, 1)) + ", " + Fmt(c.K(i, 2)) + "]";
      out += i < 2 ? "," : "]\n";
    }
    out += "distortions = [ " + Fmt(c.dist[0]) + ", " + Fmt(c.dist[1]) + ", " + Fmt(c.dist[2]) + ", " + Fmt(c.dist[3]);
    if (c.dist[4] != 0.0) out += ", " + Fmt(c.dist[4]);
    out += "]\n";
    out += "rotation = [ " + Fmt(r[0]) + ", " + Fmt(r[1]) + ", " + Fmt(r[2]) + "]\n";
    out += "translation = [ " + Fmt(c.cam_from_world_t[0]) + ", " + Fmt(c.cam_from_world_t[1]) + ", " + Fmt(c.cam_from_world_t[2]) + "]\n";
    out += "fisheye = false\n\n";
  }
  WriteFileAtomic(path, out);
}

}  // namespace sbmpd
