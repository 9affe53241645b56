#include "core/synthetic/rig_layout.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <set>

#include <nlohmann/json.hpp>

#include "core/io/embedded_files.h"
#include "core/io/error.h"

namespace sbmpd {
namespace {

constexpr double kPi = 3.14159265358979323846;

Eigen::Vector3d Vec3(const nlohmann::json& j, const std::string& source) {
  if (!j.is_array() || j.size() != 3) throw Error(source, "expected a point [x, y, z], got " + j.dump());
  return Eigen::Vector3d(j[0].get<double>(), j[1].get<double>(), j[2].get<double>());
}

// Python's str.format for the one field the layout uses: "{index}" or "{index:0Nd}" / "{index:Nd}".
std::string FormatName(const std::string& format, int index, const std::string& source) {
  std::string out;
  for (size_t i = 0; i < format.size(); ++i) {
    if (format[i] != '{') {
      out += format[i];
      continue;
    }
    const size_t close = format.find('}', i);
    const std::string field = close == std::string::npos ? "" : format.substr(i + 1, close - i - 1);
    int width = 0;
    bool zero = false;
    if (field.rfind("index", 0) != 0) throw Error(source, "name_format: only the field {index} is known, got '" + format + "'");
    const std::string spec = field.substr(5);
    if (!spec.empty()) {
      if (spec[0] != ':' || spec.size() < 3 || spec.back() != 'd') throw Error(source, "name_format: unknown spec '" + field + "'");
      zero = spec[1] == '0';
      try {
        width = std::stoi(spec.substr(1, spec.size() - 2));
      } catch (const std::exception&) {
        throw Error(source, "name_format: unknown spec '" + field + "'");
      }
    }
    std::string digits = std::to_string(index);
    if (static_cast<int>(digits.size()) < width) digits.insert(0, static_cast<size_t>(width) - digits.size(), zero ? '0' : ' ');
    out += digits;
    i = close;
  }
  return out;
}

std::vector<int> IntList(const nlohmann::json& j) {
  std::vector<int> v;
  for (const auto& x : j) v.push_back(x.get<int>());
  return v;
}

// Checks that `order` is a permutation of 0..n-1.
void CheckPermutation(const std::vector<int>& order, int n, const std::string& what, const std::string& source) {
  std::set<int> seen(order.begin(), order.end());
  if (static_cast<int>(order.size()) != n || static_cast<int>(seen.size()) != n || *seen.begin() != 0 || *seen.rbegin() != n - 1) {
    throw Error(source, "subset." + what + " must list 0.." + std::to_string(n - 1) + " once each");
  }
}

}  // namespace

Eigen::Matrix3d LookAtCamFromWorld(const Eigen::Vector3d& eye, const Eigen::Vector3d& target,
                                   const Eigen::Vector3d& up_hint) {
  const Eigen::Vector3d z = (target - eye).normalized();
  Eigen::Vector3d x = z.cross(Eigen::Vector3d::UnitZ());
  if (x.norm() < 1e-6) x = z.cross(up_hint);
  x.normalize();
  const Eigen::Vector3d y = z.cross(x);
  Eigen::Matrix3d R;
  R.row(0) = x.transpose();
  R.row(1) = y.transpose();
  R.row(2) = z.transpose();
  return R;
}

RigLayout ParseRigLayout(std::string_view json, const std::string& source) {
  RigLayout rig;
  try {
    const nlohmann::json doc = nlohmann::json::parse(json.begin(), json.end());
    rig.name = doc.value("name", std::string("rig"));
    const int width = doc.at("image_size").at(0).get<int>(), height = doc.at("image_size").at(1).get<int>();
    const double fov_deg = doc.at("horizontal_fov_deg").get<double>();
    if (width <= 0 || height <= 0) throw Error(source, "image_size must be positive");
    if (!(fov_deg > 0 && fov_deg < 180)) throw Error(source, "horizontal_fov_deg must lie in (0, 180)");
    const double fx = (width / 2.0) / std::tan(fov_deg * kPi / 180.0 / 2.0);
    std::array<double, 5> dist = {0, 0, 0, 0, 0};
    if (doc.contains("distortions")) {
      const auto& d = doc["distortions"];
      if (!d.is_array() || d.size() < 4 || d.size() > 5) throw Error(source, "distortions must hold k1, k2, p1, p2[, k3]");
      for (size_t i = 0; i < d.size(); ++i) dist[i] = d[i].get<double>();
    }
    const Eigen::Vector3d hint = doc.contains("up_hint_when_looking_straight_down")
                                     ? Vec3(doc["up_hint_when_looking_straight_down"], source) : Eigen::Vector3d(0, 1, 0);
    const std::string format = doc.value("name_format", std::string("cam_{index:02d}"));
    auto add = [&](const Eigen::Vector3d& eye, const Eigen::Vector3d& aim) {
      if ((aim - eye).norm() < 1e-12) throw Error(source, "a camera's aim point equals its position");
      const Eigen::Matrix3d R = LookAtCamFromWorld(eye, aim, hint);
      if (!R.allFinite()) throw Error(source, "up hint is parallel to a viewing direction");
      Camera c;
      c.name = FormatName(format, static_cast<int>(rig.cameras.size()), source);
      c.width = width;
      c.height = height;
      c.K << fx, 0, width / 2.0 - 0.5, 0, fx, height / 2.0 - 0.5, 0, 0, 1;
      c.dist = dist;
      c.cam_from_world_R = R;
      c.cam_from_world_t = -R * eye;
      rig.cameras.push_back(c);
      rig.aim_points_in_world.push_back(aim);
    };
    const auto& tw = doc.at("towers");
    rig.towers = tw.at("count").get<int>();
    const auto& heights = tw.at("heights_m");
    rig.levels = static_cast<int>(heights.size());
    if (rig.towers < 1 || rig.levels < 1) throw Error(source, "towers: count and heights_m must be non-empty");
    const double radius = tw.at("radius_m").get<double>(), first_deg = tw.at("first_angle_deg").get<double>();
    const Eigen::Vector3d tower_aim = Vec3(tw.at("aim_point"), source);
    for (int k = 0; k < rig.towers; ++k) {
      const double a = (first_deg + 360.0 * k / rig.towers) * kPi / 180.0;
      for (const auto& h : heights) add(Eigen::Vector3d(radius * std::cos(a), radius * std::sin(a), h.get<double>()), tower_aim);
    }
    if (doc.contains("overhead")) {
      for (const auto& oh : doc["overhead"]) add(Vec3(oh.at("position"), source), Vec3(oh.at("aim_point"), source));
    }
    const int overhead = static_cast<int>(rig.cameras.size()) - rig.towers * rig.levels;
    const auto& sub = doc.at("subset");
    rig.tower_order = IntList(sub.at("tower_order"));
    rig.level_order = IntList(sub.at("level_order"));
    rig.overhead_order = IntList(sub.at("overhead_order"));
    CheckPermutation(rig.tower_order, rig.towers, "tower_order", source);
    CheckPermutation(rig.level_order, rig.levels, "level_order", source);
    CheckPermutation(rig.overhead_order, overhead, "overhead_order", source);
  } catch (const nlohmann::json::exception& e) {
    throw Error(source, std::string("not a rig layout: ") + e.what());
  }
  return rig;
}

const RigLayout& StudioRigLayout() {
  static const RigLayout rig = [] {
    const auto bytes = EmbeddedFile("rigs/studio53.json");
    if (!bytes) throw Error("rigs/studio53.json", "not embedded in this build (core/CMakeLists.txt)");
    return ParseRigLayout(*bytes, "rigs/studio53.json (built in)");
  }();
  return rig;
}

std::vector<int> RigSubsetIndices(const RigLayout& rig, int n) {
  const int total = static_cast<int>(rig.cameras.size());
  if (n <= 0) throw Error("--cameras", "must be positive");
  std::vector<int> chosen;
  if (n >= total) {
    for (int i = 0; i < total; ++i) chosen.push_back(i);
    return chosen;
  }
  const int tower_cams = rig.towers * rig.levels, overhead = total - tower_cams;
  const int n_over = std::min(overhead, static_cast<int>(std::floor(static_cast<double>(n) * overhead / total + 0.5)));
  for (int r = 0; r < rig.levels && static_cast<int>(chosen.size()) < n - n_over; ++r) {
    for (size_t i = 0; i < rig.tower_order.size() && static_cast<int>(chosen.size()) < n - n_over; ++i) {
      const int level = rig.level_order[(static_cast<size_t>(r) + i) % static_cast<size_t>(rig.levels)];
      chosen.push_back(rig.tower_order[i] * rig.levels + level);
    }
  }
  for (int k = 0; k < n_over; ++k) chosen.push_back(tower_cams + rig.overhead_order[static_cast<size_t>(k)]);
  std::sort(chosen.begin(), chosen.end());
  return chosen;
}

}  // namespace sbmpd
