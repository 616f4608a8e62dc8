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

// The text written in full under the temporary name of `out` (committed by the caller).
inline void writeTmp(const AtomicOutput& out, const std::string& text) { out.write(text); }

inline void writeText(const std::filesystem::path& path, const std::string& text) { writeFileAtomically(path, text); }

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
// Copies the scheduled snapshots of `from` up to `step`.
inline void continueOutputs(const OutputSettings& out, double dt, std::uint64_t step, double t, HistoryTable& history,
                            ResultsWriter& writer, const std::string& from) {
  const auto scheduled = [dt](std::uint64_t every, double everyTime, std::uint64_t s, double ts) {
    return s == 0 || due(every, everyTime, s, ts, ts - dt);
  };
  if (history.rows() > 1 && history.column("step").back() == double(step) &&
      !scheduled(out.historyEverySteps, out.historyEveryTime, step, t))
    history.truncate(history.rows() - 1);
  writer.copySnapshots(
      from, step, [&](std::uint64_t s, double ts) { return scheduled(out.snapshotEverySteps, out.snapshotEveryTime, s, ts); });
}

// The .xdmf and .history.csv next to results.h5, then results.h5 itself committed.
inline void commitResults(AtomicOutput& h5, const std::filesystem::path& outPath, const std::vector<SnapshotInfo>& snaps,
                          std::size_t particles, std::size_t bonds, const HistoryTable& history) {
  // Sidecars written in full first, then the data file committed, then the sidecars: a failure in
  // between never leaves a sidecar whose data file is missing.
  const std::filesystem::path dir = outPath.parent_path(), stem = outPath.stem();
  AtomicOutput xdmf(dir / (stem.string() + ".xdmf")), csv(dir / (stem.string() + ".history.csv"));
  writeTmp(xdmf, resultsXdmf(snaps, particles, bonds, outPath.filename().string()));
  writeTmp(csv, historyCsv(history));
  h5.commit();
  xdmf.commit();
  csv.commit();
}

}  // namespace pbpm::runutil
