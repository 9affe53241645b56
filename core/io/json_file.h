// Reading JSON files with one-line errors ("<path>: not valid JSON: ..."), checked numbers out of
// parsed JSON, and writing JSON whatever bytes its strings hold.
#pragma once

#include <cstdint>
#include <filesystem>
#include <functional>
#include <string>
#include <string_view>
#include <vector>

#include <nlohmann/json.hpp>

namespace sbmpd {

// Reads and parses `path` (at most kMaxTextFileBytes); throws sbmpd::Error naming the file when it
// cannot be read or parsed.
nlohmann::json ReadJsonFile(const std::filesystem::path& path);
// Parses `text`; throws sbmpd::Error("<source>: not valid JSON: ...").
nlohmann::json ParseJsonText(const std::string& text, const std::string& source);

// j[key] as an integer in [lo, hi]: an integer, or a float with an integral value (1e3). Throws
// sbmpd::Error("<source>: <where>"key" must be an integer in [lo, hi]") otherwise (a float such as
// 1e300 would otherwise convert to garbage). `j` must be an object holding `key`.
int64_t JsonInteger(const nlohmann::json& j, const char* key, int64_t lo, int64_t hi, const std::string& source,
                    const std::string& where);
// The same for a bare value (an array element); `what` names it.
int64_t JsonIntegerValue(const nlohmann::json& v, int64_t lo, int64_t hi, const std::string& source,
                         const std::string& what);
// j[key] as a finite number in [lo, hi].
double JsonNumber(const nlohmann::json& j, const char* key, double lo, double hi, const std::string& source,
                  const std::string& where);

// j.dump(indent) where strings that are not valid UTF-8 (a file name, a script read from a
// non-UTF-8 file) have their bad bytes replaced by U+FFFD instead of throwing type_error.316.
std::string DumpJson(const nlohmann::json& j, int indent = 2);

// An array to fill into a dumped document: `count` elements, element(k) the k-th.
struct JsonArrayFill {
  std::string key;
  size_t count = 0;
  std::function<nlohmann::json(size_t)> element;  // called in parallel
};
// DumpJson(doc) with each array of `fills` filled in: the array must be in `doc` as an empty array
// under its key, and `"key": []` must occur once in the dump. Its elements are dumped compactly,
// one a line, in parallel (hundreds of thousands of cuts: as one document they would take seconds
// to build and dump); parsed, the text is the document with those arrays filled.
std::string DumpJsonFilled(const nlohmann::json& doc, const std::vector<JsonArrayFill>& fills);

// Receives a document's text piece by piece, in order.
using TextSink = std::function<void(std::string_view)>;
// DumpJsonFilled's text handed to `write` piece by piece instead of returned: the arrays' elements
// are made in parallel a bounded batch at a time, so a document of millions of elements is
// written in a few MB of memory (a motion graph of a shoot day: gigabytes of JSON).
void WriteJsonFilled(const nlohmann::json& doc, const std::vector<JsonArrayFill>& fills, const TextSink& write);

// Writes the text `produce` hands its sink to the file `path` (a staged output's temporary path,
// core/io/output_set.h); throws sbmpd::Error naming `name` (the final path) when the file cannot
// be created or a write fails (disk full).
void WriteTextFile(const std::filesystem::path& path, const std::string& name,
                   const std::function<void(const TextSink&)>& produce);

}  // namespace sbmpd
