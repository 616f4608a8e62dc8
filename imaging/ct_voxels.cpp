// Voxel buffers and checks of CT volume input (ct_headers.h): allocation, byte swapping,
// headerless raw data, the choice of voxel size, and the finite-value check. No ITK.
#include <algorithm>
#include <bit>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <fstream>
#include <map>

#include "common/error.h"
#include "common/memory.h"
#include "imaging/ct_headers.h"
#include "imaging/ct_io.h"

namespace fs = std::filesystem;

namespace pbpm::ctio {

void requireFitsInMemory(const std::string& path, const std::array<long long, 3>& dims, std::size_t bytesPerVoxel) {
  char b[120];
  std::snprintf(b, sizeof b, "%lld x %lld x %lld voxels of %zu bytes", dims[0], dims[1], dims[2], bytesPerVoxel);
  pbpm::requireFitsInMemory(double(dims[0]) * double(dims[1]) * double(dims[2]) * double(bytesPerVoxel),
                            path + ": " + b + " (wrong dimensions in the header?)");
}

AnyVolume allocate(int typeIndex, const GridGeometry& g, const std::string& path) {
  requireFitsInMemory(path, {g.dims[0], g.dims[1], g.dims[2]}, typeIndex == 0 ? 1 : typeIndex == 3 ? 4 : 2);
  try {
    switch (typeIndex) {
      case 0: return Volume<std::uint8_t>{g, std::vector<std::uint8_t>(g.count())};
      case 1: return Volume<std::uint16_t>{g, std::vector<std::uint16_t>(g.count())};
      case 2: return Volume<std::int16_t>{g, std::vector<std::int16_t>(g.count())};
      default: return Volume<float>{g, std::vector<float>(g.count())};
    }
  } catch (const std::bad_alloc&) {
    fail(path, "cannot allocate " + std::to_string(g.dims[0]) + " x " + std::to_string(g.dims[1]) +
                   " x " + std::to_string(g.dims[2]) + " voxels; expected a volume that fits in memory");
  }
}

void* dataOf(AnyVolume& v) {
  return std::visit([](auto& x) -> void* { return x.data.data(); }, v);
}
std::size_t voxelBytes(const AnyVolume& v) {
  return std::visit([](const auto& x) { return sizeof(x.data[0]); }, v);
}

// Reverses the byte order of `n` values of `size` bytes.
void swapBytes(void* data, std::size_t size, std::size_t n) {
  auto* p = static_cast<unsigned char*>(data);
  if (size == 2) {
    for (std::size_t i = 0; i < n; ++i, p += 2) std::swap(p[0], p[1]);
  } else if (size == 4) {
    for (std::size_t i = 0; i < n; ++i, p += 4) {
      std::uint32_t w;
      std::memcpy(&w, p, 4);
      w = __builtin_bswap32(w);
      std::memcpy(p, &w, 4);
    }
  } else if (size > 1) {
    for (std::size_t i = 0; i < n; ++i) std::reverse(p + i * size, p + (i + 1) * size);
  }
}

// Raw data: read in chunks straight into the volume, swapping bytes if the file's order differs.
AnyVolume readRaw(const std::string& path, const RawSpec& r, Progress* progress) {
  static const std::map<std::string, int> types{{"uint8", 0}, {"uint16", 1}, {"int16", 2}, {"float32", 3}};
  const auto t = types.find(r.type);
  if (t == types.end()) fail(path, "raw voxel type '" + r.type + "' is unknown; expected uint8, uint16, int16 or float32");
  for (int d = 0; d < 3; ++d)
    if (r.dims[d] <= 0)
      fail(path, "raw dimensions " + std::to_string(r.dims[0]) + " x " + std::to_string(r.dims[1]) + " x " +
                     std::to_string(r.dims[2]) + " are invalid; expected three numbers > 0");
  GridGeometry g;
  g.dims = r.dims;
  const std::size_t bytesPer = t->second == 0 ? 1 : t->second == 3 ? 4 : 2;
  const std::uintmax_t need = std::uintmax_t(g.count()) * bytesPer + r.headerBytes;
  const std::uintmax_t size = fs::file_size(path);
  if (size != need)
    fail(path, "is " + std::to_string(size) + " bytes; " + std::to_string(r.dims[0]) + " x " + std::to_string(r.dims[1]) +
                   " x " + std::to_string(r.dims[2]) + " " + r.type + " voxels after a " + std::to_string(r.headerBytes) +
                   "-byte header need " + std::to_string(need) + (size < need ? " (truncated file or wrong dimensions)" : " (wrong dimensions, type or header size)"));
  AnyVolume v = allocate(t->second, g, path);
  std::ifstream in(path, std::ios::binary);
  in.seekg(std::streamoff(r.headerBytes));
  char* dst = static_cast<char*>(dataOf(v));
  const std::size_t sliceBytes = std::size_t(g.dims[0]) * g.dims[1] * bytesPer;
  if (progress) progress->stage("read " + fs::path(path).filename().string(), std::size_t(g.dims[2]));
  for (int k = 0; k < g.dims[2]; ++k) {
    if (!in.read(dst + k * sliceBytes, std::streamsize(sliceBytes))) fail(path, "read error at slice " + std::to_string(k));
    if (progress) progress->advance(1);
  }
  if (r.bigEndian != (std::endian::native == std::endian::big)) swapBytes(dst, bytesPer, g.count());
  return v;
}

// ---- voxel size and checks ------------------------------------------------------------------
namespace {
std::string mm(double m) {
  char b[32];
  std::snprintf(b, sizeof b, "%.6g", m * 1e3);
  return b;
}
}  // namespace

// Picks the voxel size (m): the option wins; else the header's (isotropic); else an error.
double chooseVoxelSize(const std::string& path, const std::optional<std::array<double, 3>>& header, int axes,
                       const std::optional<double>& option, std::vector<std::string>* notes) {
  if (option) {
    if (!std::isfinite(*option) || *option <= 0)
      fail(path, "voxel size " + mm(*option) + " mm is invalid; expected a finite length > 0");
    if (header && std::abs((*header)[0] - *option) > 0.01 * *option && notes)
      notes->push_back(path + ": the header says " + mm((*header)[0]) + " mm voxels; using the given " + mm(*option) + " mm");
    return *option;
  }
  if (!header) fail(path, "no voxel size in the header; give --voxel-size");
  const auto& s = *header;
  for (int d = 0; d < axes; ++d)
    if (!std::isfinite(s[d]) || s[d] <= 0) fail(path, "header voxel size " + mm(s[d]) + " mm is invalid; give --voxel-size");
  for (int d = 1; d < axes; ++d)
    if (std::abs(s[d] - s[0]) > 1e-6 * std::max(s[d], s[0]))
      fail(path, "anisotropic voxels " + mm(s[0]) + " x " + mm(s[1]) + (axes > 2 ? " x " + mm(s[2]) : "") +
                     " mm in the header; expected isotropic voxels (resample the volume, or give --voxel-size to override)");
  return s[0];
}

void requireFinite(const AnyVolume& v, const std::string& path) {
  const auto* f = std::get_if<Volume<float>>(&v);
  if (!f) return;
  std::size_t bad = 0, firstBad = 0;
  for (std::size_t i = f->data.size(); i-- > 0;)
    if (!std::isfinite(f->data[i])) ++bad, firstBad = i;
  if (bad == 0) return;
  const auto& d = f->geom.dims;
  const std::size_t i = firstBad % d[0], j = (firstBad / d[0]) % d[1], k = firstBad / (std::size_t(d[0]) * d[1]);
  fail(path, std::to_string(bad) + " voxels are NaN or infinite (the first at voxel (" + std::to_string(i) + ", " +
                 std::to_string(j) + ", " + std::to_string(k) + ")); expected finite grey values");
}

}  // namespace pbpm::ctio
