// libFuzzer target: the CT header scanners PelletBPM checks before handing a file to ITK
// (imaging/ct_headers.h: MetaImage, NRRD, TIFF tags) on arbitrary bytes, written to a temporary
// file under each of the three extensions. Bad headers must end as InputError.
#include <cstddef>
#include <cstdint>
#include <string>

#include "common/error.h"
#include "imaging/ct_headers.h"
#include "input_file.h"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  for (const char* ext : {".mha", ".nrrd", ".tif"}) {
    const pbpm::fuzz::InputFile in(data, size, ext);
    try {
      if (ext[1] == 'm') (void)pbpm::ctio::scanMetaHeader(in.path());
      else if (ext[1] == 'n') (void)pbpm::ctio::scanNrrdHeader(in.path());
      else (void)pbpm::ctio::scanTiff(in.path());
    } catch (const pbpm::InputError&) {
    }
  }
  return 0;
}
