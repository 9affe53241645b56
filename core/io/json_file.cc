#include "core/io/json_file.h"

#include <algorithm>
#include <cerrno>
#include <cmath>
#include <cstdio>
#include <cstring>

#include "core/io/checked_math.h"
#include "core/io/error.h"
#include "core/io/input_file.h"
#include "core/io/parallel.h"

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

void WriteJsonFilled(const nlohmann::json& doc, const std::vector<JsonArrayFill>& fills, const TextSink& write) {
  const std::string text = DumpJson(doc);
  // The fills' places, in text order, each with the array's text.
  std::vector<std::pair<size_t, size_t>> at;  // (position of "[]", fill)
  for (size_t f = 0; f < fills.size(); ++f) {
    const std::string marker = "\"" + fills[f].key + "\": []";
    const size_t pos = text.find(marker);
    if (pos == std::string::npos || text.find(marker, pos + 1) != std::string::npos)
      throw Error("json", "internal: the array \"" + fills[f].key + "\" is not once in the document");
    at.push_back({pos + marker.size() - 2, f});
  }
  std::sort(at.begin(), at.end());
  size_t copied = 0;
  for (const auto& [pos, f] : at) {
    const JsonArrayFill& fill = fills[f];
    write(std::string_view(text).substr(copied, pos - copied));
    copied = pos + 2;  // past "[]"
    if (fill.count == 0) {
      write("[]");
      continue;
    }
    const size_t line = text.rfind('\n', pos) + 1;  // npos + 1 == 0 on the first line
    const size_t indent = text.find_first_not_of(' ', line) - line;
    const std::string lead = "\n" + std::string(indent + 2, ' ');
    // Chunks of elements made in parallel, a batch of chunks at a time, written in order.
    constexpr size_t kChunk = 4096, kBatch = 32;
    const size_t chunks = (fill.count + kChunk - 1) / kChunk;
    std::vector<std::string> part(std::min(chunks, kBatch));
    write("[");
    for (size_t c0 = 0; c0 < chunks; c0 += kBatch) {
      const size_t c1 = std::min(chunks, c0 + kBatch);
      ParallelFor(static_cast<int64_t>(c0), static_cast<int64_t>(c1), [&](int64_t c) {
        std::string& s = part[static_cast<size_t>(c) - c0];
        s.clear();
        const size_t end = std::min(fill.count, (static_cast<size_t>(c) + 1) * kChunk);
        for (size_t k = static_cast<size_t>(c) * kChunk; k < end; ++k) {
          s += k == 0 ? "" : ",";
          s += lead;
          s += DumpJson(fill.element(k), -1);
        }
      });
      for (size_t c = c0; c < c1; ++c) write(part[c - c0]);
    }
    write("\n" + std::string(indent, ' ') + "]");
  }
  write(std::string_view(text).substr(copied));
}

std::string DumpJsonFilled(const nlohmann::json& doc, const std::vector<JsonArrayFill>& fills) {
  std::string out;
  WriteJsonFilled(doc, fills, [&](std::string_view piece) { out.append(piece); });
  return out;
}

void WriteTextFile(const std::filesystem::path& path, const std::string& name,
                   const std::function<void(const TextSink&)>& produce) {
  std::FILE* f = std::fopen(path.c_str(), "wb");
  if (!f) throw Error(name, std::string("cannot write: ") + std::strerror(errno));
  bool ok = true;
  try {
    produce([&](std::string_view piece) {
      if (ok && !piece.empty() && std::fwrite(piece.data(), 1, piece.size(), f) != piece.size()) ok = false;
    });
  } catch (...) {
    std::fclose(f);
    throw;
  }
  ok = std::fflush(f) == 0 && ok;
  ok = std::fclose(f) == 0 && ok;
  if (!ok) throw Error(name, "write failed (disk full?)");
}

}  // namespace sbmpd
