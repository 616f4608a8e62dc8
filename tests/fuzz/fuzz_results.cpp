// libFuzzer target: the results.h5 snapshot reader (analysis/model_state.h: porecompare and the compression hand-over) on
// arbitrary bytes written to a temporary file. Bad files must end as InputError; a crash, a hang,
// an unbounded allocation or a sanitizer report is a finding (in our code or in HDF5's).
#include <cstddef>
#include <cstdint>
#include <string>

#include "analysis/model_state.h"
#include "common/error.h"
#include "input_file.h"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const pbpm::fuzz::InputFile in(data, size, ".h5");
  try {
    (void)pbpm::readResultsState(in.path(), "last");
    (void)pbpm::readHistory(in.path(), {"time", "wall0_displacement"});
  } catch (const pbpm::InputError&) {
  }
  return 0;
}
