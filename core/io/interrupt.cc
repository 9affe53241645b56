#include "core/io/interrupt.h"

#include <limits.h>
#include <signal.h>
#include <unistd.h>

#include <atomic>
#include <cstring>

namespace sbmpd {
namespace {

// A fixed table, so the handler needs no allocation and no lock: state 0 = free, 1 = being
// filled or emptied by the program, 2 = live (the handler unlinks it).
struct Slot {
  std::atomic<int> state{0};
  char path[PATH_MAX];
};
Slot g_slots[TemporaryGuard::kMaxTemporaries];
std::atomic<bool> g_installed{false};

std::atomic<int> g_cooperative{0};     // live CooperativeInterrupt guards
std::atomic<bool> g_requested{false};  // InterruptRequested()
std::atomic<int> g_pending_signal{0};  // the signal that set it

void RemoveRegistered() {
  for (Slot& s : g_slots)
    if (s.state.load(std::memory_order_acquire) == 2) ::unlink(s.path);  // async-signal-safe
}

void EndBy(int sig) {
  RemoveRegistered();
  ::signal(sig, SIG_DFL);
  ::raise(sig);
}

void OnInterrupt(int sig) {
  if (g_cooperative.load(std::memory_order_acquire) > 0 && !g_requested.exchange(true)) {
    g_pending_signal.store(sig);
    return;  // the computation stops at its next check
  }
  EndBy(sig);
}

}  // namespace

void RemoveTemporariesOnInterrupt() {
  if (g_installed.exchange(true)) return;
  struct sigaction sa;
  std::memset(&sa, 0, sizeof sa);
  sa.sa_handler = OnInterrupt;
  sigemptyset(&sa.sa_mask);
  for (int sig : {SIGINT, SIGTERM, SIGHUP}) {
    struct sigaction old;
    // A signal the parent set to be ignored (nohup, a background job) stays ignored.
    if (::sigaction(sig, nullptr, &old) == 0 && old.sa_handler == SIG_IGN) continue;
    ::sigaction(sig, &sa, nullptr);
  }
}

CooperativeInterrupt::CooperativeInterrupt() { g_cooperative.fetch_add(1); }
CooperativeInterrupt::~CooperativeInterrupt() { g_cooperative.fetch_sub(1); }

std::atomic<bool>& InterruptRequested() { return g_requested; }

void EndByPendingInterrupt() {
  if (!g_requested.load()) return;
  const int sig = g_pending_signal.load();
  EndBy(sig > 0 ? sig : SIGINT);
}

TemporaryGuard::TemporaryGuard(const std::filesystem::path& path) {
  const std::string s = path.string();
  if (s.size() >= PATH_MAX) return;
  for (int i = 0; i < kMaxTemporaries; ++i) {
    int expected = 0;
    if (!g_slots[i].state.compare_exchange_strong(expected, 1, std::memory_order_acq_rel)) continue;
    std::memcpy(g_slots[i].path, s.c_str(), s.size() + 1);
    g_slots[i].state.store(2, std::memory_order_release);
    slot_ = i;
    return;
  }
}

void TemporaryGuard::Release() {
  if (slot_ < 0) return;
  g_slots[slot_].state.store(0, std::memory_order_release);
  slot_ = -1;
}

int RegisteredTemporaries() {
  int n = 0;
  for (const Slot& s : g_slots) n += s.state.load(std::memory_order_acquire) == 2;
  return n;
}

}  // namespace sbmpd
