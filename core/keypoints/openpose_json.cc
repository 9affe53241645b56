#include "core/keypoints/openpose_json.h"

#include <fcntl.h>
#include <sys/stat.h>
#include <unistd.h>

#include <cerrno>
#include <cmath>
#include <cstring>
#include <cstdio>

#include <simdjson.h>

#include "core/io/error.h"
#include "core/io/input_file.h"
#include "core/io/limits.h"

namespace sbmpd {
namespace {

// Thread-local parser: simdjson parsers reuse their buffers across documents.
simdjson::dom::parser& ThreadParser() {
  thread_local simdjson::dom::parser parser;
  return parser;
}

std::vector<PersonKeypoints> ParseElement(simdjson::dom::element doc, const std::string& source, int n) {
  simdjson::dom::array people;
  if (doc["people"].get_array().get(people) != simdjson::SUCCESS) {
    throw Error(source, "no \"people\" array (not an OpenPose keypoint file?)");
  }
  std::vector<PersonKeypoints> out;
  int index = 0;
  for (simdjson::dom::element person : people) {
    ++index;
    simdjson::dom::object obj;
    if (person.get_object().get(obj) != simdjson::SUCCESS) {
      throw Error(source, "people[" + std::to_string(index - 1) + "] is not an object");
    }
    simdjson::dom::array kp;
    bool found = obj["pose_keypoints_2d"].get_array().get(kp) == simdjson::SUCCESS ||
                 obj["pose_keypoints"].get_array().get(kp) == simdjson::SUCCESS;
    if (!found || kp.size() == 0) continue;  // {} or [] : nothing detected for this entry
    if (kp.size() != static_cast<size_t>(3 * n)) {
      throw Error(source, "people[" + std::to_string(index - 1) + "]: " + std::to_string(kp.size()) +
                              " keypoint values, expected " + std::to_string(3 * n) + " (" +
                              std::to_string(n) + " keypoints x (x, y, confidence))");
    }
    PersonKeypoints p(static_cast<size_t>(n));
    size_t i = 0;
    for (simdjson::dom::element v : kp) {
      double d;
      if (v.get_double().get(d) != simdjson::SUCCESS) {
        // Integers are numbers too.
        int64_t iv;
        uint64_t uv;
        if (v.get_int64().get(iv) == simdjson::SUCCESS) d = static_cast<double>(iv);
        else if (v.get_uint64().get(uv) == simdjson::SUCCESS) d = static_cast<double>(uv);
        else throw Error(source, "people[" + std::to_string(index - 1) + "]: keypoint value " + std::to_string(i) + " is not a number");
      }
      Keypoint2D& k = p[i / 3];
      switch (i % 3) {
        case 0: k.pixel.x() = d; break;
        case 1: k.pixel.y() = d; break;
        default:
          if (!(d >= 0.0) || !std::isfinite(d)) {
            throw Error(source, "people[" + std::to_string(index - 1) + "]: keypoint " + std::to_string(i / 3) + " has invalid confidence");
          }
          k.confidence = d;
      }
      ++i;
    }
    out.push_back(std::move(p));
  }
  return out;
}

}  // namespace

std::vector<PersonKeypoints> ParseOpenPoseJson(std::string_view json, const std::string& source, int n) {
  simdjson::padded_string padded(json);
  simdjson::dom::element doc;
  const auto err = ThreadParser().parse(padded).get(doc);
  if (err) throw Error(source, std::string("invalid JSON: ") + simdjson::error_message(err));
  return ParseElement(doc, source, n);
}

std::vector<PersonKeypoints> ReadOpenPoseJson(const std::filesystem::path& path, int n) {
  // Hot path (53 files per frame): one open/read/close into a reused, padded thread-local
  // buffer, instead of padded_string::load's stdio calls and a fresh allocation per file.
  thread_local std::vector<char> buffer(1 << 16);
  const int fd = ::open(path.c_str(), O_RDONLY | O_CLOEXEC);
  if (fd < 0) throw Error(path.string(), std::string("cannot read: ") + std::strerror(errno));
  struct stat st {};
  if (::fstat(fd, &st) == 0 && S_ISDIR(st.st_mode)) {
    ::close(fd);
    throw Error(path.string(), "is a folder, expected a keypoint file");
  }
  size_t size = 0;
  for (;;) {
    if (buffer.size() - size < simdjson::SIMDJSON_PADDING + 4096) buffer.resize(buffer.size() * 2);
    const ssize_t got = ::read(fd, buffer.data() + size, buffer.size() - size - simdjson::SIMDJSON_PADDING);
    if (got < 0) {
      if (errno == EINTR) continue;
      const int e = errno;
      ::close(fd);
      throw Error(path.string(), std::string("read failed: ") + std::strerror(e));
    }
    if (got == 0) break;
    size += static_cast<size_t>(got);
    if (static_cast<int64_t>(size) > kMaxKeypointFileBytes) {
      ::close(fd);
      throw Error(path.string(), "larger than the " + ByteSize(kMaxKeypointFileBytes) +
                                     " limit for one keypoint file (docs/limits.md)");
    }
  }
  ::close(fd);
  simdjson::dom::element doc;
  const auto err = ThreadParser().parse(reinterpret_cast<const uint8_t*>(buffer.data()), size, false).get(doc);
  if (err) throw Error(path.string(), std::string("invalid JSON: ") + simdjson::error_message(err));
  return ParseElement(doc, path.string(), n);
}

int MostConfidentPerson(const std::vector<PersonKeypoints>& people) {
  int best = -1;
  double best_mean = -1.0;
  for (size_t i = 0; i < people.size(); ++i) {
    double sum = 0;
    for (const auto& k : people[i]) sum += k.confidence;
    const double mean = people[i].empty() ? 0.0 : sum / people[i].size();
    if (mean > best_mean) {
      best_mean = mean;
      best = static_cast<int>(i);
    }
  }
  return best;
}

std::string EncodeOpenPoseJson(const std::vector<PersonKeypoints>& people) {
  std::string out = "{\"version\":1.3,\"people\":[";
  char buf[96];
  for (size_t i = 0; i < people.size(); ++i) {
    if (i) out += ",";
    out += "{\"person_id\":[-1],\"pose_keypoints_2d\":[";
    for (size_t k = 0; k < people[i].size(); ++k) {
      const auto& kp = people[i][k];
      std::snprintf(buf, sizeof buf, "%s%.6f,%.6f,%.6f", k ? "," : "", kp.pixel.x(), kp.pixel.y(), kp.confidence);
      out += buf;
    }
    out += "]}";
  }
  out += "]}\n";
  return out;
}

long long FrameNumberFromFileName(const std::string& file_name) {
  std::string stem = file_name;
  const size_t dot = stem.rfind(".json");
  if (dot != std::string::npos) stem = stem.substr(0, dot);
  const size_t kp = stem.rfind("_keypoints");
  if (kp != std::string::npos && kp + 10 == stem.size()) stem = stem.substr(0, kp);
  long long end = static_cast<long long>(stem.size()) - 1;
  while (end >= 0 && !std::isdigit(static_cast<unsigned char>(stem[end]))) --end;
  if (end < 0) return -1;
  long long begin = end;
  while (begin > 0 && std::isdigit(static_cast<unsigned char>(stem[begin - 1]))) --begin;
  const std::string digits = stem.substr(begin, end - begin + 1);
  if (digits.size() > 18) return -1;
  return std::stoll(digits);
}

}  // namespace sbmpd
