// libFuzzer target: the results.h5 snapshot reader (analysis/model_state.h: porecompare and the compression hand-over) on
// arbitrary bytes written to a temporary file. Bad files must end as InputError; a crash, a hang,
// an unbounded allocation or a sanitizer report is a finding (in our code or in HDF5's).
#include <unistd.h>

#include <cstddef>
#include <cstdint>
#include <cstdio>
#include <string>

#include "common/error.h"
#include "analysis/model_state.h"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string path = "/tmp/pbpm-fuzz-results-" + std::to_string(getpid()) + ".h5";
  if (FILE* f = std::fopen(path.c_str(), "wb")) {
    std::fwrite(data, 1, size, f);
    std::fclose(f);
  }
  try {
    (void)pbpm::readResultsState(path, "last");
    (void)pbpm::readHistory(path, {"time", "wall0_displacement"});
  } catch (const pbpm::InputError&) {
  }
  std::remove(path.c_str());
  return 0;
}
