#pragma once
// Pieces shared by the mechanical and the transport run loops of bpm-run (run.cpp, run_thermal.cpp).
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <stdexcept>
#include <string>
#include <vector>

#include "common/atomic_file.h"
#include "solver/io/results_h5.h"
#include "solver/io/scene_toml.h"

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

// A continued run: the earlier run wrote a record and a snapshot where it stopped; off the
// schedule, they are left out of the continued series, so that it is the uninterrupted run's.
// Copies the scheduled snapshots of `from` (listed with `fields`) up to `step`.
inline void continueOutputs(const OutputSettings& out, double dt, std::uint64_t step, double t, HistoryTable& history,
                            ResultsWriter& writer, const std::string& from, const std::vector<std::string>& fields) {
  const auto scheduled = [dt](std::uint64_t every, double everyTime, std::uint64_t s, double ts) {
    return s == 0 || due(every, everyTime, s, ts, ts - dt);
  };
  if (history.rows() > 1 && history.column("step").back() == double(step) &&
      !scheduled(out.historyEverySteps, out.historyEveryTime, step, t))
    history.truncate(history.rows() - 1);
  writer.copySnapshots(
      from, step, [&](std::uint64_t s, double ts) { return scheduled(out.snapshotEverySteps, out.snapshotEveryTime, s, ts); },
      fields);
}

// The .xdmf and .history.csv next to results.h5, then results.h5 itself committed.
inline void commitResults(AtomicOutput& h5, const std::filesystem::path& outPath, const std::vector<SnapshotInfo>& snaps,
                          std::size_t particles, std::size_t bonds, const HistoryTable& history) {
  const std::filesystem::path dir = outPath.parent_path(), stem = outPath.stem();
  writeText(dir / (stem.string() + ".xdmf"), resultsXdmf(snaps, particles, bonds, outPath.filename().string()));
  writeText(dir / (stem.string() + ".history.csv"), historyCsv(history));
  h5.commit();
}

}  // namespace pbpm::runutil
