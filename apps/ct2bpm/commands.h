#pragma once
// ct2bpm sub-commands. Each registers its options on a CLI11 sub-app and returns the function that
// runs it; main() maps InputError to exit code 2 and anything else to 1.
#include <CLI/CLI.hpp>

#include <functional>
#include <optional>
#include <string>

#include "imaging/bitmask.h"

namespace pbpm::app {

using Runner = std::function<void()>;

struct GlobalOptions {
  bool quiet = false;
  int threads = 0;  // 0 = all cores
};
extern GlobalOptions gGlobal;

Runner addPhantomCommand(CLI::App& app);
Runner addMaskCommand(CLI::App& app);
Runner addSurfaceCommand(CLI::App& app);
Runner addBuildCommand(CLI::App& app);
Runner addConductivityCommand(CLI::App& app);

// Where a solid mask comes from: a CT volume (load + binarize), a .vdb mask, or the built-in
// phantom when neither is given. Shared by `mask` and `surface`.
struct MaskSource {
  std::string ct, mask, voxelSize, rawType;
  std::string cylinder;  // "R,L": a solid cylinder along z instead of a CT (validation scenes)
  std::vector<int> rawDims;
  bool rawBigEndian = false;
  std::size_t rawHeader = 0;
  std::optional<double> threshold;
  bool poreAbove = false;
  std::size_t minSpeck = 0;
  bool sample = false;  // phantom: the small sample instead of the full default

  void addOptions(CLI::App& app, bool withMaskFile);
  struct Result {
    BitMask solid;
    std::string source;           // file name or "phantom(seed=...)"
    double threshold = 0;         // grey threshold used (NaN for a .vdb mask)
    std::string thresholdMethod;  // "otsu", "given", "vdb"
    std::size_t specksRemoved = 0, speckVoxelsRemoved = 0;
    double seconds[3] = {0, 0, 0};  // load, binarize, specks
  };
  Result load() const;
};

}  // namespace pbpm::app
