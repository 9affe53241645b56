#include "core/io/progress.h"

#include <cstdio>

namespace sbmpd {

Progress::Progress(std::string label, int64_t total, std::string unit, bool enabled)
    : label_(std::move(label)), unit_(std::move(unit)), total_(total), enabled_(enabled),
      start_(std::chrono::steady_clock::now()), last_print_(start_) {}

void Progress::Add(int64_t n) {
  std::lock_guard<std::mutex> lock(mutex_);
  done_ += n;
  const auto now = std::chrono::steady_clock::now();
  if (now - last_print_ > std::chrono::milliseconds(500)) {
    last_print_ = now;
    Print(false);
  }
}

void Progress::Finish() {
  std::lock_guard<std::mutex> lock(mutex_);
  Print(true);
}

void Progress::Print(bool final_line) {
  if (!enabled_) return;
  const double secs = std::chrono::duration<double>(std::chrono::steady_clock::now() - start_).count();
  const double rate = secs > 0 ? done_ / secs : 0.0;
  const double pct = total_ > 0 ? 100.0 * done_ / total_ : 100.0;
  // Rates in the millions print as "12.3M"; before the end, the ETA at the mean rate so far.
  char rate_text[32];
  if (rate >= 1e6) std::snprintf(rate_text, sizeof rate_text, "%.1fM", rate / 1e6);
  else std::snprintf(rate_text, sizeof rate_text, "%.0f", rate);
  char eta[48] = "";
  if (!final_line && rate > 0 && total_ > done_)
    std::snprintf(eta, sizeof eta, ", ETA %.0f s", static_cast<double>(total_ - done_) / rate);
  std::fprintf(stderr, "%s: %lld/%lld %s (%.0f%%), %s %s/s%s%s\n", label_.c_str(),
               static_cast<long long>(done_), static_cast<long long>(total_), unit_.c_str(), pct, rate_text,
               unit_.c_str(), eta, final_line ? ", done" : "");
}

}  // namespace sbmpd
