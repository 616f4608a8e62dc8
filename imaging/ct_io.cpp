// CT volume I/O with ITK's ImageIO classes. We create the IO object for the format ourselves (no
// factory lookup, so ITK's "Could not create IO object" can't happen) and read straight into the
// std::vector of our volume: no second full copy for the common voxel types (ITK reads MetaImage
// and NRRD into our buffer; NIfTI voxels and plain TIFF strips are read here, because ITK's
// readers would copy or memory-map them). The voxel size is taken from a header only when the
// header really has it; ITK reports 1.0 otherwise, so each format's header is inspected here
// (MetaImage/NRRD text keys, NIfTI units, TIFF tags), and data sizes are checked against the
// header before reading, since several ITK readers return short data without an error.
//
// This file holds the ITK readers, then loadVolume; writeVolume is in ct_write.cpp (ITK's headers
// are included only in these two files). The ITK-free parts (text helpers, header scanners, the TIFF tag walker,
// slice lists, voxel buffers, raw data, the voxel-size choice, the .mhd writer) are in
// ct_headers.h (ct_headers.cpp, ct_tiff.cpp, ct_voxels.cpp).
#include "imaging/ct_io.h"

#include <itkImageIOBase.h>
#include <itkMetaDataObject.h>
#include <itkMetaImageIO.h>
#include <itkNiftiImageIO.h>
#include <itkNrrdImageIO.h>
#include <itkTIFFImageIO.h>
#include <tbb/parallel_for.h>
#include <zlib.h>

#include <algorithm>
#include <charconv>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <functional>

#include "common/error.h"
#include "imaging/ct_headers.h"
#include "imaging/ct_itk.h"

namespace fs = std::filesystem;

namespace pbpm {
using namespace ctio;
namespace {
using IOC = itk::IOComponentEnum;

// ---- voxel types --------------------------------------------------------------------------
int storedIndex(IOC c) {  // index in AnyVolume, or -1 for types converted to float32
  switch (c) {
    case IOC::UCHAR: return 0;
    case IOC::USHORT: return 1;
    case IOC::SHORT: return 2;
    case IOC::FLOAT: return 3;
    default: return -1;
  }
}

// Converts `n` voxels of ITK component type `c` at `src` to float.
void toFloat(IOC c, const void* src, float* dst, std::size_t n) {
  auto conv = [&](auto tag) {
    using S = decltype(tag);
    const S* s = static_cast<const S*>(src);
    for (std::size_t i = 0; i < n; ++i) dst[i] = static_cast<float>(s[i]);
  };
  switch (c) {
    case IOC::CHAR: conv(std::int8_t{}); break;
    case IOC::UINT: conv(std::uint32_t{}); break;
    case IOC::INT: conv(std::int32_t{}); break;
    case IOC::ULONG: case IOC::ULONGLONG: conv(std::uint64_t{}); break;
    case IOC::LONG: case IOC::LONGLONG: conv(std::int64_t{}); break;
    case IOC::DOUBLE: conv(double{}); break;
    default: throw std::logic_error("toFloat: unexpected component type");
  }
}

// ---- what an ITK ImageIO read gives us --------------------------------------------------------
struct Header {
  std::array<double, 3> spacing{1, 1, 1};  // ITK's spacing (header units; 1 when absent)
  std::array<double, 3> origin{0, 0, 0};   // ITK's origin (header units)
  double unitM = 1e-3;                      // metres per header unit
  bool hasSpacing = false;                  // the header really carries the spacing
  std::string badSpacing;                   // a header spacing that is not a voxel size: "<format> <key> '<value>'"
};

// Optional steps of a read: `check` runs after the header is read, `header` after that (it
// settles the voxel size, so a missing one fails before a long read); `read` may read the voxels
// (in the file's type) into the buffer itself and return true.
struct ReadHooks {
  std::function<void(itk::ImageIOBase&)> check;
  std::function<void(const Header&, const GridGeometry&)> header;
  std::function<bool(itk::ImageIOBase&, void*)> read;
};

// Reads the header with `io`, checks it (one component, 2-D or 3-D, dims > 0), fills `h` and
// returns the geometry. `fmt` names the format in messages.
GridGeometry openIO(itk::ImageIOBase& io, const std::string& path, const std::string& fmt, Header& h) {
  if (!io.CanReadFile(path.c_str())) fail(path, "is not a readable " + fmt + " file");
  io.SetFileName(path);
  try {
    io.ReadImageInformation();
  } catch (const itk::ExceptionObject& e) {
    fail(path, "cannot read the " + fmt + " header (" + itkMessage(e) + ")");
  }
  if (io.GetNumberOfComponents() != 1)
    fail(path, "has " + std::to_string(io.GetNumberOfComponents()) +
                   " components per voxel (colour or vector image); expected a grey-value image");
  const IOC ct = io.GetComponentType();
  if (ct == IOC::UNKNOWNCOMPONENTTYPE || ct == IOC::LDOUBLE)
    fail(path, "has voxel type " + io.GetComponentTypeAsString(ct) + "; expected 8/16/32/64-bit integers or float32/float64");
  const unsigned nd = io.GetNumberOfDimensions();
  if (nd < 2) fail(path, "is a " + std::to_string(nd) + "-D image; expected a 3-D volume");
  GridGeometry g;
  g.dims = {1, 1, 1};
  for (unsigned d = 0; d < nd; ++d) {
    const auto n = io.GetDimensions(d);
    if (d >= 3 && n > 1) fail(path, "is a " + std::to_string(nd) + "-D image; expected a 3-D volume");
    if (d >= 3) continue;
    if (n == 0 || n > std::size_t(INT32_MAX))
      fail(path, "has " + std::to_string(n) + " voxels along axis " + std::to_string(d) + "; expected > 0");
    g.dims[d] = int(n);
    h.spacing[d] = io.GetSpacing(d);
    h.origin[d] = io.GetOrigin(d);
  }
  return g;
}

// Reads all voxels of an opened `io` into `dst`, which holds `count` voxels of the stored type
// (the file's type, or float32 for the converted types).
void readVoxels(itk::ImageIOBase& io, const std::string& path, void* dst, std::size_t count, const ReadHooks& hooks = {}) {
  itk::ImageIORegion region(io.GetNumberOfDimensions());
  for (unsigned d = 0; d < io.GetNumberOfDimensions(); ++d) {
    region.SetIndex(d, 0);
    region.SetSize(d, io.GetDimensions(d));
  }
  io.SetIORegion(region);
  const IOC ct = io.GetComponentType();
  auto read = [&](void* buffer) {
    if (!hooks.read || !hooks.read(io, buffer)) io.Read(buffer);
  };
  try {
    if (storedIndex(ct) >= 0) {
      read(dst);
    } else {  // unusual voxel type: one temporary copy in the file's type, then float32
      std::vector<char> tmp(io.GetImageSizeInBytes());
      read(tmp.data());
      toFloat(ct, tmp.data(), static_cast<float*>(dst), count);
    }
  } catch (const itk::ExceptionObject& e) {
    fail(path, "cannot read the voxel data (" + itkMessage(e) + "); expected " + std::to_string(io.GetImageSizeInBytes()) +
                   " bytes of " + io.GetComponentTypeAsString(ct) + " voxels (is the file truncated?)");
  }
}

// Header and data of one file.
AnyVolume readWithIO(itk::ImageIOBase& io, const std::string& path, const std::string& fmt, Header& h,
                     Progress* progress, const ReadHooks& hooks = {}) {
  const GridGeometry g = openIO(io, path, fmt, h);
  if (hooks.check) hooks.check(io);
  if (hooks.header) hooks.header(h, g);
  const int ti = storedIndex(io.GetComponentType());
  AnyVolume v = allocate(ti < 0 ? 3 : ti, g, path);
  if (progress) progress->stage("read " + fs::path(path).filename().string(), 1);
  readVoxels(io, path, dataOf(v), g.count(), hooks);
  if (progress) progress->advance(1);
  return v;
}

// ---- format-specific readers ------------------------------------------------------------------
// Throws unless `file` (of `size` bytes) holds `need` bytes of voxels after `offset`.
void requireBytes(const std::string& file, std::uintmax_t size, std::uintmax_t offset, std::uintmax_t need,
                  const std::string& header) {
  if (size >= offset && size - offset >= need) return;
  fail(file, "holds " + std::to_string(size < offset ? 0 : size - offset) + " bytes of voxel data; the header" +
                 (header == file ? "" : " '" + header + "'") + " expects " + std::to_string(need) + " (truncated file?)");
}

// zlib's deflate never compresses by more than 1032:1: a compressed stream of n bytes cannot hold
// more than 1032 n, so a header claiming more is refused before anything is allocated.
constexpr std::uintmax_t kMaxDeflateRatio = 1032;

void requireInflatable(const std::string& file, std::uintmax_t compressed, std::uintmax_t need, const std::string& header) {
  if (compressed * kMaxDeflateRatio >= need) return;
  fail(file, "holds " + std::to_string(compressed) + " bytes of compressed voxel data, which inflate to at most " +
                 std::to_string(compressed * kMaxDeflateRatio) + "; the header" + (header == file ? "" : " '" + header + "'") +
                 " expects " + std::to_string(need) + " (truncated file or wrong dimensions?)");
}

// A check hook: the data in `dataFile` after `offset` (atEnd: its last bytes) must be complete, or
// for compressed data able to inflate to the header's size (ITK's MetaImage reader zero-fills short
// data, plain or compressed, without an error; its NRRD reader reports it in a teem trace).
std::function<void(itk::ImageIOBase&)> dataSizeCheck(const std::string& dataFile, std::uintmax_t offset,
                                                     const std::string& header, bool atEnd = false,
                                                     bool compressed = false) {
  if (dataFile.empty()) return {};  // split data or a file list: ITK reads them
  return [=](itk::ImageIOBase& io) {
    std::error_code ec;
    const auto size = fs::file_size(dataFile, ec);
    if (ec) fail(header, "data file '" + dataFile + "' named in the header does not exist");
    const std::uintmax_t need = io.GetImageSizeInBytes();
    const std::uintmax_t from = atEnd ? (size >= need ? size - need : 0) : offset;
    if (compressed) requireInflatable(dataFile, size > from ? size - from : 0, need, header);
    else requireBytes(dataFile, size, from, need, header);
  };
}

AnyVolume readMeta(const std::string& path, Header& h, ReadHooks hooks, Progress* progress) {
  const auto mh = scanMetaHeader(path);
  h.hasSpacing = mh.hasSpacing;
  auto io = itk::MetaImageIO::New();
  hooks.check = dataSizeCheck(mh.dataFile, mh.dataOffset, path, mh.dataAtEnd, mh.compressed);
  if (!mh.dataFile.empty() && mh.compressed)  // inflated here: ITK would zero-fill a short stream
    hooks.read = [mh, path](itk::ImageIOBase& io, void* dst) {
      const std::size_t need = io.GetImageSizeInBytes();
      const std::size_t got = std::size_t(inflateFile(mh.dataFile, mh.dataOffset, dst, need, false).bytes);
      if (got < need)
        fail(mh.dataFile, "inflates to " + std::to_string(got) + " bytes of voxel data; the header" +
                              (mh.dataFile == path ? "" : " '" + path + "'") + " expects " + std::to_string(need) +
                              " (truncated or damaged compressed data)");
      if (mh.msb && io.GetComponentSize() > 1) swapBytes(dst, io.GetComponentSize(), need / io.GetComponentSize());
      return true;
    };
  return readWithIO(*io, path, "MetaImage", h, progress, hooks);
}

AnyVolume readNrrd(const std::string& path, Header& h, ReadHooks hooks, Progress* progress) {
  const auto nh = scanNrrdHeader(path);
  h.hasSpacing = nh.hasSpacing;
  if (!nh.badSpacing.empty()) h.badSpacing = "NRRD spacings '" + nh.badSpacing + "'";
  h.unitM = nh.unitM;
  auto io = itk::NrrdImageIO::New();
  hooks.check = dataSizeCheck(nh.dataFile, nh.dataOffset, path);
  return readWithIO(*io, path, "NRRD", h, progress, hooks);
}

// pixdim[1..3] as stored in a NIfTI-1 (float, offset 80) or NIfTI-2 (double, offset 112) header,
// in either byte order; NaN where the header cannot be read.
std::array<double, 3> niftiPixdim(const std::string& path) {
  std::array<double, 3> p{NAN, NAN, NAN};
  unsigned char hdr[540];
  int got = 0;
  if (gzFile f = gzopen(path.c_str(), "rb")) {
    got = gzread(f, hdr, sizeof hdr);
    gzclose(f);
  }
  if (got < 348) return p;
  std::uint32_t size = 0;
  std::memcpy(&size, hdr, 4);
  const bool swap = size != 348 && size != 540;
  if (swap) size = __builtin_bswap32(size);
  const bool two = size == 540;
  if ((!two && size != 348) || (two && got < 540)) return p;
  for (int d = 0; d < 3; ++d) {
    if (two) {
      std::uint64_t w;
      std::memcpy(&w, hdr + 112 + 8 * d, 8);
      if (swap) w = __builtin_bswap64(w);
      std::memcpy(&p[d], &w, 8);
    } else {
      std::uint32_t w;
      std::memcpy(&w, hdr + 80 + 4 * d, 4);
      if (swap) w = __builtin_bswap32(w);
      float f;
      std::memcpy(&f, &w, 4);
      p[d] = f;
    }
  }
  return p;
}

AnyVolume readNifti(const std::string& path, Header& h, ReadHooks hooks, Progress* progress) {
  auto io = itk::NiftiImageIO::New();
  hooks.check = [&](itk::ImageIOBase& io) {
    // ITK converts pixdim to mm when xyzt_units says m/mm/um, and leaves it as is when the unit
    // is unknown (0): only the first case is a voxel size we trust
    std::string units;
    itk::ExposeMetaData<std::string>(io.GetMetaDataDictionary(), "xyzt_units", units);
    const int space = units.empty() ? 0 : (std::atoi(units.c_str()) & 7);
    h.hasSpacing = space == 1 || space == 2 || space == 3;
    // pixdim that is not a voxel size (nan, 0, negative; ITK turns them into 1): read from the
    // header itself, refused unless --voxel-size is given
    if (h.hasSpacing) {
      const std::array<double, 3> raw = niftiPixdim(path);
      const unsigned nd = std::min(3u, io.GetNumberOfDimensions());
      std::string all;
      bool bad = false;
      for (unsigned d = 0; d < nd; ++d) {
        char b[32];
        std::snprintf(b, sizeof b, "%s%g", d ? " " : "", raw[d]);
        all += b;
        bad |= !(std::isfinite(raw[d]) && raw[d] > 0);
      }
      if (bad) h.badSpacing = "NIfTI pixdim '" + all + "'";
    }
    // the voxels must be in the file before they are allocated: plain .nii by its size, .nii.gz
    // by the most its compressed bytes can inflate to
    std::string off;
    itk::ExposeMetaData<std::string>(io.GetMetaDataDictionary(), "vox_offset", off);
    const std::uintmax_t offset = std::uintmax_t(std::max(0.0, std::atof(off.c_str())));
    const std::uintmax_t size = fs::file_size(path), need = io.GetImageSizeInBytes();
    if (lower(path).ends_with(".gz")) requireInflatable(path, size, need + offset, path);
    else requireBytes(path, size, offset, need, path);
    // pixdim is float: take the shortest decimal that gives the same float (0.012f -> 0.012)
    for (double& sp : h.spacing) {
      const float f = float(sp);
      char b[32];
      if (double(f) == sp) std::from_chars(b, std::to_chars(b, b + sizeof b, f).ptr, sp);
    }
  };
  // ITK's NIfTI reader decodes into its own buffer (a second full copy) and returns short data
  // without an error, so unscaled voxels are read here with zlib (plain .nii files too).
  hooks.read = [&](itk::ImageIOBase& io, void* dst) {
    auto field = [&](const char* key) {
      std::string s;
      return itk::ExposeMetaData<std::string>(io.GetMetaDataDictionary(), key, s) ? std::optional<double>(std::atof(s.c_str())) : std::nullopt;
    };
    const auto offset = field("vox_offset"), slope = field("scl_slope"), inter = field("scl_inter");
    const bool scaled = slope && *slope != 0 && (*slope != 1 || (inter && *inter != 0));  // slope 0: none
    if (!offset || scaled) return false;  // ITK applies the scaling
    const std::size_t need = io.GetImageSizeInBytes();
    std::size_t got = 0;
    bool swap = false;
    if (gzFile f = gzopen(path.c_str(), "rb")) {
      gzbuffer(f, 1 << 20);
      std::uint32_t sizeofHdr = 0;  // 348 (or 540 for NIfTI-2) in the file's byte order
      swap = gzread(f, &sizeofHdr, 4) == 4 && sizeofHdr != 348 && sizeofHdr != 540;
      if (gzseek(f, z_off_t(*offset), SEEK_SET) == z_off_t(*offset))
        for (int n = 1; got < need && n > 0; got += std::size_t(std::max(n, 0)))
          n = gzread(f, static_cast<char*>(dst) + got, unsigned(std::min<std::size_t>(need - got, 1u << 30)));
      gzclose(f);
    }
    if (got < need) requireBytes(path, got, 0, need, path);
    if (swap) swapBytes(dst, io.GetComponentSize(), need / io.GetComponentSize());
    return true;
  };
  return readWithIO(*io, path, "NIfTI", h, progress, hooks);
}

// A read hook for TIFF files whose strips can be copied as they are (TiffInfo::plain).
std::function<bool(itk::ImageIOBase&, void*)> plainTiffReader(const TiffInfo& info, const std::string& path) {
  return [&info, path](itk::ImageIOBase& io, void* dst) {
    const std::size_t size = io.GetComponentSize(), n = io.GetImageSizeInBytes() / size;
    const bool same = info.plain && info.bits == 8 * size && (info.format == 3) == (io.GetComponentType() == IOC::FLOAT) &&
                      info.width * info.height * info.pages == n;
    if (!same) return false;  // compressed, tiled, ...: libtiff decodes it
    std::ifstream in(path, std::ios::binary);
    char* out = static_cast<char*>(dst);
    for (const auto& [offset, bytes] : info.strips) {
      in.seekg(std::streamoff(offset));
      if (!in.read(out, std::streamsize(bytes))) fail(path, "read error in the voxel data");
      out += bytes;
    }
    if (info.swap) swapBytes(dst, size, n);
    return true;
  };
}

// A single TIFF file: one page = a one-slice volume, several pages = a volume.
AnyVolume readTiffFile(const std::string& path, Header& h, std::optional<std::array<double, 3>>& tiffVoxel,
                       ReadHooks hooks, Progress* progress) {
  const TiffInfo info = scanTiff(path);  // first: a damaged file never reaches libtiff
  tiffVoxel = info.voxel;
  hooks.read = plainTiffReader(info, path);
  auto io = itk::TIFFImageIO::New();
  return readWithIO(*io, path, "TIFF", h, progress, hooks);
}

// A stack of single-page TIFF slices, read in parallel, each straight into its z-slice.
AnyVolume readTiffStack(const std::vector<std::string>& files, const std::string& what,
                        std::optional<std::array<double, 3>>& tiffVoxel, const ReadHooks& hooks, Progress* progress) {
  auto first = itk::TIFFImageIO::New();
  Header h;
  tiffVoxel = scanTiff(files[0]).voxel;
  GridGeometry g = openIO(*first, files[0], "TIFF", h);
  const IOC ct = first->GetComponentType();
  g.dims[2] = int(files.size());
  if (hooks.header) hooks.header(h, g);
  AnyVolume v = allocate(storedIndex(ct) < 0 ? 3 : storedIndex(ct), g, what);
  const std::size_t sliceVoxels = std::size_t(g.dims[0]) * g.dims[1];
  char* base = static_cast<char*>(dataOf(v));
  const std::size_t sliceBytes = sliceVoxels * voxelBytes(v);
  std::vector<std::string> errors(files.size());
  if (progress) progress->stage("read " + std::to_string(files.size()) + " TIFF slices", files.size());
  tbb::parallel_for(std::size_t(0), files.size(), [&](std::size_t k) {
    try {
      const TiffInfo info = scanTiff(files[k]);
      ReadHooks direct;
      direct.read = plainTiffReader(info, files[k]);
      auto io = itk::TIFFImageIO::New();
      Header hk;
      const GridGeometry gk = openIO(*io, files[k], "TIFF", hk);
      if (gk.dims[2] > 1) fail(files[k], "has " + std::to_string(gk.dims[2]) + " pages; expected one slice per file in " + what);
      if (gk.dims[0] != g.dims[0] || gk.dims[1] != g.dims[1])
        fail(files[k], "is " + std::to_string(gk.dims[0]) + " x " + std::to_string(gk.dims[1]) + " voxels; expected " +
                           std::to_string(g.dims[0]) + " x " + std::to_string(g.dims[1]) + " like the first slice '" + files[0] + "'");
      if (io->GetComponentType() != ct)
        fail(files[k], "has voxel type " + io->GetComponentTypeAsString(io->GetComponentType()) + "; expected " +
                           first->GetComponentTypeAsString(ct) + " like the first slice '" + files[0] + "'");
      readVoxels(*io, files[k], base + k * sliceBytes, sliceVoxels, direct);
    } catch (const InputError& e) {
      errors[k] = e.what();
    }
    if (progress) progress->advance(1);
  });
  // report the first bad slice, whatever order the threads ran in
  for (const auto& e : errors)
    if (!e.empty()) throw InputError(e);
  return v;
}

// Sets the geometry of `v`: voxel size (m) and origin (m) from the header's origin in voxels.
void setGeometry(AnyVolume& v, double voxel, const Header& h) {
  std::visit([&](auto& x) {
    x.geom.voxel_size = voxel;
    for (int d = 0; d < 3; ++d) x.geom.origin[d] = h.spacing[d] > 0 ? h.origin[d] / h.spacing[d] * voxel : 0.0;
  }, v);
}

}  // namespace

// ---- public API -----------------------------------------------------------------------------
AnyVolume loadVolume(const std::string& path, const LoadOptions& opt, Progress* progress) {
  const fs::path p(path);
  const std::string ext = extensionOf(p);
  std::error_code ec;
  const fs::file_status st = fs::status(p, ec);  // no throw: a symlink loop is the input's fault
  if (ec && ec != std::errc::no_such_file_or_directory) fail(path, "cannot be read (" + ec.message() + ")");
  const bool pattern = path.find('%') != std::string::npos && !opt.raw && !fs::exists(st);
  const bool slices = pattern || fs::is_directory(st);
  if (!slices && !fs::exists(st)) fail(path, "file does not exist");
  if (!slices && !fs::is_regular_file(st))  // a FIFO or a device would block the read forever
    fail(path, "is not a regular file (a FIFO, socket or device); expected a volume file or a folder of slices");
  if (!slices && (opt.first >= 0 || opt.last >= 0))
    fail(path, "a slice range (first/last) applies only to a folder of slices or a printf pattern");

  Header h;
  std::optional<std::array<double, 3>> tiffVoxel;  // m, from TIFF tags
  const bool tiff = slices || ext == ".tif" || ext == ".tiff";
  double voxel = 0;
  ReadHooks hooks;  // the voxel size is settled once the header is read, before the voxels are
  hooks.header = [&](const Header& hh, const GridGeometry& g) {
    std::optional<std::array<double, 3>> headerM = tiffVoxel;  // header voxel size (m), if any
    int axes = 3;
    if (!hh.badSpacing.empty() && !opt.voxelSize)
      fail(path, hh.badSpacing + ": expected positive finite voxel sizes (or give --voxel-size)");
    if (!tiff && hh.hasSpacing && hh.badSpacing.empty()) {
      headerM = std::array<double, 3>{hh.spacing[0] * hh.unitM, hh.spacing[1] * hh.unitM, hh.spacing[2] * hh.unitM};
      if (g.dims[2] == 1) axes = 2;  // a single slice: its z spacing means nothing
    }
    voxel = chooseVoxelSize(path, headerM, axes, opt.voxelSize, opt.notes);
  };
  AnyVolume v;
  try {
    if (slices) {
      const auto files = pattern ? patternSlices(path, opt.first, opt.last) : folderSlices(path, opt.first, opt.last);
      if (files.size() == 1 && !pattern) v = readTiffFile(files[0], h, tiffVoxel, hooks, progress);
      else v = readTiffStack(files, "'" + path + "'", tiffVoxel, hooks, progress);
    } else if (opt.raw) {
      if (!opt.voxelSize) fail(path, "raw data carries no voxel size; give --voxel-size");
      voxel = chooseVoxelSize(path, std::nullopt, 3, opt.voxelSize, opt.notes);
      v = readRaw(path, *opt.raw, progress);
    } else if (ext == ".mha" || ext == ".mhd") {
      v = readMeta(path, h, hooks, progress);
    } else if (ext == ".nrrd" || ext == ".nhdr") {
      v = readNrrd(path, h, hooks, progress);
    } else if (ext == ".nii" || ext == ".nii.gz") {
      v = readNifti(path, h, hooks, progress);
    } else if (ext == ".tif" || ext == ".tiff") {
      v = readTiffFile(path, h, tiffVoxel, hooks, progress);
    } else if (ext == ".raw" || ext == ".bin" || ext == ".vol" || ext == ".dat" || ext == ".img") {
      fail(path, "headerless raw data needs its dimensions and voxel type (a raw layout: dims, type, byte order, header bytes)");
    } else {
      fail(path, "unknown format '" + ext + "'; expected a folder of TIFF slices, a printf pattern such as slice_%04d.tif, "
                 ".tif/.tiff, .nrrd/.nhdr, .mha/.mhd, .nii/.nii.gz, or raw data with its layout");
    }
  } catch (const fs::filesystem_error& e) {
    fail(path, std::string("cannot be read (") + e.code().message() + ")");
  }
  if (progress) progress->done();
  // TIFF has no physical origin (and ITK's z spacing of a page stack is a dummy 1)
  setGeometry(v, voxel, tiff ? Header{} : h);
  requireFinite(v, path);
  return v;
}

}  // namespace pbpm
