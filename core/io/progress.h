// Progress lines on stderr for long work: "label: done/total (pct%), rate unit/s, ETA s".
#pragma once

#include <chrono>
#include <cstdint>
#include <mutex>
#include <string>

namespace sbmpd {

class Progress {
 public:
  // total: units of work; unit: e.g. "frames". Quiet when `enabled` is false.
  Progress(std::string label, int64_t total, std::string unit, bool enabled = true);
  // Adds n finished units; prints at most every 0.5 s (thread-safe).
  void Add(int64_t n = 1);
  // Prints the final line with the overall rate.
  void Finish();

 private:
  void Print(bool final_line);
  std::string label_, unit_;
  int64_t total_, done_ = 0;
  bool enabled_;
  std::chrono::steady_clock::time_point start_, last_print_;
  std::mutex mutex_;
};

}  // namespace sbmpd
