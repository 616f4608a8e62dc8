#pragma once
// A scratch directory for a test program's files: <temp>/<prefix><pid>, made on first use and kept
// (so that a failed test leaves its files to look at).
#include <unistd.h>

#include <filesystem>
#include <string>

namespace pbpm::test {

inline std::filesystem::path scratchDir(const std::string& prefix) {
  std::filesystem::path p = std::filesystem::temp_directory_path() / (prefix + std::to_string(::getpid()));
  std::filesystem::create_directories(p);
  return p;
}

}  // namespace pbpm::test
