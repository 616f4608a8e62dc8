#include "common/progress.h"

#include <algorithm>
#include <csignal>
#include <cstdio>

namespace pbpm {
namespace {
std::atomic<bool> gCancelled{false};
extern "C" void onSignal(int) { gCancelled.store(true); }
std::int64_t nowNs() {
  return std::chrono::duration_cast<std::chrono::nanoseconds>(
             std::chrono::steady_clock::now().time_since_epoch()).count();
}
}  // namespace

Progress::Progress(std::string task, bool quiet) : task_(std::move(task)), quiet_(quiet) {}
Progress::~Progress() {
  if (!stage_.empty()) done();
}

void Progress::stage(const std::string& name, std::uint64_t total) {
  if (!stage_.empty()) done();
  stage_ = name;
  total_ = total;
  done_ = 0;
  floor_ = 0.0;
  t0_ = std::chrono::steady_clock::now();
  lastPrintNs_ = nowNs();
}

void Progress::advance(std::uint64_t n) {
  done_.fetch_add(n, std::memory_order_relaxed);
  if (quiet_) return;
  std::int64_t now = nowNs(), last = lastPrintNs_.load(std::memory_order_relaxed);
  if (now - last > 500'000'000 && lastPrintNs_.compare_exchange_strong(last, now)) print(false);
}

void Progress::done() {
  if (stage_.empty()) return;
  if (!quiet_) print(true);
  stage_.clear();
}

void Progress::print(bool final) {
  double el = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0_).count();
  if (final) {
    std::fprintf(stderr, "\r[%s] %-28s done in %.2f s%20s\n", task_.c_str(), stage_.c_str(), el, "");
    return;
  }
  const double f = fraction();
  double eta = f > 1e-9 ? el * (1.0 - f) / f : 0.0;
  std::fprintf(stderr, "\r[%s] %-28s %5.1f %%  elapsed %6.1f s  ETA %6.1f s", task_.c_str(),
               stage_.c_str(), 100.0 * f, el, eta);
  std::fflush(stderr);
}

double Progress::fraction() const {
  const double units = total_ ? double(done_.load()) / double(total_) : 0.0;
  return std::min(1.0, std::max(units, floor_.load(std::memory_order_relaxed)));
}

bool Progress::cancelled() { return gCancelled.load(std::memory_order_relaxed); }
void Progress::setCancelled(bool v) { gCancelled.store(v); }
void Progress::installSignalHandlers() {
  std::signal(SIGINT, onSignal);
  std::signal(SIGTERM, onSignal);
}

}  // namespace pbpm
