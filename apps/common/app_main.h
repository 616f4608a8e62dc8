#pragma once
// The parts of main() every PelletBPM program shares: argument parsing with the exit-code contract
// of DESIGN.md (0 for --help, 2 for a usage error), the worker-thread limit, and running the
// program's work with InputError -> exit 2 (its message names file, field and expectation) and any
// other exception -> exit 1.
#include <CLI/CLI.hpp>
#include <tbb/global_control.h>

#include <cstdio>
#include <cstdlib>
#include <exception>
#include <memory>

#include "common/atomic_file.h"
#include "common/error.h"
#include "common/progress.h"

namespace pbpm::app {

// Parses the command line: true to go on; false with `exitCode` set when the program must stop.
inline bool parseCommandLine(CLI::App& cli, int argc, char** argv, int& exitCode) {
  try {
    cli.parse(argc, argv);
    return true;
  } catch (const CLI::ParseError& e) {
    exitCode = cli.exit(e) == 0 ? kExitOk : kExitBadInput;
    return false;
  }
}

// --force: outputs may replace existing files (without it an existing output is exit 2, before any
// work is done). addForceFlag before parsing, applyForce after it.
inline bool gForce = false;
inline void addForceFlag(CLI::App& cli) {
  cli.add_flag("--force", gForce, "replace existing output files (default: refuse, exit 2)");
}
inline void applyForce() { setOverwriteExisting(gForce); }

// Limits TBB to `threads` workers while the result lives (0: all cores).
inline std::unique_ptr<tbb::global_control> limitThreads(int threads) {
  if (threads <= 0) return nullptr;
  return std::make_unique<tbb::global_control>(tbb::global_control::max_allowed_parallelism, threads);
}

// Installs the SIGINT/SIGTERM handlers (common/progress.h) and runs body(), which returns the exit
// code; maps the exceptions that escape it to the contract's codes.
template <class F>
int runProgram(const char* program, F&& body) {
  Progress::installSignalHandlers();
  try {
    return body();
  } catch (const OutputError& e) {
    // An output that could not be written (disk full): the temporaries are gone (unwinding removed
    // them). Exit without the exit handlers: HDF5's (registered by its C++ library before main)
    // flushes files still open and crashes (SIGSEGV in H5F__close_cb) on one whose close failed.
    std::fprintf(stderr, "%s: error: %s\n", program, e.what());
    std::fflush(nullptr);
    std::_Exit(kExitBadInput);
  } catch (const InputError& e) {
    std::fprintf(stderr, "%s: error: %s\n", program, e.what());
    return kExitBadInput;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "%s: internal error: %s\n", program, e.what());
    return kExitInternal;
  }
}

}  // namespace pbpm::app
