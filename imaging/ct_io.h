#pragma once
// Reading and writing CT volumes (docs/ct-input.md is the user-facing description).
//
// Inputs: a folder of TIFF slices, a printf pattern of TIFF slices ("scan/slice_%04d.tif"), a
// multi-page TIFF, NRRD (.nrrd/.nhdr), MetaImage (.mha/.mhd), NIfTI (.nii/.nii.gz) and headerless
// raw data with a RawSpec. Voxels are kept as uint8, uint16, int16 or float32; int8, (u)int32,
// (u)int64 and float64 are converted to float32. ITK does the decoding, but its headers stay in
// ct_io.cpp and ct_write.cpp so that users of this header compile fast (BUILD-NOTES.md).
//
// Every failure on load is a pbpm::InputError whose message names the file, the problem and what
// was expected.
#include <array>
#include <cstddef>
#include <optional>
#include <string>
#include <vector>

#include "common/progress.h"
#include "imaging/volume.h"

namespace pbpm {

// Layout of a headerless raw file. Storage is x fastest, then y, then z.
struct RawSpec {
  std::array<int, 3> dims{0, 0, 0};  // voxels along x, y, z (each > 0)
  std::string type;                  // "uint8", "uint16", "int16" or "float32"
  bool bigEndian = false;            // byte order of 16- and 32-bit voxels in the file
  std::size_t headerBytes = 0;       // bytes to skip before the first voxel
};

struct LoadOptions {
  // Voxel edge length in metres. Required when the file carries no voxel size (raw data, TIFF
  // without resolution tags, headers without spacing); when given it wins over the header.
  std::optional<double> voxelSize;
  // Set to read `path` as headerless raw data, whatever its extension.
  std::optional<RawSpec> raw;
  // Range of slice numbers (inclusive) for a printf pattern or a folder of slices; -1 = detect
  // the contiguous range present on disk.
  int first = -1, last = -1;
  // If set, human-readable notes about the load are appended here (not cleared first), e.g. that
  // voxelSize overrides a header voxel size more than 1 % different. Each note is one line that
  // starts with the file name, without a "note: " prefix or newline. The library prints nothing;
  // the app prints them.
  std::vector<std::string>* notes = nullptr;
};

// Loads a CT volume. `progress` (may be null) gets one stage per read, advanced per slice for
// TIFF stacks. The geometry has voxel_size in metres and origin = centre of voxel (0,0,0) in
// metres (the header's origin; direction cosines are ignored: the volume is kept in file order).
AnyVolume loadVolume(const std::string& path, const LoadOptions& options = {},
                     Progress* progress = nullptr);

// Writes `v` in the format given by the extension: .mha, .mhd (+ .raw next to it), .nrrd, .nii,
// .nii.gz, .tif/.tiff (one multi-page file). Spacing and origin are stored in millimetres (the
// ITK/medical convention that loadVolume assumes for these headers). The file appears only when
// complete (written to a temporary name, then renamed). Throws InputError on an unknown
// extension or an unwritable folder.
void writeVolume(const AnyVolume& v, const std::string& path);

// Parses a length with an optional unit into metres: "12um", "12 µm", "12e-6", "0.012mm",
// "1.2cm", "12 micron". A bare number is metres. Accepted units: m, cm, mm, um, µm, micron(s),
// nm. Throws InputError on anything else, on NaN/inf and on values <= 0; the message starts
// with `what` (the option name, e.g. "--voxel-size") and the text given.
double parseLength(const std::string& s, const std::string& what = "length");

}  // namespace pbpm
