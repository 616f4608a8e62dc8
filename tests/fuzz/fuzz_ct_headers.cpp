// libFuzzer target: the CT header scanners PelletBPM checks before handing a file to ITK
// (imaging/ct_headers.h: MetaImage, NRRD, TIFF tags) on arbitrary bytes, written to a temporary
// file under each of the three extensions. Bad headers must end as InputError.
#include <unistd.h>

#include <cstddef>
#include <cstdint>
#include <cstdio>
#include <string>

#include "common/error.h"
#include "imaging/ct_headers.h"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string stem = "/tmp/pbpm-fuzz-ct-" + std::to_string(getpid());
  for (const char* ext : {".mha", ".nrrd", ".tif"}) {
    const std::string path = stem + ext;
    if (FILE* f = std::fopen(path.c_str(), "wb")) {
      std::fwrite(data, 1, size, f);
      std::fclose(f);
    }
    try {
      if (ext[1] == 'm') (void)pbpm::ctio::scanMetaHeader(path);
      else if (ext[1] == 'n') (void)pbpm::ctio::scanNrrdHeader(path);
      else (void)pbpm::ctio::scanTiff(path);
    } catch (const pbpm::InputError&) {
    }
    std::remove(path.c_str());
  }
  return 0;
}
