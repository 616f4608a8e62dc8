#pragma once
// Internal to pbpm_ct_io (not for users: include imaging/ct_io.h). The parts of CT volume I/O
// that need no ITK, so that ITK's headers stay in ct_io.cpp (readers) and ct_write.cpp (writers):
//   ct_headers.cpp  text helpers, unit names, MetaImage/NRRD header scanners, slice lists, zlib
//                   inflation, .mhd writer
//   ct_tiff.cpp     the TIFF tag walker
//   ct_voxels.cpp   voxel buffers, byte swapping, headerless raw data, voxel-size choice and checks
// Errors are pbpm::InputError whose message starts with the file name (see fail()).
#include <array>
#include <cstddef>
#include <cstdint>
#include <filesystem>
#include <optional>
#include <string>
#include <utility>
#include <vector>

#include "common/progress.h"
#include "imaging/volume.h"

namespace pbpm {
struct RawSpec;
}

namespace pbpm::ctio {

// ---- text helpers (ct_headers.cpp) ------------------------------------------------------------
// Throws InputError("<where>: <what>").
[[noreturn]] void fail(const std::string& where, const std::string& what);
std::string lower(std::string s);
std::string trim(const std::string& s);  // without leading/trailing blanks, tabs, CR, LF
// Lower-case extension, with ".nii.gz" as one extension.
std::string extensionOf(const std::filesystem::path& p);
// File name without extensionOf().
std::string baseName(const std::filesystem::path& p);
// Metres per unit of a length unit name (as users, NRRD and ImageJ write them); nullopt if unknown.
std::optional<double> unitMetres(const std::string& unit);

// ---- header inspection: does the header really carry a voxel size? (ct_headers.cpp) -----------
struct MetaHeader {
  bool hasSpacing = false;  // ElementSpacing or ElementSize present
  std::string dataFile;     // binary data in one file, whose size can be checked: its name
  std::uintmax_t dataOffset = 0;  // where the data starts in it (after HeaderSize)
  bool dataAtEnd = false;         // HeaderSize = -1: the data are the file's last bytes
  bool compressed = false;        // CompressedData = True (zlib): dataFile holds the stream
  bool msb = false;               // BinaryDataByteOrderMSB / ElementByteOrderMSB = True
};
// Also refuses (exit 2) what ITK's MetaImage reader would loop on or misread: NDims outside 2-4,
// DimSize not NDims positive integers, HeaderSize below -1.
MetaHeader scanMetaHeader(const std::string& path);

struct NrrdHeader {
  bool hasSpacing = false;  // "spacings" or "space directions" present
  std::string badSpacing;   // the "spacings" value when one of its entries is not a positive finite
                            // number (ITK reads nan as 1 mm): refused unless --voxel-size is given
  double unitM = 1e-3;      // "space units"/"units" if given, else mm (ITK/medical convention)
  std::string dataFile;     // raw-encoded data in one file, whose size can be checked: its name
  std::uintmax_t dataOffset = 0;
};
NrrdHeader scanNrrdHeader(const std::string& path);

// ---- TIFF tags (ct_tiff.cpp) ------------------------------------------------------------------
// What a TIFF file's tags say (read by hand: ITK hides them, and libtiff cannot be linked here).
struct TiffInfo {
  std::optional<std::array<double, 3>> voxel;  // m, x/y/z, when the tags give it
  // Every page is uncompressed strips of one grey sample (MinIsBlack) of the same size and
  // type: then the strips are read straight into the volume (ITK's reader memory-maps the file,
  // which doubles the resident memory of a multi-page read).
  bool plain = true;
  bool swap = false;  // file byte order differs from ours
  std::uint64_t width = 0, height = 0, bits = 0, format = 1, pages = 0;
  std::vector<std::pair<std::uint64_t, std::uint64_t>> strips;  // (offset, bytes), all pages in order
};
// Walks the whole page chain; throws on a truncated or damaged file. A file that is not TIFF
// gives plain = false (ITK then says why).
TiffInfo scanTiff(const std::string& path);

// ---- slice lists (ct_headers.cpp) -------------------------------------------------------------
// TIFF files of a folder sorted by the last number in their names, optionally cut to
// [first, last] (-1: open); the numbers must be consecutive.
std::vector<std::string> folderSlices(const std::string& dir, int first, int last);
// Files named by a printf pattern with one %d, %Nd or %0Nd, over [first, last] (-1: detect).
std::vector<std::string> patternSlices(const std::string& pattern, int first, int last);

// ---- compressed data (ct_headers.cpp) ---------------------------------------------------------
// Inflates the zlib or gzip stream that starts at `offset` of `file`: its first `need` bytes into
// `dst` (null with need = 0), and with `toEnd` on to the stream's end (the rest counted, not kept).
// `complete`: the stream ended, with a valid checksum, within what was inflated.
struct Inflated {
  std::uintmax_t bytes = 0;
  bool complete = false;
};
Inflated inflateFile(const std::string& file, std::uintmax_t offset, void* dst, std::size_t need, bool toEnd);

// ---- writing (ct_headers.cpp, ct_write.cpp) ---------------------------------------------------
// MetaImage header `target` (.mhd) with its data in <base>.raw next to it, both atomic.
void writeMhd(const AnyVolume& v, const std::filesystem::path& target);

// ---- voxel buffers, raw data, voxel size (ct_voxels.cpp) --------------------------------------
// A zeroed volume of AnyVolume alternative `typeIndex` (0 uint8, 1 uint16, 2 int16, else float);
// throws InputError naming `path` when it does not fit in memory.
AnyVolume allocate(int typeIndex, const GridGeometry& g, const std::string& path);
// Refuses (exit 2, with the estimate) a volume whose voxels would take more than 75 % of the
// machine's physical memory, before anything is allocated.
void requireFitsInMemory(const std::string& path, const std::array<long long, 3>& dims, std::size_t bytesPerVoxel);
void* dataOf(AnyVolume& v);
std::size_t voxelBytes(const AnyVolume& v);
// Reverses the byte order of `n` values of `size` bytes.
void swapBytes(void* data, std::size_t size, std::size_t n);
// Headerless raw data laid out as `r` (geometry: dims only).
AnyVolume readRaw(const std::string& path, const RawSpec& r, Progress* progress);
// Picks the voxel size (m): `option` wins (a note goes to `notes`, if given, when the header
// differs by more than 1 %); else the header's, which must be isotropic over `axes` axes; else
// an error.
double chooseVoxelSize(const std::string& path, const std::optional<std::array<double, 3>>& header, int axes,
                       const std::optional<double>& option, std::vector<std::string>* notes);
// Throws unless every voxel of a float volume is finite.
void requireFinite(const AnyVolume& v, const std::string& path);

}  // namespace pbpm::ctio
