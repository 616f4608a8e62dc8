#pragma once
// Pieces shared by the mechanical and the transport run loops of bpm-run (run.cpp, run_thermal.cpp).
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <stdexcept>
#include <string>

#include "common/atomic_file.h"

namespace pbpm::runutil {

inline void writeText(const std::filesystem::path& path, const std::string& text) {
  AtomicOutput out(path);
  {
    std::ofstream f(out.tmp(), std::ios::binary);
    f << text;
    f.close();
    if (!f) throw std::runtime_error(path.string() + ": write failed");
  }
  out.commit();
}

// Interval due: step multiple, or the time crossed a multiple of the interval in the last step.
inline bool due(std::uint64_t everySteps, double everyTime, std::uint64_t step, double t, double tPrev) {
  if (everySteps && step % everySteps == 0) return true;
  return everyTime > 0 && std::floor(t / everyTime) > std::floor(tPrev / everyTime);
}

inline std::string fmt(const char* f, double v) {
  char b[64];
  std::snprintf(b, sizeof b, f, v);
  return b;
}

}  // namespace pbpm::runutil
