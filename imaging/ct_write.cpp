// Writing CT volumes: the .mhd writer of ct_headers.cpp, and ITK's ImageIO writers for .mha, .nrrd,
// .nii, .nii.gz and .tif, each output written aside, checked and committed (common/atomic_file.h).
#include <itkMetaImageIO.h>
#include <itkNiftiImageIO.h>
#include <itkNrrdImageIO.h>
#include <itkTIFFImageIO.h>
#include <unistd.h>

#include <filesystem>
#include <string>
#include <variant>

#include "common/atomic_file.h"
#include "common/error.h"
#include "imaging/ct_headers.h"
#include "imaging/ct_io.h"
#include "imaging/ct_itk.h"

namespace fs = std::filesystem;

namespace pbpm {

using namespace ctio;
using IOC = itk::IOComponentEnum;

namespace {

// ITK's MetaImage and NIfTI writers print a failed write (disk full) and return normally, leaving a
// truncated file: the written file is checked before it is committed. MetaImage: the voxel bytes
// after its header; .nii: the bytes after the 352-byte header; .nii.gz: the whole gzip stream
// inflates, to its checksum, to header + voxels. (The NRRD and TIFF writers throw instead.)
void requireCompleteVolume(const fs::path& written, const std::string& ext, std::uintmax_t dataBytes,
                           const std::string& target) {
  const auto bad = [&](const std::string& why) {
    throw OutputError(target + ": the written volume is incomplete (" + why +
                      "): the disk is full or failed; nothing was written under this name");
  };
  std::error_code ec;
  const std::uintmax_t size = fs::file_size(written, ec);
  if (ec) bad("cannot read its size: " + ec.message());
  if (ext == ".mha") {
    MetaHeader mh;
    try {
      mh = scanMetaHeader(written.string());
    } catch (const InputError& e) {
      bad(e.what());
    }
    if (mh.dataFile.empty() || mh.compressed || size < mh.dataOffset || size - mh.dataOffset < dataBytes)
      bad(std::to_string(size) + " bytes, expected a header and " + std::to_string(dataBytes) + " voxel bytes");
  } else if (ext == ".nii") {
    if (size < 352 + dataBytes) bad(std::to_string(size) + " bytes, expected " + std::to_string(352 + dataBytes));
  } else if (ext == ".nii.gz") {
    const Inflated z = inflateFile(written.string(), 0, nullptr, 0, true);
    if (!z.complete) bad("its gzip stream ends early or fails its checksum after " + std::to_string(z.bytes) + " bytes");
    if (z.bytes < 352 + dataBytes)
      bad("inflates to " + std::to_string(z.bytes) + " bytes, expected " + std::to_string(352 + dataBytes));
  }
}

}  // namespace

void writeVolume(const AnyVolume& v, const std::string& path) {
  const fs::path target(path);
  const std::string ext = extensionOf(target);
  requireWritableParent(target, "output volume");
  const GridGeometry& g = geometryOf(v);
  if (g.count() == 0 || !(g.voxel_size > 0)) throw InputError(path + ": volume to write is empty or has no voxel size");
  if (ext == ".mhd") {
    requireWritableParent(target.parent_path() / (baseName(target) + ".raw"), "output volume's data file");
    writeMhd(v, target);
    return;
  }
  itk::ImageIOBase::Pointer io;
  if (ext == ".mha") io = itk::MetaImageIO::New();
  else if (ext == ".nrrd") io = itk::NrrdImageIO::New();
  else if (ext == ".nii" || ext == ".nii.gz") io = itk::NiftiImageIO::New();
  else if (ext == ".tif" || ext == ".tiff") io = itk::TIFFImageIO::New();
  else
    throw InputError(path + ": unknown output format '" + ext + "'; expected .mha, .mhd, .nrrd, .nii, .nii.gz, .tif or .tiff");
  static const IOC comp[] = {IOC::UCHAR, IOC::USHORT, IOC::SHORT, IOC::FLOAT};
  io->SetNumberOfDimensions(3);
  for (unsigned d = 0; d < 3; ++d) {
    io->SetDimensions(d, unsigned(g.dims[d]));
    io->SetSpacing(d, g.voxel_size * 1e3);
    io->SetOrigin(d, g.origin[d] * 1e3);
  }
  io->SetComponentType(comp[v.index()]);
  io->SetPixelType(itk::IOPixelEnum::SCALAR);
  io->SetNumberOfComponents(1);
  itk::ImageIORegion region(3);
  for (unsigned d = 0; d < 3; ++d) {
    region.SetIndex(d, 0);
    region.SetSize(d, unsigned(g.dims[d]));
  }
  io->SetIORegion(region);
  AtomicOutput out(target);
  // NIfTI picks compression from a name ending in .nii.gz, which AtomicOutput's temporary name
  // ("x.nii.tmp-PID.gz") breaks: write under a name that keeps the double extension first.
  const fs::path itkName = ext == ".nii.gz" ? target.parent_path() / (baseName(target) + ".tmp-" +
                                                                      std::to_string(::getpid()) + ".nii.gz")
                                            : out.tmp();
  try {
    io->SetFileName(itkName.string());
    io->Write(std::visit([](const auto& x) -> const void* { return x.data.data(); }, v));
    requireCompleteVolume(itkName, ext, std::uintmax_t(g.count()) * voxelBytes(v), path);
    if (itkName != out.tmp()) fs::rename(itkName, out.tmp());
  } catch (const itk::ExceptionObject& e) {
    std::error_code ec;
    fs::remove(itkName, ec);
    throw OutputError(path + ": cannot write the volume (" + itkMessage(e) + ")");
  } catch (...) {
    std::error_code ec;
    fs::remove(itkName, ec);
    throw;
  }
  out.commit();
}

}  // namespace pbpm
