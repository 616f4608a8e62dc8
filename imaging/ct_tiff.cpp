// The TIFF tag walker (ct_headers.h): voxel size and strip layout of a TIFF file, read by hand
// because ITK hides the tags and libtiff cannot be linked here. No ITK.
#include <bit>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <map>
#include <unordered_set>
#include <sstream>

#include "imaging/ct_headers.h"

namespace fs = std::filesystem;

namespace pbpm::ctio {

// Voxel size from the first page: the ImageJ description ("unit=", "spacing=") or XResolution
// with ResolutionUnit inch/cm; 72 and 96 dpi are writer defaults, not a calibration. Walks the
// whole page chain, so a truncated file is reported instead of being read short (libtiff just
// drops the pages it cannot find).
TiffInfo scanTiff(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  const std::uint64_t fileSize = fs::file_size(path);
  auto readAt = [&](std::uint64_t off, std::uint64_t n) {
    std::vector<unsigned char> b;
    if (off > fileSize || n > fileSize - off) return b;  // past the end: empty
    b.resize(std::size_t(n));
    in.seekg(std::streamoff(off));
    in.read(reinterpret_cast<char*>(b.data()), std::streamsize(n));
    return b;
  };
  TiffInfo info;
  auto hdr = readAt(0, 16);
  if (hdr.size() < 16 || (hdr[0] != 'I' && hdr[0] != 'M')) return info.plain = false, info;  // ITK says why
  const bool le = hdr[0] == 'I';
  info.swap = le != (std::endian::native == std::endian::little);
  auto uint = [le](const unsigned char* p, int n) {
    std::uint64_t v = 0;
    for (int i = 0; i < n; ++i) v |= std::uint64_t(p[le ? i : n - 1 - i]) << (8 * i);
    return v;
  };
  const bool big = uint(&hdr[2], 2) == 43;  // BigTIFF
  const int offBytes = big ? 8 : 4, entryBytes = big ? 20 : 12;
  double xres = 0, yres = 0;
  int unit = 0;
  std::string desc;
  auto truncated = [&](const std::string& what) {
    fail(path, "is truncated or damaged: " + what + " of page " + std::to_string(info.pages + 1) +
                   " lies past the end of the file (" + std::to_string(fileSize) + " bytes)");
  };
  std::unordered_set<std::uint64_t> seen;  // directory offsets: one seen twice is a loop
  for (std::uint64_t ifd = uint(&hdr[big ? 8 : 4], offBytes); ifd != 0; ++info.pages) {
    if (!seen.insert(ifd).second) fail(path, "has a loop in its page list; expected a valid TIFF");
    const auto cnt = readAt(ifd, big ? 8 : 2);
    if (cnt.empty()) truncated("the directory");
    const std::uint64_t n = uint(cnt.data(), int(cnt.size()));
    const auto entries = readAt(ifd + cnt.size(), n * entryBytes + offBytes);
    if (entries.empty()) truncated("the directory");
    std::vector<std::uint64_t> offsets, counts;
    // TIFF defaults; 254 NewSubfileType: bit 0 reduced image, bit 1 page of many (ITK sets it), bit 2 mask
    std::map<std::uint64_t, std::uint64_t> tags{{259, 1}, {262, 1}, {277, 1}, {339, 1}};
    for (std::size_t o = 0; o + entryBytes <= n * entryBytes; o += entryBytes) {
      const unsigned char* e = &entries[o];
      const auto tag = uint(e, 2), type = uint(e + 2, 2), count = uint(e + 4, offBytes);
      const unsigned char* val = e + 4 + offBytes;
      auto payload = [&](std::uint64_t bytes) {
        return bytes <= std::uint64_t(offBytes) ? std::vector<unsigned char>(val, val + bytes) : readAt(uint(val, offBytes), bytes);
      };
      const int sz = type == 3 ? 2 : type == 4 ? 4 : type == 16 ? 8 : 0;  // SHORT, LONG, LONG8
      if (tag == 273 || tag == 279 || tag == 324 || tag == 325) {        // strip/tile offsets, byte counts
        const auto d = sz ? payload(count * sz) : std::vector<unsigned char>();
        if (sz && d.size() != count * sz) truncated("the strip table");
        auto& dst = (tag == 273 || tag == 324) ? offsets : counts;
        for (std::size_t i = 0; i + sz <= d.size() && sz; i += sz) dst.push_back(uint(&d[i], sz));
        if (tag >= 324) info.plain = false;  // tiles
      } else if (sz && count == 1) {
        tags[tag] = uint(val, sz);
      } else if (tag == 258 && sz && count > 1) {
        info.plain = false;  // several samples per pixel
      }
      if (info.pages > 0) continue;
      if ((tag == 282 || tag == 283) && type == 5) {
        const auto r = payload(8);
        if (r.size() == 8 && uint(&r[4], 4) != 0) (tag == 282 ? xres : yres) = double(uint(&r[0], 4)) / double(uint(&r[4], 4));
      } else if (tag == 296 && type == 3) {
        unit = int(uint(val, 2));
      } else if (tag == 270 && type == 2 && count < (1u << 20)) {
        const auto d = payload(count);
        desc.assign(d.begin(), d.end());
      }
    }
    std::uint64_t bytes = 0;
    for (std::size_t i = 0; i < offsets.size() && i < counts.size(); ++i) {
      if (offsets[i] > fileSize || counts[i] > fileSize - offsets[i]) truncated("the voxel data");
      info.strips.emplace_back(offsets[i], counts[i]);
      bytes += counts[i];
    }
    if (info.pages == 0) info.width = tags[256], info.height = tags[257], info.bits = tags[258], info.format = tags[339];
    info.plain = info.plain && tags[259] == 1 && tags[262] == 1 && tags[277] == 1 && (tags[254] & 5) == 0 &&
                 tags[256] == info.width && tags[257] == info.height && tags[258] == info.bits &&
                 tags[339] == info.format && bytes == info.width * info.height * (info.bits / 8);
    ifd = uint(&entries[std::size_t(n) * entryBytes], offBytes);
  }
  if (xres <= 0) return info;
  if (yres <= 0) yres = xres;
  // writers store the resolution as a float turned into a rational of 32-bit integers (ITK:
  // 12 um -> 4294967295/2029118 dpi), good to about 6 digits: round to that (11.99999 um -> 12)
  auto round6 = [](double v) {
    char b[32];
    std::snprintf(b, sizeof b, "%.5e", v);
    return std::atof(b);
  };
  if (desc.rfind("ImageJ=", 0) == 0) {  // ImageJ/Fiji: resolution in pixels per "unit"
    std::optional<double> u, zSpacing;
    std::istringstream lines(desc);
    for (std::string l; std::getline(lines, l);) {
      if (l.rfind("unit=", 0) == 0) u = unitMetres(l.substr(5));
      if (l.rfind("spacing=", 0) == 0) zSpacing = std::atof(l.c_str() + 8);
    }
    if (u) info.voxel = std::array<double, 3>{round6(*u / xres), round6(*u / yres), round6(zSpacing ? *zSpacing * *u : *u / xres)};
    return info;
  }
  if ((unit != 2 && unit != 3) || (unit == 2 && (xres == 72 || xres == 96) && yres == xres)) return info;
  const double per = unit == 2 ? 0.0254 : 0.01;
  info.voxel = std::array<double, 3>{round6(per / xres), round6(per / yres), round6(per / xres)};  // no z: cubic
  return info;
}

}  // namespace pbpm::ctio
