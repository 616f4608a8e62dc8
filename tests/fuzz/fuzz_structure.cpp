// libFuzzer target: the structure.h5 reader (structure/structure_io.h) and validateStructure on
// arbitrary bytes written to a temporary file. Bad files must end as InputError; a crash, a hang,
// an unbounded allocation or a sanitizer report is a finding (in our code or in HDF5's).
#include <cstddef>
#include <cstdint>
#include <string>

#include "common/error.h"
#include "input_file.h"
#include "structure/structure_io.h"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const pbpm::fuzz::InputFile in(data, size, ".h5");
  try {
    (void)pbpm::readStructure(in.path());
  } catch (const pbpm::InputError&) {
  }
  return 0;
}
