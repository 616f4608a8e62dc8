// Loading a solid mask for ct2bpm: CT volume -> binarize (Otsu or a threshold) -> speck removal,
// or a .vdb mask, or the phantom.
#include <chrono>
#include <cstdio>
#include <cmath>
#include <limits>

#include "apps/ct2bpm/commands.h"
#include "common/error.h"
#include "common/memory.h"
#include "common/progress.h"
#include "imaging/binarize.h"
#include "imaging/ct_io.h"
#include "imaging/phantom.h"
#include "imaging/vdb_io.h"

namespace pbpm::app {
namespace {
double since(std::chrono::steady_clock::time_point t) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - t).count();
}
}  // namespace

void MaskSource::addOptions(CLI::App& app, bool withMaskFile) {
  app.add_option("--ct", ct, "CT volume: TIFF folder, printf pattern, .tif, .nrrd, .mha/.mhd, .nii[.gz], raw (default: the built-in phantom)");
  if (withMaskFile) app.add_option("--mask", mask, "a solid mask (.vdb) written by `ct2bpm mask`");
  app.add_option("--voxel-size", voxelSize, "voxel size, e.g. 12um (overrides the header)");
  app.add_option("--raw-dims", rawDims, "raw volume: X Y Z")->expected(3);
  app.add_option("--raw-type", rawType, "raw volume: uint8|uint16|int16|float32");
  app.add_flag("--raw-big-endian", rawBigEndian, "raw volume: big-endian voxels");
  app.add_option("--raw-header", rawHeader, "raw volume: bytes to skip");
  app.add_option("--threshold", threshold, "grey value: solid = value > threshold (default: Otsu)");
  app.add_flag("--pore-above", poreAbove, "pores are bright (solid = value <= threshold)");
  app.add_option("--min-speck", minSpeck, "remove solid components smaller than this many voxels");
  app.add_flag("--sample", sample, "with no --ct: use the small phantom sample");
  app.add_option("--cylinder", cylinder,
                 "instead of a CT: a solid cylinder along z of radius R and length L, e.g. 3mm,15mm (voxel size "
                 "--voxel-size, default 12um); for validation structures");
}

namespace {

// A solid cylinder of radius R and length L along z, centred on the origin, with 6 voxels of empty
// margin on every side (more than the 4-voxel probe of the surface step needs).
BitMask cylinderMask(const std::string& spec, const std::string& voxelSize) {
  const auto comma = spec.find(',');
  if (comma == std::string::npos)
    throw InputError("--cylinder '" + spec + "': expected R,L (two lengths, e.g. 3mm,15mm)");
  const double R = parseLength(spec.substr(0, comma), "--cylinder radius");
  const double L = parseLength(spec.substr(comma + 1), "--cylinder length");
  const double h = voxelSize.empty() ? 12e-6 : parseLength(voxelSize, "--voxel-size");
  if (!(R > 0) || !(L > 0) || !(h > 0) || R / h > 5000 || L / h > 10000)
    throw InputError("--cylinder '" + spec + "': expected R, L > 0 and at most 5000 / 10000 voxels of " +
                     std::to_string(h) + " m");
  const int margin = 6;
  GridGeometry g;
  const int nr = static_cast<int>(std::ceil(R / h));
  const int nl = static_cast<int>(std::ceil(L / (2 * h)));
  g.dims = {2 * (nr + margin) + 1, 2 * (nr + margin) + 1, 2 * (nl + margin) + 1};
  g.voxel_size = h;
  g.origin = {-(nr + margin) * h, -(nr + margin) * h, -(nl + margin) * h};
  // what the programs hold per voxel of this grid: ~3 bytes (measured: ct2bpm build of the
  // 3 x 15 mm cylinder at 12 um peaks at 1.0 GB for 332 M voxels)
  requireFitsInMemory(3.0 * double(g.dims[0]) * g.dims[1] * g.dims[2],
                      "--cylinder '" + spec + "': " + std::to_string(g.dims[0]) + " x " + std::to_string(g.dims[1]) + " x " +
                          std::to_string(g.dims[2]) + " voxels (~3 bytes each while building or comparing)");
  BitMask m(g);
  for (int z = 0; z < g.dims[2]; ++z) {
    const double cz = g.origin[2] + z * h;
    if (std::fabs(cz) > 0.5 * L) continue;
    for (int y = 0; y < g.dims[1]; ++y) {
      const double cy = g.origin[1] + y * h;
      for (int x = 0; x < g.dims[0]; ++x) {
        const double cx = g.origin[0] + x * h;
        if (cx * cx + cy * cy <= R * R) m.set(x, y, z);
      }
    }
  }
  return m;
}

}  // namespace

MaskSource::Result MaskSource::load() const {
  Result r;
  Progress progress("mask", gGlobal.quiet);
  auto t = std::chrono::steady_clock::now();
  if (!cylinder.empty()) {
    if (!ct.empty() || !mask.empty()) throw InputError("--cylinder: give it instead of --ct/--mask, not with them");
    r.solid = cylinderMask(cylinder, voxelSize);
    r.source = "cylinder(" + cylinder + ")";
    r.threshold = std::numeric_limits<double>::quiet_NaN();
    r.thresholdMethod = "synthetic";
    r.seconds[0] = since(t);
    return r;
  }
  if (!mask.empty()) {
    if (!ct.empty()) throw InputError("--ct and --mask: give one of them, not both");
    r.solid = readMaskVdb(mask, "solid");
    r.source = mask;
    r.threshold = std::numeric_limits<double>::quiet_NaN();
    r.thresholdMethod = "vdb";
    r.seconds[0] = since(t);
    return r;
  }
  AnyVolume vol;
  if (ct.empty()) {
    PhantomParams p = sample ? PhantomParams::sample() : PhantomParams{};
    vol = makePhantom(p, &progress).grey;
    r.source = std::string("phantom(") + (sample ? "sample, " : "") + "seed=" + std::to_string(p.seed) + ")";
  } else {
    LoadOptions lo;
    if (!voxelSize.empty()) lo.voxelSize = parseLength(voxelSize, "--voxel-size");
    if (!rawDims.empty() || !rawType.empty()) {
      if (rawDims.size() != 3 || rawType.empty())
        throw InputError("raw volume " + ct + ": give both --raw-dims X Y Z and --raw-type");
      RawSpec rs;
      rs.dims = {rawDims[0], rawDims[1], rawDims[2]};
      rs.type = rawType;
      rs.bigEndian = rawBigEndian;
      rs.headerBytes = rawHeader;
      lo.raw = rs;
    }
    std::vector<std::string> notes;
    lo.notes = &notes;
    vol = loadVolume(ct, lo, &progress);
    for (const auto& n : notes) std::fprintf(stderr, "ct2bpm: note: %s\n", n.c_str());
    r.source = ct;
  }
  r.seconds[0] = since(t);
  t = std::chrono::steady_clock::now();
  if (threshold) {
    if (!std::isfinite(*threshold)) throw InputError("--threshold: expected a finite grey value");
    r.threshold = *threshold;
    r.thresholdMethod = "given";
  } else {
    r.threshold = otsuThreshold(vol);
    r.thresholdMethod = "otsu";
  }
  r.solid = binarize(vol, r.threshold, r.source, !poreAbove, &progress);
  vol = AnyVolume();
  r.seconds[1] = since(t);
  t = std::chrono::steady_clock::now();
  if (minSpeck > 0) {
    const SpeckStats s = removeSpecks(r.solid, minSpeck);
    r.specksRemoved = s.removed;
    r.speckVoxelsRemoved = s.removedVoxels;
    if (r.solid.countOn() == 0)
      throw InputError(r.source + ": --min-speck " + std::to_string(minSpeck) +
                       " removed every solid voxel; expected a smaller size");
  }
  r.seconds[2] = since(t);
  return r;
}

}  // namespace pbpm::app
