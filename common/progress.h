#pragma once
// One progress and cancel interface for all three programs (STYLE.md, lesson 8).
//
// A Progress reports a fraction done with an ETA to stderr (at most a few times per second), and
// carries the cancel flag that SIGINT sets, so long loops can stop cleanly and write a checkpoint.
// Libraries take a `Progress*` that may be null; they never print on their own.
#include <atomic>
#include <chrono>
#include <cstdint>
#include <string>

namespace pbpm {

class Progress {
public:
  // quiet: report nothing (tests, benchmarks); the cancel flag still works.
  explicit Progress(std::string task, bool quiet = false);
  ~Progress();

  // Starts a new stage; `total` units of work (any unit). Ends the previous stage's line.
  void stage(const std::string& name, std::uint64_t total);
  // Adds `n` done units to the current stage (thread safe). Prints at most every 0.5 s.
  void advance(std::uint64_t n = 1);
  // Ends the current stage and prints its wall time.
  void done();
  // A lower bound of the fraction done that the caller knows better than the units (a run that
  // stops at a conversion criterion long before its end time): the printed fraction and ETA use
  // the larger of the two. Reset by stage().
  void setFractionFloor(double f) { floor_.store(f, std::memory_order_relaxed); }
  // The fraction done as printed (tests).
  double fraction() const;

  // True once SIGINT/SIGTERM has been received (see installSignalHandlers()).
  static bool cancelled();
  static void installSignalHandlers();
  // For tests: pretend a signal arrived (or reset).
  static void setCancelled(bool v);

private:
  void print(bool final);
  std::string task_, stage_;
  bool quiet_;
  std::atomic<std::uint64_t> done_{0};
  std::uint64_t total_{0};
  std::chrono::steady_clock::time_point t0_;
  std::atomic<std::int64_t> lastPrintNs_{0};
  std::atomic<double> floor_{0.0};
};

}  // namespace pbpm
