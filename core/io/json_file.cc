#include "core/io/json_file.h"

#include <cmath>
#include <cstdio>

#include "core/io/checked_math.h"
#include "core/io/error.h"
#include "core/io/input_file.h"

namespace sbmpd {
namespace {

std::string Range(double lo, double hi) {
  char buf[80];
  std::snprintf(buf, sizeof buf, "[%.6g, %.6g]", lo, hi);
  return buf;
}

}  // namespace

nlohmann::json ParseJsonText(const std::string& text, const std::string& source) {
  try {
    return nlohmann::json::parse(text);
  } catch (const nlohmann::json::exception& e) {
    throw Error(source, "not valid JSON: " + Printable(e.what(), 200));
  }
}

nlohmann::json ReadJsonFile(const std::filesystem::path& path) { return ParseJsonText(ReadFile(path), path.string()); }

int64_t JsonIntegerValue(const nlohmann::json& v, int64_t lo, int64_t hi, const std::string& source,
                         const std::string& what) {
  std::optional<int64_t> r;
  if (v.is_number_unsigned()) {
    const uint64_t u = v.get<uint64_t>();
    if (u <= static_cast<uint64_t>(INT64_MAX)) r = static_cast<int64_t>(u);
  } else if (v.is_number_integer()) {
    r = v.get<int64_t>();
  } else if (v.is_number_float()) {
    r = ExactInteger(v.get<double>(), lo, hi);
  }
  if (!r || *r < lo || *r > hi)
    throw Error(source, what + " must be an integer in [" + std::to_string(lo) + ", " + std::to_string(hi) + "]" +
                            (v.is_number() ? ", not " + Printable(v.dump(), 40) : ""));
  return *r;
}

int64_t JsonInteger(const nlohmann::json& j, const char* key, int64_t lo, int64_t hi, const std::string& source,
                    const std::string& where) {
  return JsonIntegerValue(j.at(key), lo, hi, source, where + "\"" + key + "\"");
}

double JsonNumber(const nlohmann::json& j, const char* key, double lo, double hi, const std::string& source,
                  const std::string& where) {
  const nlohmann::json& v = j.at(key);
  const double d = v.is_number() ? v.get<double>() : std::nan("");
  if (!(std::isfinite(d) && d >= lo && d <= hi))
    throw Error(source, where + "\"" + key + "\" must be a number in " + Range(lo, hi) +
                            (v.is_number() ? ", not " + Printable(v.dump(), 40) : ""));
  return d;
}

std::string DumpJson(const nlohmann::json& j, int indent) {
  return j.dump(indent, ' ', false, nlohmann::json::error_handler_t::replace);
}

}  // namespace sbmpd
