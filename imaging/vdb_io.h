#pragma once
// OpenVDB files (.vdb) for masks: what ParaView (via its OpenVDB reader) and Blender open.
//
// A mask is stored as a BoolGrid (active = on) whose transform carries the voxel size and the
// origin: VDB index (i,j,k) is BitMask voxel (i,j,k), world = origin + ijk * voxel_size (voxel
// centres, the DESIGN.md frame). The transform is in millimetres (grid metadata units = "mm"):
// OpenVDB refuses scales below ~14 um when given in metres. The mask's dims are kept as grid metadata so a mask reads back
// with exactly its geometry; for foreign files the bounding box of the active voxels is used.
// Optionally a FloatGrid "density" (1 on, 0 off) is added, since Blender shows only float grids.
// No OpenVDB types appear in this header.
#include <map>
#include <string>
#include <vector>

#include "imaging/bitmask.h"

namespace pbpm {

struct NamedMask {
  std::string name;
  const BitMask* mask;
};

struct VdbWriteOptions {
  bool density = true;                       // add FloatGrid "density" from the first mask
  std::map<std::string, std::string> meta;   // file-level string metadata (units, source, ...)
};

// Writes all masks to `path` (temporary name + rename). All masks must share a voxel size.
void writeMasksVdb(const std::string& path, const std::vector<NamedMask>& masks,
                   const VdbWriteOptions& opt = {});

// Reads a BoolGrid/MaskGrid/FloatGrid (active voxels) named `grid` ("" = first grid).
// InputError for a missing/corrupt file, a missing grid, a non-uniform or non-linear transform,
// or an empty grid.
BitMask readMaskVdb(const std::string& path, const std::string& grid = "");


// File-level metadata and the grid names of a .vdb file.
std::map<std::string, std::string> readVdbMetadata(const std::string& path);
std::vector<std::string> vdbGridNames(const std::string& path);

// 8x8 bit-matrix transpose: bit (8r + c) -> bit (8c + r). Exposed for its test.
inline std::uint64_t transpose8x8(std::uint64_t x) {
  std::uint64_t t;
  t = (x ^ (x >> 7)) & 0x00AA00AA00AA00AAull;
  x = x ^ t ^ (t << 7);
  t = (x ^ (x >> 14)) & 0x0000CCCC0000CCCCull;
  x = x ^ t ^ (t << 14);
  t = (x ^ (x >> 28)) & 0x00000000F0F0F0F0ull;
  x = x ^ t ^ (t << 28);
  return x;
}

}  // namespace pbpm
